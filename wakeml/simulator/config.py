"""Simulator settings: radar, grid, components and the fidelity presets (docs/design.md §4)."""

import dataclasses
import math
from dataclasses import dataclass, field
from typing import Any, Literal

import torch

from wakeml import plugins
from wakeml.errors import ParameterError, check_choice, check_range
from wakeml.settings import field_names, flag, reject_unknown
from wakeml.simulator.platforms import PLATFORM_KEYS, PLATFORMS


def quick_fft_size(n: int) -> int:
    """The least size >= n with no prime factor above 7, whose FFT takes the quick radix passes."""
    size = n
    while True:
        rest = size
        for prime in (2, 3, 5, 7):
            while rest % prime == 0:
                rest //= prime
        if rest == 1:
            return size
        size += 1


@dataclass(frozen=True)
class Fidelity:
    """What a fidelity preset fixes.

    Attributes:
        grid_size: internal grid points per side (the scene is grid_size^2).
        precision: ``float32`` or ``float64`` for the whole simulation.
        wake_solver: ``fft`` or ``integral``.
        facet_table: nodes per axis of the table the facet NRCS is read from (0: every pixel
            evaluated; ``wakeml.simulator.backscatter``).
    """

    grid_size: int
    precision: Literal["float32", "float64"]
    wake_solver: Literal["fft", "integral"]
    facet_table: int


FIDELITY_PRESETS: dict[str, Fidelity] = {
    # 3.0 m cells: just finer than the 3.3 m resolution; short sea waves alias least cost.
    # The facet tables' nodes keep their error (5e-4 and 8e-4 on the NRCS) a few hundred
    # times below each preset's own distance from reference.
    "fast": Fidelity(grid_size=320, precision="float32", wake_solver="fft", facet_table=64),
    # 1.875 m cells: the resolution is sampled at 1.76 cells per FWHM.
    "standard": Fidelity(grid_size=512, precision="float32", wake_solver="fft", facet_table=96),
    # 0.94 m cells in float64, the undamped far-field wake, every facet evaluated: the
    # yardstick for the others.
    "reference": Fidelity(grid_size=1024, precision="float64", wake_solver="integral", facet_table=0),
}


@dataclass(frozen=True)
class WakeConfig:
    """How the ship's Kelvin wake is computed (see ``wakeml.simulator.wake``).

    Attributes:
        solver: ``fft`` or ``integral``; ``None`` takes the fidelity preset's.
        hull_form: ``wigley`` (default) or ``wall_sided``.
        fft_pad: side of the FFT solver's periodic domain, in scenes.
        fft_damping_bins: its Rayleigh damping, in units of that domain's dk.
        fft_compensate_damping: undo that damping along the track (exp(+eps x) downstream).
        integral_oversampling: theta samples per the phase-derivative minimum.
        integral_damping: the integral solver's Rayleigh damping [1/m] (0: none).
        cache_size: how many wakes to keep; a wake depends on ship, speed and heading only.
        rotate: solve each (ship, speed) once at heading 0 and turn it to every heading
            (``wakeml.simulator.wake.RotatedWakeSolver``); ``None``: on for the ``fft`` solver,
            off for ``integral`` (whose exactness the interpolation would spoil).
        ship_frame_cache_size: how many heading-0 wakes to keep (the seed's grid has 60
            ships x speeds; each takes 9 fields of the rotated grid, 25 MB at ``standard``).
        heading_cache_size: how many headings' bicubic sampling matrices a rotated solver
            keeps; they do not depend on the ship (the seed's grid has 16 headings; each takes
            17 MB at ``fast``, 43 MB at ``standard``: 0.27 and 0.69 GB for 16, per simulator).
            0 where headings never repeat (a continuous stream with ``rotate`` set on).
        breaking: cap the wake's waves at ``breaking_steepness`` (``wakeml.physics.breaking``);
            off in the seed's experiments.
        breaking_steepness: the limiting ak; 0.44 is the Stokes wave of greatest height
            (``wakeml.physics.breaking.STOKES_LIMIT_STEEPNESS``, 0.443).
        echo_rcs_dbsm: the ship echo's radar cross-section [dB m^2] (``sim.ship_echo``); ``None``
            takes Skolnik's fit to the hull's displacement and the radar's frequency.
        turbulent_damping: the fraction of the Bragg spectrum the turbulent wake
            (``sim.turbulent_wake``) removes on the track at the stern.
        turbulent_relaxation_m: the distance behind the stern over which that damping relaxes
            by 1/e [m].
        turbulent_width_exponent: p of the band's width B (1 + s/B)^p at s behind the stern.
    """

    solver: Literal["fft", "integral"] | None = None
    hull_form: Literal["wigley", "wall_sided"] = "wigley"
    fft_pad: int = 4
    fft_damping_bins: float = 0.5
    fft_compensate_damping: bool = True
    integral_oversampling: float = 2.0
    integral_damping: float = 0.0
    cache_size: int = 32
    rotate: bool | None = None
    ship_frame_cache_size: int = 64
    heading_cache_size: int = 16
    breaking: bool = False
    breaking_steepness: float = 0.44
    echo_rcs_dbsm: float | None = None
    turbulent_damping: float = 0.5
    turbulent_relaxation_m: float = 10_000.0
    turbulent_width_exponent: float = 0.2

    def __post_init__(self) -> None:
        flag("sim.wake.breaking", self.breaking)
        check_range("sim.wake.breaking_steepness", self.breaking_steepness, 0.05, 1.0)
        if self.echo_rcs_dbsm is not None:
            check_range("sim.wake.echo_rcs_dbsm", self.echo_rcs_dbsm, -20.0, 100.0, "dB m^2")
        check_range("sim.wake.turbulent_damping", self.turbulent_damping, 0.0, 0.99)
        check_range("sim.wake.turbulent_relaxation_m", self.turbulent_relaxation_m, 10.0, 1e6, "m")
        check_range("sim.wake.turbulent_width_exponent", self.turbulent_width_exponent, 0.0, 1.0)
        if self.rotate is not None:
            flag("sim.wake.rotate", self.rotate)
        check_range("sim.wake.ship_frame_cache_size", self.ship_frame_cache_size, 0, 100_000)
        check_range("sim.wake.heading_cache_size", self.heading_cache_size, 0, 100_000)
        if self.solver is not None:
            check_choice("sim.wake.solver", self.solver, ["fft", "integral"])
        check_choice("sim.wake.hull_form", self.hull_form, ["wigley", "wall_sided"])
        check_range("sim.wake.fft_pad", self.fft_pad, 2, 16)
        check_range("sim.wake.fft_damping_bins", self.fft_damping_bins, 0.05, 10.0)
        check_range("sim.wake.integral_oversampling", self.integral_oversampling, 1.0, 10.0)
        check_range("sim.wake.integral_damping", self.integral_damping, 0.0, 0.1, "1/m")
        check_range("sim.wake.cache_size", self.cache_size, 0, 100_000)


@dataclass(frozen=True)
class RadarConfig:
    """The radar; its defaults are the seed's TerraSAR-X (``wakeml.simulator.platforms``, docs/physics.md §4).

    Attributes:
        frequency_hz: carrier frequency [Hz].
        polarisation: ``HH`` (the seed's) or ``VV``.
        altitude_m: platform altitude H [m].
        platform_velocity: V [m/s].
        resolution_az_m, resolution_rg_m: resolution in azimuth and ground range, as FWHM
            of a Gaussian impulse response [m].
        looks: looks of the product the resolution is that of (its ENL), before the image
            is resampled to the output grid.
        nesz_db: noise-equivalent sigma zero [dB]: the mean NRCS of the receiver's thermal noise.
        thermal_noise: add that noise to the noisy variants (N5).
        unresolved_tilt: also tilt each facet by the waves between the grid's shortest and
            ``k_B / tilt_cutoff_ratio`` (R15: a three-point average over their slopes, which
            costs about five times the NRCS stage).
        tilt_cutoff_ratio: N of that cut-off, k_d = k_B / N (two-scale models use 3 to 5).
        breaking_zones: add the non-Bragg return of breaking zones (R16, Kudryavtsev et al.
            2003), the same at both polarisations; off leaves Bragg scattering alone.
        permittivity_real, permittivity_imag: sea-water relative permittivity.
        min_local_incidence_deg: local incidence below which Bragg is evaluated at this angle [deg].
        hydrodynamic_modulation: apply the hydrodynamic MTF (R8).
        relaxation_rate: hydrodynamic relaxation rate mu [1/s].
        velocity_bunching: apply velocity bunching (R12).
        range_to_velocity_s: R/V [s]; ``None`` takes the flat-earth H/(V cos theta) (R1).
        bunching_margin_m: azimuth margin [m] each side of the scene over which velocity
            bunching runs, so that a wake's displaced return neither wraps nor is lost.
    """

    frequency_hz: float = 9.65e9
    polarisation: Literal["HH", "VV"] = "HH"
    altitude_m: float = 514e3
    platform_velocity: float = 7600.0
    resolution_az_m: float = 3.3
    resolution_rg_m: float = 3.3
    looks: float = 1.0
    nesz_db: float = -19.0
    thermal_noise: bool = True
    unresolved_tilt: bool = False
    tilt_cutoff_ratio: float = 3.0
    breaking_zones: bool = True
    permittivity_real: float = 49.0
    permittivity_imag: float = 35.5
    min_local_incidence_deg: float = 15.0
    hydrodynamic_modulation: bool = True
    relaxation_rate: float = 0.5
    velocity_bunching: bool = True
    range_to_velocity_s: float | None = None
    bunching_margin_m: float = 120.0

    def __post_init__(self) -> None:
        check_range("sim.radar.frequency_hz", self.frequency_hz, 1e9, 40e9, "Hz")
        check_choice("sim.radar.polarisation", self.polarisation, ["HH", "VV"])
        check_range("sim.radar.altitude_m", self.altitude_m, 1e3, 2e6, "m")
        check_range("sim.radar.platform_velocity", self.platform_velocity, 50.0, 8000.0, "m/s")
        check_range("sim.radar.resolution_az_m", self.resolution_az_m, 0.1, 100.0, "m")
        check_range("sim.radar.resolution_rg_m", self.resolution_rg_m, 0.1, 100.0, "m")
        check_range("sim.radar.looks", self.looks, 1.0, 1000.0)
        check_range("sim.radar.nesz_db", self.nesz_db, -60.0, 0.0, "dB")
        check_range("sim.radar.tilt_cutoff_ratio", self.tilt_cutoff_ratio, 1.5, 20.0)
        check_range("sim.radar.permittivity_real", self.permittivity_real, 1.0, 200.0)
        check_range("sim.radar.permittivity_imag", self.permittivity_imag, 0.0, 200.0)
        check_range("sim.radar.min_local_incidence_deg", self.min_local_incidence_deg, 1.0, 30.0, "deg")
        check_range("sim.radar.relaxation_rate", self.relaxation_rate, 0.0, 10.0, "1/s")
        if self.range_to_velocity_s is not None:
            check_range("sim.radar.range_to_velocity_s", self.range_to_velocity_s, 0.0, 500.0, "s")
        check_range("sim.radar.bunching_margin_m", self.bunching_margin_m, 0.0, 2000.0, "m")

    @property
    def permittivity(self) -> complex:
        """Complex relative permittivity."""
        return complex(self.permittivity_real, self.permittivity_imag)

    @property
    def nesz(self) -> float:
        """The noise-equivalent sigma zero, linear; 0 when thermal noise is off."""
        return 10.0 ** (self.nesz_db / 10.0) if self.thermal_noise else 0.0

    @property
    def bunches(self) -> bool:
        """Whether velocity bunching moves any return (it is on, and R/V is not 0)."""
        return self.velocity_bunching and self.range_to_velocity_s != 0


def default_components() -> dict[str, dict[str, Any]]:
    """Every built-in component's parameters with their defaults, by component name.

    The component classes state them (``wakeml.physics``); ``configs/sim/sar.yaml``
    lists the same values for users to read, and a test holds the two equal.
    """
    return plugins.builtin_defaults()


@dataclass(frozen=True)
class SimConfig:
    """Everything the simulator needs beyond the scenes.

    Attributes:
        name: the simulator (``sar``).
        fidelity: preset name, see ``FIDELITY_PRESETS``.
        platform: the SAR whose published parameters fill ``radar`` (``PLATFORMS``);
            any ``sim.radar.*`` key given overrides them.
        grid_size, precision: override the preset's when not ``None``.
        facet_table: nodes per axis of the table of the facet NRCS over each scene's slopes
            (``wakeml.simulator.backscatter``): a few thousandths of the pixels' work, within
            2e-4 (relative L2) of evaluating every pixel; 0 evaluates every pixel; ``None``
            takes the preset's.
        scene_size_m: side of the square scene [m].
        output_size: output pixels per side.
        fetch_m: fetch F [m] of the wind sea.
        spectrum, spreading, speckle, denoiser: component names.
        bragg_spectrum, bragg_spreading: the omnidirectional spectrum and the spreading of
            the Bragg-scale waves the radar resonates with (``wakeml.spectra`` and
            ``wakeml.spreading`` names), apart from the resolved sea's ``spectrum`` and
            ``spreading``; ``None`` uses the sea's.
        components: parameters of each component, by component name; the built-ins'
            defaults (``default_components``) unless set.
        radar: the radar.
        wake: the ship wake.
        cache_size: how many per-wind sea spectra to keep (they do not depend on the seed).
        noise_grid: where speckle, thermal noise and the denoiser act: ``native`` (the seed's
            order: on a grid of the resolution cell's size, 960 m / 3.3 m, 294 px, and then the
            image is interpolated to ``output_size``) or ``output`` (on the output grid itself).
        sea_draws: how the sea's random amplitudes are drawn: ``grid`` (one generator over
            the n x n grid, the quickest) or ``wavenumber`` (each Fourier bin keyed by its
            wavenumber, so every grid size over one scene draws the same sea and presets
            can be compared pixel by pixel; about 10x the cost of the draw).
        compile: fuse the per-pixel work of the facet NRCS, velocity bunching and the speckle
            and thermal noise (where they do not run in C, ``native``) and the median filter with
            ``torch.compile``
            (``wakeml.simulator.kernels``): a few seconds of compilation once per process
            (cached on disk across processes), then about 0.9 of the eager time at ``fast``
            and ``standard`` and about half at ``reference`` (one thread, README's cost table). Off,
            every stage runs eagerly; the two agree to float rounding.
        native: run velocity bunching, the speckle's draws, the facet table's reads and the
            resize to the output by their C kernels (``wakeml.native``, built on first use with
            the machine's C compiler): bunching in 0.4 times the time of its tensor operations on
            one thread, the speckle and thermal noise of float32 scenes in about 0.3 times the
            time of their eager arithmetic (``wakeml.physics.speckle_native``) from uniforms
            drawn in 0.07 times torch's time, torch's numbers bit for bit
            (``wakeml.physics.uniforms_native``), the facet NRCS of
            float32 scenes read off its table and mixed in about 0.6 times the time of its tensor
            operations (``wakeml.physics.facet_table_native``), and each image resized in about
            0.65 times the time of its sparse products (``wakeml.physics.resize_native``, float32
            and float64); false, or where no compiler built them, the
            tensor operations run. The two agree to float rounding. The median filter has its
            own switch, ``sim.components.median.native``.
        reuse_memory: keep freed memory in the process's heap for reuse rather than return it
            to the system (``wakeml.simulator.memory``; glibc only, process-wide): a scene's
            large temporaries then no longer fault their pages in anew, about 0.8 times the
            time of a scene; the process keeps the memory of its largest moment.
        ship_echo: image the ship itself, displaced in azimuth by its line-of-sight speed
            (``wakeml.physics.ship_echo``); off in the seed's experiments.
        turbulent_wake: damp the Bragg waves in a band behind the hull
            (``wakeml.physics.turbulent_wake``); off in the seed's experiments.
    """

    name: str = "sar"
    fidelity: str = "standard"
    platform: str = "terrasar_x"
    grid_size: int | None = None
    precision: Literal["float32", "float64"] | None = None
    facet_table: int | None = None
    scene_size_m: float = 960.0
    output_size: int = 227
    fetch_m: float = 20_000.0
    spectrum: str = "jonswap"
    spreading: str = "cos2s"
    speckle: str = "k"
    denoiser: str = "median"
    bragg_spectrum: str | None = "elfouhaily"
    bragg_spreading: str | None = "elfouhaily"
    components: dict[str, dict[str, Any]] = field(default_factory=default_components)
    radar: RadarConfig = None  # type: ignore[assignment]  # None: the platform's radar
    wake: WakeConfig = field(default_factory=WakeConfig)
    cache_size: int = 64
    sea_draws: str = "grid"
    noise_grid: str = "native"
    compile: bool = False
    native: bool = True
    reuse_memory: bool = True
    ship_echo: bool = False
    turbulent_wake: bool = False

    def __post_init__(self) -> None:
        flag("sim.ship_echo", self.ship_echo)
        flag("sim.turbulent_wake", self.turbulent_wake)
        check_choice("sim.fidelity", self.fidelity, list(FIDELITY_PRESETS))
        check_choice("sim.platform", self.platform, list(PLATFORMS))
        if self.radar is None:
            object.__setattr__(self, "radar", RadarConfig(**PLATFORMS[self.platform].radar))
        check_choice("sim.sea_draws", self.sea_draws, ["grid", "wavenumber"])
        check_choice("sim.noise_grid", self.noise_grid, ["native", "output"])
        flag("sim.compile", self.compile)
        flag("sim.native", self.native)
        flag("sim.reuse_memory", self.reuse_memory)
        if self.grid_size is not None:
            check_range("sim.grid_size", self.grid_size, 64, 4096)
        if self.precision is not None:
            check_choice("sim.precision", self.precision, ["float32", "float64"])
        table = self.facet_table
        if table is not None and (
            isinstance(table, bool) or not isinstance(table, int) or not (table == 0 or 16 <= table <= 4096)
        ):
            raise ParameterError(
                f"sim.facet_table = {table!r} must be 0 (every pixel evaluated) or an integer "
                "number of nodes per axis within [16, 4096]"
            )
        check_range("sim.scene_size_m", self.scene_size_m, 100.0, 10_000.0, "m")
        check_range("sim.output_size", self.output_size, 16, 2048, "px")
        check_range("sim.fetch_m", self.fetch_m, 1e3, 2e5, "m")
        check_range("sim.cache_size", self.cache_size, 0, 100_000)
        if self.output_size > self.resolved_grid_size:
            raise ParameterError(
                f"sim.output_size = {self.output_size} exceeds the internal grid of {self.resolved_grid_size} points"
            )
        spacing = self.grid_spacing_m
        finest = min(self.radar.resolution_az_m, self.radar.resolution_rg_m)
        if spacing > finest:
            raise ParameterError(
                f"internal grid spacing {spacing:.3g} m (sim.scene_size_m / sim.grid_size) is coarser than "
                f"the {finest:g} m resolution; raise sim.grid_size to at least "
                f"{math.ceil(self.scene_size_m / finest)}"
            )

    @property
    def resolved_grid_size(self) -> int:
        """Internal grid points per side, from the preset unless overridden."""
        return int(self.grid_size or FIDELITY_PRESETS[self.fidelity].grid_size)

    @property
    def dtype(self) -> torch.dtype:
        """Working precision, from the preset unless overridden."""
        precision = self.precision or FIDELITY_PRESETS[self.fidelity].precision
        return torch.float64 if precision == "float64" else torch.float32

    @property
    def wake_solver(self) -> str:
        """Wake solver, from the preset unless overridden."""
        return self.wake.solver or FIDELITY_PRESETS[self.fidelity].wake_solver

    @property
    def resolved_facet_table(self) -> int:
        """Nodes per axis of the facet NRCS table (0: none), from the preset unless overridden."""
        if self.facet_table is not None:
            return int(self.facet_table)
        return FIDELITY_PRESETS[self.fidelity].facet_table

    @property
    def grid_spacing_m(self) -> float:
        """Internal grid spacing [m]."""
        return self.scene_size_m / self.resolved_grid_size

    @property
    def pixel_spacing_m(self) -> float:
        """Output pixel spacing [m]."""
        return self.scene_size_m / self.output_size

    @property
    def native_size(self) -> int:
        """Pixels per side of the grid of the resolution cell's size (``noise_grid=native``):
        the scene over the geometric mean of the two resolutions, at least 16, rounded up to
        the next size with no prime factor above 7 (``quick_fft_size``), at most the internal
        grid's. The response is sampled there by an inverse FFT of that size: 960 m / 3.3 m
        gives 291 = 3 x 97, whose transform took four times that of 294 = 2 x 3 x 7^2 (pixels
        of 3.27 m, still no larger than the cell, so one look each)."""
        cell = math.sqrt(self.radar.resolution_az_m * self.radar.resolution_rg_m)
        cells = max(16, round(self.scene_size_m / cell))
        return min(self.resolved_grid_size, quick_fft_size(cells))

    @property
    def noise_size(self) -> int:
        """Pixels per side of the grid speckle, thermal noise and the denoiser act on."""
        return self.native_size if self.noise_grid == "native" else self.output_size

    @property
    def sensor_looks(self) -> float:
        """Independent looks in one pixel of the noise grid (N6): the product's looks times the
        resolution cells a pixel averages, L = L_product max(1, dx^2 / (rho_az rho_rg))."""
        spacing = self.scene_size_m / self.noise_size
        cells = spacing**2 / (self.radar.resolution_az_m * self.radar.resolution_rg_m)
        return self.radar.looks * max(1.0, cells)

    def speckle_params(self) -> dict[str, Any]:
        """The speckle model's parameters, ``looks`` from the sensor (``sensor_looks``) unless set."""
        params = self.component_params(self.speckle)
        if "looks" in params and params["looks"] is None:
            params["looks"] = round(self.sensor_looks, 4)
        return params

    def component_params(self, name: str) -> dict[str, Any]:
        """Parameters of component ``name`` (empty if none are set)."""
        return dict(self.components.get(name) or {})

    def to_dict(self) -> dict[str, Any]:
        """Plain, JSON-ready dict of every setting."""
        return dataclasses.asdict(self)

    @classmethod
    def from_mapping(cls, values: dict[str, Any] | None) -> "SimConfig":
        """Build from a (Hydra) mapping; unknown keys fail by name."""
        values = dict(values or {})
        reject_unknown("sim", values, field_names(cls))
        radar = dict(values.pop("radar", None) or {})
        reject_unknown("sim.radar", radar, field_names(RadarConfig))
        platform = values.get("platform", cls.platform)
        check_choice("sim.platform", platform, list(PLATFORMS))
        # A platform key left null (the YAML's default) is the platform's; one given overrides it.
        given = {key: value for key, value in radar.items() if value is not None or key not in PLATFORM_KEYS}
        radar = {**PLATFORMS[platform].radar, **given}
        wake = dict(values.pop("wake", None) or {})
        reject_unknown("sim.wake", wake, field_names(WakeConfig))
        components = default_components()
        for name, params in dict(values.pop("components", None) or {}).items():
            components[name] = {**components.get(name, {}), **dict(params or {})}
        return cls(**values, components=components, radar=RadarConfig(**radar), wake=WakeConfig(**wake))
