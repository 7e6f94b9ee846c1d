"""The layers, the stages that make them and their order, stated once (docs/design.md §3.4).

The stages run in the order of ``STAGES`` (docs/physics.md §2-7):

``sea``       FFT synthesis of the requested sea fields from one set of amplitudes
``nrcs``      facet (tilt) NRCS x hydrodynamic modulation, on the internal grid
``intensity`` velocity bunching, impulse response, resampling to the output grid
``speckle``   multiplicative speckle on the output grid
``denoise``   the denoiser on the noisy intensity
``normalise`` the seed's eq. (1)-(2), per requested variant

Each of the first five works on the output of the one before it, so a layer needs
every stage up to the one that makes it; a normalised variant needs its source's
stages and ``normalise``. The ship's wake is no stage: it is solved (and cached)
whenever a ship scene needs the sea or asks for ``wake_elevation``.

Three ship features, each off unless its key is on (``SHIP_FEATURES``), run inside a stage
and only on scenes with a ship: ``breaking`` caps the wake as it is solved, ``turbulent_wake``
damps the Bragg waves in the ``nrcs`` stage, ``ship_echo`` adds the ship's return, resolved on
its own, to the resolved sea in the ``intensity`` stage, before speckle.
"""

from collections.abc import Iterable
from dataclasses import dataclass

from wakeml.errors import ParameterError

STAGES: tuple[str, ...] = ("sea", "nrcs", "intensity", "speckle", "denoise", "normalise")
"""The stages, in the order they run."""

MADE_BY: dict[str, str | None] = {
    "sea_elevation": "sea",
    "wake_elevation": None,  # the wake's own elevation, by no stage
    "nrcs": "nrcs",
    "intensity": "intensity",
    "noisy_intensity": "speckle",
    "denoised_intensity": "denoise",
}
"""Each layer of physical units -> the stage that makes it."""

NORMALISED: dict[str, str] = {
    "image": "intensity",
    "noisy": "noisy_intensity",
    "denoised": "denoised_intensity",
}
"""Each normalised variant -> the layer ``normalise`` makes it from."""

LAYERS: tuple[str, ...] = (*MADE_BY, *NORMALISED)
"""Every layer ``simulate`` can return, in order (docs/design.md §3.4)."""

SEA_FIELDS_READ: dict[str, tuple[str, ...]] = {
    "sea_elevation": ("elevation",),
    "nrcs": ("slope_x", "slope_y", "hydrodynamic"),
    "intensity": ("radial_velocity",),
}
"""What is read from the sea stage: by the ``sea_elevation`` layer, and by the ``nrcs`` and
``intensity`` stages (the facet tilts and their modulation; velocity bunching)."""


SHIP_FEATURES: dict[str, str | None] = {
    "breaking": None,  # applied to the wake, whichever stage needs it
    "turbulent_wake": "nrcs",
    "ship_echo": "intensity",
}
"""Each ship feature -> the stage it runs in (``sim.wake.breaking``, ``sim.turbulent_wake``,
``sim.ship_echo``)."""


def _uses_wake(stages: Iterable[str], outputs: Iterable[str]) -> bool:
    return "sea" in stages or "wake_elevation" in outputs


def stages_of(layer: str) -> tuple[str, ...]:
    """The stages ``layer`` needs, in order."""
    if layer in NORMALISED:
        return (*stages_of(NORMALISED[layer]), "normalise")
    stage = MADE_BY[layer]
    return STAGES[: STAGES.index(stage) + 1] if stage is not None else ()


@dataclass(frozen=True)
class Plan:
    """What one ``simulate`` call computes.

    Attributes:
        outputs: the layers returned.
        stages: the stages run, in order.
        sea_fields: which sea fields the FFT synthesis produces.
        band: (k_min, k_max) [rad/m], the wavenumbers the internal grid carries.
        grid_size, grid_spacing_m: the internal grid.
        features: the ship features (``SHIP_FEATURES``) switched on whose stage runs; each
            acts on the scenes with a ship only.
    """

    outputs: tuple[str, ...]
    stages: tuple[str, ...]
    sea_fields: tuple[str, ...]
    band: tuple[float, float]
    grid_size: int
    grid_spacing_m: float
    features: tuple[str, ...] = ()

    @classmethod
    def of(
        cls,
        outputs: Iterable[str] | None,
        field_pairs: tuple[tuple[str, ...], ...],
        band: tuple[float, float],
        grid_size: int,
        grid_spacing_m: float,
        features: Iterable[str] = (),
    ) -> "Plan":
        """The plan of ``outputs`` (every layer if ``None``).

        Args:
            outputs: layer names, duplicates ignored.
            field_pairs: the sea fields the synthesis computes together (one inverse FFT each).
            band, grid_size, grid_spacing_m: the internal grid.

        Raises:
            ParameterError: an unknown output name.
        """
        requested = tuple(LAYERS if outputs is None else dict.fromkeys(outputs))
        unknown = [o for o in requested if o not in LAYERS]
        if unknown:
            raise ParameterError(f"unknown output(s) {unknown}; valid outputs: {', '.join(LAYERS)}")
        needed = {stage for layer in requested for stage in stages_of(layer)}
        readers = {*needed, *requested}
        wanted = {f for reader, fields in SEA_FIELDS_READ.items() if reader in readers for f in fields}
        # Fields come in fixed pairs: a pair is computed whole, so every layer is bitwise the
        # same whatever else was requested with it.
        sea_fields = tuple(f for pair in field_pairs if wanted & set(pair) for f in pair)
        switched_on = set(features)
        strange = sorted(switched_on - set(SHIP_FEATURES))
        if strange:
            raise ParameterError(f"unknown ship feature(s) {strange}; valid: {', '.join(SHIP_FEATURES)}")
        uses_wake = _uses_wake(needed, requested)
        planned = tuple(
            name
            for name, stage in SHIP_FEATURES.items()
            if name in switched_on and (uses_wake if stage is None else stage in needed)
        )
        return cls(
            outputs=requested,
            stages=tuple(s for s in STAGES if s in needed),
            sea_fields=sea_fields,
            band=band,
            grid_size=grid_size,
            grid_spacing_m=grid_spacing_m,
            features=planned,
        )

    @property
    def uses_wake(self) -> bool:
        """Whether a scene's ship wake is needed: by the sea stage, or as ``wake_elevation``."""
        return _uses_wake(self.stages, self.outputs)

    def keeps(self, layer: str) -> bool:
        """Whether ``layer`` is returned, or a returned variant is normalised from it: a stage
        leaves out what nothing keeps (the resize of a layer only its successors read)."""
        return layer in self.outputs or any(NORMALISED.get(v) == layer for v in self.outputs)

    def runs(self, stage: str) -> bool:
        """Whether ``stage`` is part of the plan."""
        return stage in self.stages

    def applies(self, feature: str) -> bool:
        """Whether ship feature ``feature`` is switched on and its stage runs."""
        return feature in self.features
