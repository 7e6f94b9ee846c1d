"""The entry-point registry, with real (small) packages installed on a temporary path."""

import os
import shutil
import subprocess
import sys
import textwrap
from pathlib import Path

import numpy as np
import pytest
import torch

from tests.conftest import SMALL_SIM
from wakeml import SarSimulator, Scene, plugins, simulate
from wakeml.errors import ParameterError
from wakeml.plugins import PluginError

ROOT = Path(__file__).resolve().parents[2]
EXAMPLE = ROOT / "docs" / "examples" / "wakeml-boxcar"


def install_fake(
    root: Path, package: str, entries: dict[str, dict[str, str]], modules: dict[str, str]
) -> None:
    """Lay down an installed distribution by hand: its dist-info (name, version, entry points) and modules."""
    dist = root / f"{package.replace('-', '_')}-1.0.dist-info"
    dist.mkdir(parents=True)
    (dist / "METADATA").write_text(f"Metadata-Version: 2.1\nName: {package}\nVersion: 1.0\n")
    lines = []
    for group, names in entries.items():
        lines.append(f"[{group}]")
        lines += [f"{name} = {target}" for name, target in names.items()]
    (dist / "entry_points.txt").write_text("\n".join(lines) + "\n")
    for name, source in modules.items():
        (root / f"{name}.py").write_text(textwrap.dedent(source))


@pytest.fixture
def site(tmp_path, monkeypatch):
    """A temporary site directory on sys.path; the registry forgets it afterwards."""
    monkeypatch.syspath_prepend(str(tmp_path))
    plugins.refresh()
    yield tmp_path
    plugins.refresh()
    for name in [m for m in sys.modules if m.startswith("fake_")]:
        del sys.modules[name]


DENOISERS = """
    from dataclasses import dataclass
    import torch

    from wakeml.errors import check_range

    @dataclass(frozen=True)
    class Scaled:
        gain: float = 1.0

        def __post_init__(self):
            check_range("sim.components.scaled.gain", self.gain, 0.0, 10.0)

        def __call__(self, noisy, noise):
            return noisy * self.gain

    @dataclass(frozen=True)
    class Bare(Scaled):
        def __post_init__(self):  # names its parameter alone, as wakeml's own components do
            check_range("gain", self.gain, 0.0, 10.0)

    class Cropped:
        def __call__(self, noisy, noise):
            return noisy[..., :-1]

    class Doubled:
        def __call__(self, noisy, noise):
            return noisy.double()

    class Poisoned:
        def __call__(self, noisy, noise):
            return noisy * float("nan")
"""


def _denoised(denoiser: str, **params) -> torch.Tensor:
    sim = {**SMALL_SIM, "denoiser": denoiser, "components": {denoiser.split(":")[-1]: params}}
    return simulate(Scene(seed=1), outputs=["denoised_intensity"], sim=sim)["denoised_intensity"]


def test_builtins_come_from_wakeml_own_entry_points():
    for kind, names in {
        "simulator": {"sar"},
        "spectrum": {"jonswap", "pierson_moskowitz", "elfouhaily"},
        "spreading": {"cos2s", "mitsuyasu"},
        "speckle": {"k", "gamma"},
        "denoiser": {"median", "lee", "frost"},
    }.items():
        found = {p.name for p in plugins.installed(kind) if p.package == "wakeml"}
        assert names <= found, kind


def test_a_plugin_is_used_by_name_with_its_parameters(site):
    install_fake(
        site,
        "fake-denoisers",
        {"wakeml.denoisers": {"scaled": "fake_denoisers:Scaled"}},
        {"fake_denoisers": DENOISERS},
    )
    noisy = simulate(Scene(seed=1), outputs=["noisy_intensity"], sim=SMALL_SIM)["noisy_intensity"]
    assert torch.allclose(_denoised("scaled", gain=2.0), 2.0 * noisy)
    with pytest.raises(
        ParameterError, match=r"sim\.components\.scaled\.gain = 50\.0 is outside its valid range"
    ):
        _denoised("scaled", gain=50.0)
    with pytest.raises(
        ParameterError, match=r"sim\.components\.scaled: .*unexpected keyword argument 'colour'"
    ):
        _denoised("scaled", colour=1)


def test_a_plugin_is_neither_compiled_nor_shared_between_threads(site):
    install_fake(
        site,
        "fake-denoisers",
        {"wakeml.denoisers": {"scaled": "fake_denoisers:Scaled"}},
        {"fake_denoisers": DENOISERS},
    )
    simulator = SarSimulator({**SMALL_SIM, "denoiser": "scaled", "compile": True})
    # Behind its checks, whose class is wakeml's own: still not one of wakeml's components.
    assert not plugins.is_own(simulator.denoiser) and plugins.is_own(simulator.speckle)
    assert simulator._denoise == simulator.denoiser.__call__  # not compiled
    assert not simulator._thread_safe
    assert SarSimulator({**SMALL_SIM, "compile": True})._thread_safe


def test_a_plugin_naming_only_its_parameter_gets_the_full_key(site):
    install_fake(
        site, "fake-bare", {"wakeml.denoisers": {"bare": "fake_bare:Bare"}}, {"fake_bare": DENOISERS}
    )
    with pytest.raises(ParameterError) as error:
        _denoised("bare", gain=50.0)
    assert str(error.value) == "sim.components.bare.gain = 50.0 is outside its valid range [0, 10]"


def test_an_unknown_name_lists_what_is_installed():
    prefix = r"sim\.denoiser = 'nope' is not installed; installed in wakeml\.denoisers: "
    with pytest.raises(ParameterError, match=prefix) as error:
        _denoised("nope")
    for builtin in ("frost (wakeml)", "lee (wakeml)", "median (wakeml)"):
        assert builtin in str(error.value)


def test_a_plugin_that_fails_to_import_is_named_and_the_others_still_work(site):
    install_fake(site, "fake-broken", {"wakeml.denoisers": {"broken": "fake_missing_module:Thing"}}, {})
    with pytest.raises(
        PluginError,
        match=r"denoiser 'broken' \(fake-broken 1\.0\) failed to import from fake_missing_module:Thing: ModuleNotFoundError",
    ):
        _denoised("broken")
    assert torch.isfinite(_denoised("median")).all()


def test_two_packages_claiming_one_name_must_be_chosen_between(site):
    install_fake(site, "fake-a", {"wakeml.denoisers": {"twin": "fake_a:Scaled"}}, {"fake_a": DENOISERS})
    install_fake(site, "fake-b", {"wakeml.denoisers": {"twin": "fake_b:Scaled"}}, {"fake_b": DENOISERS})
    with pytest.raises(
        ParameterError,
        match=r"is claimed by fake-a 1\.0 and fake-b 1\.0; choose one with sim\.denoiser=fake-a:twin or sim\.denoiser=fake-b:twin",
    ):
        _denoised("twin")
    assert torch.isfinite(_denoised("fake-b:twin")).all()
    # a qualified name also picks a built-in out from under a plugin that reuses its name
    install_fake(site, "fake-c", {"wakeml.denoisers": {"median": "fake_c:Scaled"}}, {"fake_c": DENOISERS})
    assert torch.isfinite(_denoised("wakeml:median")).all()


@pytest.mark.parametrize(
    ("name", "message"),
    [
        (
            "cropped",
            r"denoiser 'cropped' \(fake-bad 1\.0\) returned shape \(1, 75, 74\) for a \(B, H, W\) intensity, expected \(1, 75, 75\)",
        ),
        (
            "doubled",
            r"denoiser 'doubled' \(fake-bad 1\.0\) returned dtype torch\.float64 .* expected torch\.float32",
        ),
        ("poisoned", r"denoiser 'poisoned' \(fake-bad 1\.0\) returned NaN or Inf"),
    ],
)
def test_bad_plugin_output_is_an_error_naming_the_plugin(site, name, message):
    targets = {"cropped": "Cropped", "doubled": "Doubled", "poisoned": "Poisoned"}
    install_fake(
        site, "fake-bad", {"wakeml.denoisers": {name: f"fake_bad:{targets[name]}"}}, {"fake_bad": DENOISERS}
    )
    with pytest.raises(PluginError, match=message):
        _denoised(name)


def test_a_spectrum_plugin_reaches_the_sea(site):
    source = """
        from dataclasses import dataclass
        from wakeml.physics.spectra import Jonswap

        @dataclass(frozen=True)
        class Doubled:
            def peak_wavenumber(self, wind_speed, fetch):
                return Jonswap().peak_wavenumber(wind_speed, fetch)

            def __call__(self, k, wind_speed, fetch):
                return 2.0 * Jonswap()(k, wind_speed, fetch)
    """
    install_fake(site, "fake-sea", {"wakeml.spectra": {"doubled": "fake_sea:Doubled"}}, {"fake_sea": source})
    sim = {**SMALL_SIM, "precision": "float64"}
    base = simulate(Scene(seed=4), outputs=["sea_elevation"], sim=sim)["sea_elevation"]
    doubled = simulate(Scene(seed=4), outputs=["sea_elevation"], sim={**sim, "spectrum": "doubled"})[
        "sea_elevation"
    ]
    assert torch.allclose(doubled, base * 2**0.5)


class _ScenesWithPlugin(torch.utils.data.Dataset):
    """A dataset whose workers resolve a plugin by name, as training workers will."""

    def __init__(self, denoiser: str):
        self.denoiser = denoiser

    def __len__(self) -> int:
        return 2

    def __getitem__(self, index: int) -> torch.Tensor:
        sim = {**SMALL_SIM, "denoiser": self.denoiser, "components": {"scaled": {"gain": 3.0}}}
        return simulate(Scene(seed=index), outputs=["denoised"], sim=sim)["denoised"][0]


def test_plugins_reach_dataloader_workers(site):
    install_fake(
        site,
        "fake-workers",
        {"wakeml.denoisers": {"scaled": "fake_workers:Scaled"}},
        {"fake_workers": DENOISERS},
    )
    loader = torch.utils.data.DataLoader(
        _ScenesWithPlugin("scaled"), batch_size=2, num_workers=1, multiprocessing_context="spawn"
    )
    (batch,) = list(loader)
    assert batch.shape == (2, 57, 57) and torch.isfinite(batch).all()


def test_the_plugins_command_lists_groups_names_packages_and_versions(capsys):
    from wakeml.cli import main

    assert main(["plugins"]) == 0
    out = capsys.readouterr().out
    assert "| wakeml.denoisers  | median" in out and "wakeml.physics.denoise:Median" in out
    for group in plugins.GROUPS.values():
        assert group in out


@pytest.mark.slow
def test_the_documented_example_plugin_works_from_the_cli(tmp_path):
    target = tmp_path / "site"
    source = tmp_path / "wakeml-boxcar"  # a copy, so that building leaves the checkout clean
    shutil.copytree(EXAMPLE, source, ignore=shutil.ignore_patterns("build", "*.egg-info"))
    install = subprocess.run(
        [
            sys.executable,
            "-m",
            "pip",
            "install",
            "--quiet",
            "--no-deps",
            "--no-build-isolation",
            "--target",
            str(target),
            str(source),
        ],
        capture_output=True,
        text=True,
        check=False,
    )
    assert install.returncode == 0, install.stderr
    env = {**os.environ, "PYTHONPATH": os.pathsep.join([str(target), os.environ.get("PYTHONPATH", "")])}
    listing = subprocess.run(
        [sys.executable, "-m", "wakeml", "plugins"], capture_output=True, text=True, env=env, check=False
    )
    assert "| wakeml.denoisers  | boxcar" in listing.stdout and "wakeml-boxcar" in listing.stdout
    out = tmp_path / "boxcar.npz"
    small = ["sim.scene_size_m=240", "sim.grid_size=96", "sim.output_size=57"]
    run = subprocess.run(
        [
            sys.executable,
            "-m",
            "wakeml",
            "simulate",
            *small,
            "sim.denoiser=boxcar",
            "+sim.components.boxcar.size=3",
            "sim.noise_grid=output",  # the denoiser's output is then the layer itself
            f"out={out}",
        ],
        capture_output=True,
        text=True,
        env=env,
        check=False,
    )
    assert run.returncode == 0, run.stderr
    with np.load(out) as data:
        noisy = torch.from_numpy(data["noisy_intensity"])[None, None]
        expected = torch.nn.functional.avg_pool2d(
            torch.nn.functional.pad(noisy, (1, 1, 1, 1), mode="replicate"), 3, stride=1
        )
        assert np.allclose(data["denoised_intensity"], expected[0, 0].numpy(), rtol=1e-5)
    bad = subprocess.run(
        [
            sys.executable,
            "-m",
            "wakeml",
            "simulate",
            *small,
            "sim.denoiser=boxcar",
            "+sim.components.boxcar.size=40",
            f"out={out}",
        ],
        capture_output=True,
        text=True,
        env=env,
        check=False,
    )
    assert (
        bad.returncode == 2
        and "sim.components.boxcar.size = 40 px is outside its valid range [1, 31] px" in bad.stderr
    )


bm3d_installed = pytest.mark.skipif(
    not any(p.name == "bm3d" for p in plugins.installed("denoiser")),
    reason="the wakeml-bm3d plugin is not installed (pip install -e plugins/wakeml-bm3d)",
)


@bm3d_installed
def test_bm3d_plugin_from_the_cli_differs_from_the_median(tmp_path):
    small = ["sim.scene_size_m=240", "sim.grid_size=96", "sim.output_size=57"]
    outputs = {}
    for denoiser in ("median", "bm3d"):
        out = tmp_path / f"{denoiser}.npz"
        run = subprocess.run(
            [sys.executable, "-m", "wakeml", "simulate", *small, f"sim.denoiser={denoiser}", f"out={out}"],
            capture_output=True,
            text=True,
            check=False,
        )
        assert run.returncode == 0, run.stderr
        with np.load(out) as data:
            outputs[denoiser] = {k: data[k] for k in ("noisy_intensity", "denoised_intensity")}
    assert np.array_equal(outputs["median"]["noisy_intensity"], outputs["bm3d"]["noisy_intensity"])
    median, bm3d = outputs["median"]["denoised_intensity"], outputs["bm3d"]["denoised_intensity"]
    assert np.abs(median - bm3d).mean() > 0.01 * np.abs(median).mean()
    noisy = outputs["bm3d"]["noisy_intensity"]
    assert bm3d.var() < 0.5 * noisy.var()  # it does remove speckle


@bm3d_installed
def test_bm3d_is_installed_beside_a_single_wakeml():
    listing = subprocess.run(
        [sys.executable, "-m", "pip", "list", "--format=freeze"], capture_output=True, text=True, check=False
    )
    assert [line for line in listing.stdout.splitlines() if line.lower().startswith("wakeml==")] == [
        "wakeml==0.1.0"
    ]
    import wakeml

    assert Path(wakeml.__file__).resolve().parents[1] == ROOT
