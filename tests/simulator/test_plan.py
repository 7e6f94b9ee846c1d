"""The plan: which stages and sea fields each layer needs, from the one table in ``plan``."""

import pytest

from wakeml.errors import ParameterError
from wakeml.simulator import LAYERS, STAGES
from wakeml.simulator.plan import MADE_BY, NORMALISED, Plan, stages_of

PAIRS = (("slope_x", "slope_y"), ("hydrodynamic", "radial_velocity"), ("elevation",))
BAND = (0.01, 1.0)


def _plan(outputs):
    return Plan.of(outputs, PAIRS, BAND, 96, 2.5)


def test_layers_are_listed_in_their_documented_order():
    assert LAYERS == (
        "sea_elevation",
        "wake_elevation",
        "nrcs",
        "intensity",
        "noisy_intensity",
        "denoised_intensity",
        "image",
        "noisy",
        "denoised",
    )
    assert STAGES == ("sea", "nrcs", "intensity", "speckle", "denoise", "normalise")


@pytest.mark.parametrize(
    ("layer", "stages"),
    [
        ("sea_elevation", ("sea",)),
        ("wake_elevation", ()),
        ("nrcs", ("sea", "nrcs")),
        ("intensity", ("sea", "nrcs", "intensity")),
        ("noisy_intensity", ("sea", "nrcs", "intensity", "speckle")),
        ("denoised_intensity", ("sea", "nrcs", "intensity", "speckle", "denoise")),
        ("image", ("sea", "nrcs", "intensity", "normalise")),
        ("noisy", ("sea", "nrcs", "intensity", "speckle", "normalise")),
        ("denoised", ("sea", "nrcs", "intensity", "speckle", "denoise", "normalise")),
    ],
)
def test_each_layer_needs_every_stage_up_to_the_one_that_makes_it(layer, stages):
    assert stages_of(layer) == stages
    assert _plan([layer]).stages == stages


def test_every_stage_makes_a_layer_and_every_variant_has_a_source():
    assert {s for s in MADE_BY.values() if s} | {"normalise"} == set(STAGES)
    assert set(NORMALISED.values()) <= set(MADE_BY)


def test_stages_run_in_order_whatever_the_order_asked():
    plan = _plan(["denoised", "sea_elevation", "image", "image"])
    assert plan.outputs == ("denoised", "sea_elevation", "image")
    assert plan.stages == STAGES


def test_sea_fields_are_computed_in_whole_pairs():
    assert _plan(["sea_elevation"]).sea_fields == ("elevation",)
    assert _plan(["nrcs"]).sea_fields == ("slope_x", "slope_y", "hydrodynamic", "radial_velocity")
    assert _plan(["wake_elevation"]).sea_fields == ()
    assert Plan.of(["image"], (("slope_x", "slope_y"), ("elevation",)), BAND, 96, 2.5).sea_fields == (
        "slope_x",
        "slope_y",
    )


def test_an_unknown_output_names_the_valid_ones():
    with pytest.raises(
        ParameterError, match=r"unknown output\(s\) \['picture'\]; valid outputs: sea_elevation, "
    ):
        _plan(["picture"])


def test_a_plan_keeps_the_layers_returned_and_the_sources_of_the_variants_returned():
    plan = _plan(["denoised", "nrcs"])
    assert plan.keeps("nrcs") and plan.keeps("denoised") and plan.keeps("denoised_intensity")
    assert not plan.keeps("intensity") and not plan.keeps("noisy_intensity")  # made on the way only
    assert _plan(["image"]).keeps("intensity") and _plan(None).keeps("noisy_intensity")
