"""The settings of ``python -m wakeml bench`` (``configs/bench.yaml``), one frozen, range-checked
dataclass per section.

Each is built from its composed section by ``from_mapping``: an unknown key fails by its full
name, lists become tuples, and a bad value fails at once with a one-line error naming its
key, the value and what is valid, before anything is measured. The defaults are
``bench.yaml``'s. Top-level keys are named ``bench.<key>``, a section's ``<section>.<key>``.
"""

from collections.abc import Mapping
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from wakeml.config import config_dir
from wakeml.data.grid import HEADINGS
from wakeml.errors import ParameterError, check_choice, check_range
from wakeml.scene import SCENE_RANGES, Scene
from wakeml.settings import as_tuple, field_names, flag, reject_unknown, whole_number
from wakeml.ships import SHIPS
from wakeml.simulator import FIDELITY_PRESETS, SimConfig

IMAGE_LAYERS = ("image", "noisy", "denoised")
"""The layers the accuracy protocol may train on: noise-free, speckled and denoised (I, I_n, I_d)."""

WAKE_SOLVERS = ("fft", "integral")

SECTIONS: tuple[str, ...] = (
    "simulator",
    "gmf",
    "wake_visibility",
    "fidelity",
    "stability",
    "training",
    "preset_accuracy",
    "wake_options",
)
"""The bench's sections, in the order they run; ``sections=all`` selects every one."""

QUICK_SECTIONS: tuple[str, ...] = ("simulator",)
"""The default: the simulator's cost per preset, its wakes, denoisers and data pipeline (minutes)."""

MAX_THREADS = 1024
MAX_WORKERS = 64


def threads(name: str, value: Any) -> int | None:
    """A torch thread count: a whole number, or None for all of torch's threads."""
    return None if value is None else whole_number(name, value, 1, MAX_THREADS)


def _section(cls: type, prefix: str, values: Mapping[str, Any] | None, **built: Any) -> Any:
    """``cls`` from one composed section: unknown keys fail by full name, lists become tuples,
    and ``built`` (nested settings already made) takes its keys' places."""
    values = dict(values or {})
    reject_unknown(prefix, values, field_names(cls))
    return cls(**{key: as_tuple(value) for key, value in values.items() if key not in built}, **built)


@dataclass(frozen=True)
class DataBenchSettings:
    """``data_bench``: streamed data against AlexNet's training speed, in the training section's ``training.md``.

    Attributes:
        fidelity: the preset the streamed scenes are simulated at.
        batch_size: scenes per batch.
        steps: training steps timed per pipeline (0 skips the section).
        workers: DataLoader worker counts timed.
        threads: torch threads the main process trains on (None: all).
        compile: stream with ``sim.compile=true``, as a long run would.
    """

    fidelity: str = "standard"
    batch_size: int = 16
    steps: int = 4
    workers: tuple[int, ...] = (0, 1, 2)
    threads: int | None = None
    compile: bool = True

    def __post_init__(self) -> None:
        check_choice("data_bench.fidelity", self.fidelity, list(FIDELITY_PRESETS))
        whole_number("data_bench.batch_size", self.batch_size, 1, 4096)
        whole_number("data_bench.steps", self.steps, 0, 100_000)
        for count in self.workers:
            whole_number("data_bench.workers", count, 0, MAX_WORKERS)
        threads("data_bench.threads", self.threads)
        flag("data_bench.compile", self.compile)


@dataclass(frozen=True)
class TrainingBenchSettings:
    """``training_bench``: training images per second of each experiment, streamed and in memory.

    Attributes:
        experiments: ``configs/experiment`` names (none skips the section).
        modes: the stream's ``data.stream.mode`` values timed: ``grid`` (the seed's values, each
            wake turned from a cached heading-0 solve) and ``continuous`` (every parameter drawn
            from its range, every wake solved anew).
        steps: training steps timed per pipeline (0 skips the section).
        workers: DataLoader worker counts timed.
        threads: torch threads the main process trains on (None: all).
    """

    experiments: tuple[str, ...] = ("smoke", "stream_cpu")
    modes: tuple[str, ...] = ("grid", "continuous")
    steps: int = 6
    workers: tuple[int, ...] = (0, 1)
    threads: int | None = None

    def __post_init__(self) -> None:
        known = sorted(path.stem for path in (config_dir() / "experiment").glob("*.yaml"))
        for experiment in self.experiments:
            check_choice("training_bench.experiments", experiment, known)
        for mode in self.modes:
            check_choice("training_bench.modes", mode, ["grid", "continuous"])
        whole_number("training_bench.steps", self.steps, 0, 100_000)
        for count in self.workers:
            whole_number("training_bench.workers", count, 0, MAX_WORKERS)
        threads("training_bench.threads", self.threads)

    @property
    def enabled(self) -> bool:
        """Whether there is anything to time."""
        return bool(self.experiments) and self.steps > 0


@dataclass(frozen=True)
class StabilitySettings:
    """``stability``: every corner of the parameter ranges in float32 against float64.

    Attributes:
        fidelity: the preset the corners are simulated at.
    """

    fidelity: str = "fast"

    def __post_init__(self) -> None:
        check_choice("stability.fidelity", self.fidelity, list(FIDELITY_PRESETS))


@dataclass(frozen=True)
class GmfSettings:
    """``gmf``: the open sea's simulated NRCS against empirical GMFs (``wakeml.bench.gmf``).

    Attributes:
        fidelity: the preset the scenes are simulated at.
        winds: U10 [m/s].
        directions: looks relative to the wind, phi [deg] (0: upwind, 90: crosswind, 180: downwind).
        incidences: [deg].
        seeds: seas per point.
    """

    fidelity: str = "standard"
    winds: tuple[float, ...] = (3.0, 5.0, 7.0, 10.0, 15.0)
    directions: tuple[float, ...] = (0.0, 45.0, 90.0, 135.0, 180.0)
    incidences: tuple[float, ...] = (20.0, 25.0, 30.0, 35.0, 40.0, 45.0)
    seeds: int = 2

    def __post_init__(self) -> None:
        check_choice("gmf.fidelity", self.fidelity, list(FIDELITY_PRESETS))
        low, high, unit = SCENE_RANGES["wind_speed"]
        for wind in self.winds:
            check_range("gmf.winds", wind, low, high, unit)
        for phi in self.directions:
            check_range("gmf.directions", phi, 0.0, 180.0, "deg")
        low, high, unit = SCENE_RANGES["incidence"]
        for theta in self.incidences:
            check_range("gmf.incidences", theta, low, high, unit)
        whole_number("gmf.seeds", self.seeds, 1, 1000)


@dataclass(frozen=True)
class VisibilitySettings:
    """``wake_visibility``: the wake's signal-to-clutter ratio per input (``wakeml.bench.visibility``).

    Attributes:
        fidelity: the preset the scenes are simulated at.
        scenes_per_ship: scenes drawn from the seed's grid per ship.
        near_m, far_m: the stretch of the wedge astern of the ship that is measured [m].
        seed: the draw of the scenes.
    """

    fidelity: str = "fast"
    scenes_per_ship: int = 12
    near_m: float = 40.0
    far_m: float = 440.0
    seed: int = 0

    def __post_init__(self) -> None:
        check_choice("wake_visibility.fidelity", self.fidelity, list(FIDELITY_PRESETS))
        whole_number("wake_visibility.scenes_per_ship", self.scenes_per_ship, 1, 4608)
        check_range("wake_visibility.near_m", self.near_m, 0.0, 5000.0, "m")
        check_range("wake_visibility.far_m", self.far_m, self.near_m + 10.0, 5000.0, "m")
        whole_number("wake_visibility.seed", self.seed, 0, 2**31)


@dataclass(frozen=True)
class FidelitySettings:
    """``fidelity``: cost against error per preset and wake solver, on the same seas.

    Attributes:
        repeats: timed repeats per cost (the quickest is kept).
        threads: CPU thread counts timed (None: all of torch's).
        gpu: also time each configuration on the CUDA device, when there is one.
    """

    repeats: int = 5
    threads: tuple[int | None, ...] = (1, None)
    gpu: bool = True

    def __post_init__(self) -> None:
        whole_number("fidelity.repeats", self.repeats, 1, 1000)
        if not self.threads:
            raise ParameterError("fidelity.threads = [] must name one or more thread counts (null: all)")
        for count in self.threads:
            threads("fidelity.threads", count)
        flag("fidelity.gpu", self.gpu)


@dataclass(frozen=True)
class Protocol:
    """The preset-accuracy training protocol (``preset_accuracy``), the same for every configuration.

    Attributes:
        ships: the classes (``scene.ship`` keys); all ten by default.
        speed_indices: which of each ship's six Table 1 speeds make wakes (0-5).
        headings: ship headings of the wakes [deg].
        train_per_wake, test_per_wake: scenes per wake in each set.
        wind_speeds: U10 values drawn per scene [m/s].
        incidences: incidence angles drawn per scene [deg].
        layers: the images trained and tested on, one network each (``image``, ``noisy``, ``denoised``).
        epochs, batch_size, learning_rate, width: the compact network's training (AdamW, one-cycle).
        batch: scenes simulated per call.
        seed: draws of wind, incidence and shuffling.
        configurations: (preset, wake solver) pairs compared; the last is the yardstick.
    """

    ships: tuple[str, ...] = tuple(SHIPS)
    speed_indices: tuple[int, ...] = (1, 4)
    headings: tuple[float, ...] = (60.0, 240.0)
    train_per_wake: int = 20
    test_per_wake: int = 5
    wind_speeds: tuple[float, ...] = (3.0, 6.0)
    incidences: tuple[float, ...] = (20.0, 32.5, 45.0)
    layers: tuple[str, ...] = ("image", "denoised")
    epochs: int = 12
    batch_size: int = 32
    learning_rate: float = 2e-3
    width: int = 16
    batch: int = 16
    seed: int = 0
    configurations: tuple[tuple[str, str], ...] = (
        ("fast", "fft"),
        ("standard", "fft"),
        ("standard", "integral"),
        ("reference", "integral"),
    )

    def __post_init__(self) -> None:
        unknown = [s for s in self.ships if s not in SHIPS]
        if unknown or len(self.ships) < 2:
            raise ParameterError(
                f"preset_accuracy.ships: {list(self.ships)} must name two or more of {', '.join(SHIPS)}"
            )
        if not self.speed_indices or any(not 0 <= i <= 5 for i in self.speed_indices):
            raise ParameterError(
                f"preset_accuracy.speed_indices: {list(self.speed_indices)} must index Table 1's six speeds (0-5)"
            )
        if not self.layers or any(layer not in IMAGE_LAYERS for layer in self.layers):
            raise ParameterError(
                f"preset_accuracy.layers: {list(self.layers)} must name one or more of {', '.join(IMAGE_LAYERS)}"
            )
        for key, scene_key in (
            ("headings", "heading"),
            ("wind_speeds", "wind_speed"),
            ("incidences", "incidence"),
        ):
            values = getattr(self, key)
            if not values:
                raise ParameterError(f"preset_accuracy.{key} = [] needs one or more values")
            low, high, unit = SCENE_RANGES[scene_key]
            for value in values:
                check_range(f"preset_accuracy.{key}", value, low, high, unit)
        for key in ("train_per_wake", "test_per_wake"):
            whole_number(f"preset_accuracy.{key}", getattr(self, key), 1, 100_000)
        whole_number("preset_accuracy.epochs", self.epochs, 1, 10_000)
        whole_number("preset_accuracy.batch_size", self.batch_size, 1, 4096)
        whole_number("preset_accuracy.width", self.width, 1, 1024)
        whole_number("preset_accuracy.batch", self.batch, 1, 4096)
        whole_number("preset_accuracy.seed", self.seed, 0, SCENE_RANGES["seed"][1])
        if not 0.0 < self.learning_rate < 1.0:
            raise ParameterError(f"preset_accuracy.learning_rate: {self.learning_rate} must be in (0, 1)")
        if not self.configurations:
            raise ParameterError("preset_accuracy.configurations: name at least one [preset, solver] pair")
        for pair in self.configurations:
            if len(pair) != 2 or pair[0] not in FIDELITY_PRESETS or pair[1] not in WAKE_SOLVERS:
                raise ParameterError(
                    f"preset_accuracy.configurations: {list(pair)} is not a [preset, solver] pair of "
                    f"{', '.join(FIDELITY_PRESETS)} and {', '.join(WAKE_SOLVERS)}"
                )

    @property
    def wakes(self) -> list[tuple[str, float, float]]:
        """The bank: (ship, speed [m/s], heading [deg]) of every wake."""
        return [
            (ship, SHIPS[ship].speeds[i], float(heading))
            for ship in self.ships
            for i in self.speed_indices
            for heading in self.headings
        ]


@dataclass(frozen=True)
class PresetAccuracySettings:
    """``preset_accuracy``: the accuracy each preset's data gives a small network.

    Attributes:
        sim: ``sim`` keys this section sets over the bench's (e.g. a smaller scene).
        protocol: the training protocol, from the section's other keys.
    """

    sim: dict[str, Any] = field(default_factory=dict)
    protocol: Protocol = field(default_factory=Protocol)

    @classmethod
    def from_mapping(cls, values: Mapping[str, Any] | None) -> "PresetAccuracySettings":
        """From the ``preset_accuracy`` section: ``sim`` and the protocol's keys, side by side."""
        values = dict(values or {})
        reject_unknown("preset_accuracy", values, field_names(Protocol) | {"sim"})
        own = {key: values.pop(key) for key in ("sim",) if key in values}
        if "sim" in own:
            own["sim"] = dict(own["sim"] or {})
        return cls(**own, protocol=_section(Protocol, "preset_accuracy", values))


OPTIONS: tuple[str, ...] = ("baseline", "ship_echo", "turbulent_wake", "breaking")
"""The options of ``wake_options``: every ship feature off, then each on alone."""


@dataclass(frozen=True)
class WakeOptionsSettings:
    """``wake_options``: the accuracy protocol with each ship feature off and on (``wakeml.bench.options``).

    Attributes:
        sim: ``sim`` keys this section sets over the bench's (by default the seed's 960 m scene
            at the ``fast`` preset, imaged at 96 px).
        options: which of ``OPTIONS`` are compared (``baseline``: every feature off, the seed's).
        breaking_fidelity: the preset the breaking share of the seed's wakes is measured at.
        breaking_steepness: the cap it is measured with (``sim.wake.breaking_steepness``).
        breaking_headings: the headings it is measured at, for every speed of the protocol's
            ships (the seed's 16 by default).
        protocol: the training protocol, from the section's other keys (as ``preset_accuracy``'s;
            its ``configurations`` are not used).
    """

    sim: dict[str, Any] = field(
        default_factory=lambda: {"fidelity": "fast", "scene_size_m": 960.0, "output_size": 96}
    )
    options: tuple[str, ...] = OPTIONS
    breaking_fidelity: str = "standard"
    breaking_steepness: float = 0.44
    breaking_headings: tuple[float, ...] = HEADINGS
    protocol: Protocol = field(default_factory=Protocol)

    def __post_init__(self) -> None:
        if not self.options:
            raise ParameterError(f"wake_options.options = [] must name one or more of {', '.join(OPTIONS)}")
        for option in self.options:
            check_choice("wake_options.options", option, list(OPTIONS))
        check_choice("wake_options.breaking_fidelity", self.breaking_fidelity, list(FIDELITY_PRESETS))
        check_range("wake_options.breaking_steepness", self.breaking_steepness, 0.05, 1.0)
        if not self.breaking_headings:
            raise ParameterError("wake_options.breaking_headings = [] needs one or more headings")
        low, high, unit = SCENE_RANGES["heading"]
        for heading in self.breaking_headings:
            check_range("wake_options.breaking_headings", heading, low, high, unit)

    @classmethod
    def from_mapping(cls, values: Mapping[str, Any] | None) -> "WakeOptionsSettings":
        """From the ``wake_options`` section: its own keys and the protocol's, side by side."""
        values = dict(values or {})
        own_keys = {"sim", "options", "breaking_fidelity", "breaking_steepness", "breaking_headings"}
        reject_unknown("wake_options", values, (field_names(Protocol) - {"configurations"}) | own_keys)
        own = {key: as_tuple(values.pop(key)) for key in own_keys if key in values}
        if "sim" in own:
            own["sim"] = dict(own["sim"] or {})
        return cls(**own, protocol=_section(Protocol, "wake_options", values))


@dataclass(frozen=True)
class BenchSettings:
    """Everything ``python -m wakeml bench`` measures and where it writes.

    Attributes:
        sections: the sections run (``SECTIONS``, or ``all``); by default the quick ``simulator``.
        scene: the scene the simulator's cost is measured on (its ship is replaced for the wakes).
        sim: the ``sim`` keys every section starts from (checked as a SimConfig).
        presets: fidelity presets of the simulator section, ``simulator.md`` (none skips it).
        repeats: timed repeats per cost (the quickest is kept).
        threads: torch threads of the simulator, fidelity and stability sections.
        wakes: also time the wake solvers and a scene with a cached wake.
        compiled: also time each preset with ``sim.compile=true`` (its first call compiles).
        denoisers: the denoise stage of each installed one (names not installed are skipped).
        out_dir: the folder of the tables and figures.
        data_bench, training_bench, stability, gmf, wake_visibility, fidelity, preset_accuracy,
            wake_options: the other sections.
    """

    sections: tuple[str, ...] = QUICK_SECTIONS
    scene: Scene = field(default_factory=Scene)
    sim: dict[str, Any] = field(default_factory=dict)
    presets: tuple[str, ...] = ("fast", "standard", "reference")
    repeats: int = 10
    threads: int = 1
    wakes: bool = True
    compiled: bool = True
    denoisers: tuple[str, ...] = ("median", "lee", "frost", "bm3d")
    out_dir: Path = Path("benchmarks/results")
    data_bench: DataBenchSettings = field(default_factory=DataBenchSettings)
    training_bench: TrainingBenchSettings = field(default_factory=TrainingBenchSettings)
    stability: StabilitySettings = field(default_factory=StabilitySettings)
    gmf: GmfSettings = field(default_factory=GmfSettings)
    wake_visibility: VisibilitySettings = field(default_factory=VisibilitySettings)
    fidelity: FidelitySettings = field(default_factory=FidelitySettings)
    preset_accuracy: PresetAccuracySettings = field(default_factory=PresetAccuracySettings)
    wake_options: WakeOptionsSettings = field(default_factory=WakeOptionsSettings)

    def __post_init__(self) -> None:
        sections = (self.sections,) if isinstance(self.sections, str) else tuple(self.sections)
        if sections == ("all",):
            sections = SECTIONS
        for name in sections:
            check_choice("bench.sections", name, [*SECTIONS, "all"] if len(sections) == 1 else list(SECTIONS))
        object.__setattr__(self, "sections", tuple(s for s in SECTIONS if s in sections))
        SimConfig.from_mapping(self.sim)
        SimConfig.from_mapping(self.preset_accuracy_sim)
        SimConfig.from_mapping(self.wake_options_sim)
        for preset in self.presets:
            check_choice("bench.presets", preset, list(FIDELITY_PRESETS))
        whole_number("bench.repeats", self.repeats, 1, 100_000)
        whole_number("bench.threads", self.threads, 1, MAX_THREADS)
        flag("bench.wakes", self.wakes)
        flag("bench.compiled", self.compiled)
        object.__setattr__(self, "out_dir", Path(self.out_dir))

    @property
    def preset_accuracy_sim(self) -> dict[str, Any]:
        """The ``sim`` keys of the preset-accuracy section: the bench's, with the section's over them."""
        return {**self.sim, **self.preset_accuracy.sim}

    @property
    def wake_options_sim(self) -> dict[str, Any]:
        """The ``sim`` keys of the wake-options section: the bench's, with the section's over them."""
        return {**self.sim, **self.wake_options.sim}

    @classmethod
    def from_mapping(cls, values: Mapping[str, Any]) -> "BenchSettings":
        """From the composed ``bench.yaml`` (``wakeml.config.to_container``)."""
        values = dict(values)
        return _section(
            cls,
            "bench",
            values,
            scene=Scene.from_mapping(values.get("scene") or {}),
            sim=dict(values.get("sim") or {}),
            data_bench=_section(DataBenchSettings, "data_bench", values.get("data_bench")),
            training_bench=_section(TrainingBenchSettings, "training_bench", values.get("training_bench")),
            stability=_section(StabilitySettings, "stability", values.get("stability")),
            gmf=_section(GmfSettings, "gmf", values.get("gmf")),
            wake_visibility=_section(VisibilitySettings, "wake_visibility", values.get("wake_visibility")),
            fidelity=_section(FidelitySettings, "fidelity", values.get("fidelity")),
            preset_accuracy=PresetAccuracySettings.from_mapping(values.get("preset_accuracy")),
            wake_options=WakeOptionsSettings.from_mapping(values.get("wake_options")),
        )
