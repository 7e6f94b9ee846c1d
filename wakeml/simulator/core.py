"""Scene -> layers: ``SarSimulator`` builds its stages once, then runs those a plan needs, in order.

``plan`` states the layers, the stages that make them and their order; each stage
is its own module (``sea``, ``backscatter``, ``imaging``; docs/physics.md §2-7).
``get_simulator`` and ``simulate`` are the functional front (docs/design.md §3.7).
"""

import json
import math
import threading
import time
from collections.abc import Callable, Iterable, Sequence
from concurrent.futures import wait
from dataclasses import dataclass, field
from typing import Any

import torch
from torch import Tensor

from wakeml import plugins
from wakeml.physics import resize_native, speckle_native, uniforms_native
from wakeml.physics.kelvin import Hull
from wakeml.physics.resolution import resize_images
from wakeml.physics.speckle import (
    GammaSpeckle,
    Inversion,
    KSpeckle,
    draw_uniforms,
    speckled_intensity,
    thermal_inversions,
    thermal_noise,
)
from wakeml.plugins.contracts import OmnidirectionalSpectrum, Simulator, Spreading
from wakeml.scene import Scene
from wakeml.ships import NO_SHIP, SHIPS
from wakeml.simulator.backscatter import Backscatter
from wakeml.simulator.batch import SceneBatch, stack
from wakeml.simulator.cache import LruCache
from wakeml.simulator.config import SimConfig
from wakeml.simulator.grid import SimGrid
from wakeml.simulator.imaging import (
    Imaging,
    noise_generators,
    normalise,
    range_to_velocity,
    speckle_generators,
)
from wakeml.simulator.kernels import fused, scene_by_scene
from wakeml.simulator.memory import MMAP_THRESHOLD_BYTES, reuse_freed_memory
from wakeml.simulator.plan import Plan
from wakeml.simulator.sea import SeaSynthesis, add_wake
from wakeml.simulator.ship import ShipEcho, bragg_damping, capped_wake
from wakeml.simulator.threads import simulation_pool
from wakeml.simulator.wake import WakeGrid, WakeSolver, solver_of


@dataclass
class _Run:
    """What one ``simulate`` call has computed so far.

    Attributes:
        batch: the scenes.
        plan: what is computed.
        beta: R/V [s], (B, 1, 1).
        wake: the ships' wake fields on the wake grid; None when no scene has a ship.
        layers: the layers made so far, and ``reference_nrcs``.
        sea: the fields the radar reads, on the margin-extended grid, wake included.
        nrcs: sigma0 on the margin-extended grid.
        noise_grid: the layers on the grid speckle and the denoiser act on.
        ship: per-scene figures of the ship features, (B,) each (``SarSimulator.simulate``).
    """

    batch: SceneBatch
    plan: Plan
    beta: Tensor
    wake: dict[str, Tensor] | None
    layers: dict[str, Tensor] = field(default_factory=dict)
    sea: dict[str, Tensor] = field(default_factory=dict)
    nrcs: Tensor | None = None
    noise_grid: dict[str, Tensor] = field(default_factory=dict)
    ship: dict[str, Tensor] = field(default_factory=dict)


MAX_BATCH_THREADS = 4
"""The most Python threads a batch runs in: each holds Python's lock while it dispatches an op
(some thousand a scene), so past a few, threads wait on one another rather than on the cores;
a many-core machine gives each part several torch threads instead."""


CHUNK_PLANE_BYTES = MMAP_THRESHOLD_BYTES // 2
"""The most bytes one of a chunk's real planes on the margin-extended grid may hold on the CPU:
half the allocator's mmap threshold (``wakeml.simulator.memory``). A tensor above the threshold
gets fresh pages at every allocation, faulted in and zeroed on first touch, and gives them back
when freed. At ``reference`` (a 10 MiB float64 plane) a batch of 8 in one piece cost 1.14 times
a single scene per scene eager and 1.13 times compiled: its sea stage rose from 57 to 87 ms a
scene, the margins' copy alone from 5 to 23-36 ms, with 7,700-10,000 page faults a scene. Below
the threshold, chunks of 2 there (20 MiB planes) still cost 1.03 times chunks of 1 compiled (the
quickest of 6 batches, 147.0 against 142.6 ms a scene) and were level eager, hence half; at
``standard`` (1.25 MiB), chunks of 8 and 16 are level, and 32 scenes in one piece cost 1.13
(eager) and 1.22 (compiled) times 16."""


class _Clock(threading.local):
    """The stage timings of the call the current thread runs (``SarSimulator._timed``)."""

    def __init__(self) -> None:
        self.timings: dict[str, float] = {}
        self.nested = 0.0


class SarSimulator:
    """The built-in SAR scene simulator (``sim.name=sar``).

    Holds the grid, the components, the stages and two bounded caches: the
    per-wind sea spectra and per-incidence transfer functions, and the wakes,
    none of which depend on the seed.

    The speckle model, the denoiser and the wake solver are called through their
    attributes at every run; the spectrum and the spreading are fixed at
    construction, since the cached spectra are made from them.

    Args:
        config: simulator settings (defaults if ``None``).
        device: where the physics runs.
    """

    def __init__(self, config: SimConfig | dict[str, Any] | None = None, device: torch.device | str = "cpu"):
        if not isinstance(config, SimConfig):
            config = SimConfig.from_mapping(config)
        self.config = config
        self.device = torch.device(device)
        self.dtype = config.dtype
        if config.reuse_memory and self.device.type == "cpu":
            reuse_freed_memory()
        spectrum = plugins.build("spectrum", config.spectrum, config.component_params(config.spectrum))
        spreading = plugins.build("spreading", config.spreading, config.component_params(config.spreading))
        bragg_spectrum = (
            spectrum
            if config.bragg_spectrum in (None, config.spectrum)
            else plugins.build(
                "spectrum", config.bragg_spectrum, config.component_params(config.bragg_spectrum)
            )
        )
        bragg = config.bragg_spreading
        bragg_spreading = (
            spreading
            if bragg is None or bragg == config.spreading
            else plugins.build("spreading", bragg, config.component_params(bragg))
        )
        self.speckle = plugins.build("speckle", config.speckle, config.speckle_params())
        self.denoiser = plugins.build("denoiser", config.denoiser, config.component_params(config.denoiser))
        # Only wakeml's own filters are known to be plain tensor code that inductor can fuse.
        self._denoise = fused(self.denoiser.__call__, config.compile and plugins.is_own(self.denoiser))
        # With sim.compile, a built-in speckle model's draws and the thermal noise run as one
        # fused expression of uniforms drawn beforehand (torch.compile cannot trace a generator).
        self._speckled = fused(speckled_intensity, True) if config.compile else None
        self._inversions_of: object = None
        self._inversions: tuple[Inversion, ...] = ()
        self.wake_solver: WakeSolver = solver_of(config.wake_solver, config.wake)
        self.grid = SimGrid(config, self.device)
        spectra: LruCache[Any] = LruCache(config.cache_size)
        self._sea = SeaSynthesis(config, self.grid, spectrum, spreading, spectra)
        self._backscatter = Backscatter(
            config, bragg_spectrum, bragg_spreading, spectra, self.device, self.grid.band[1]
        )
        self._imaging = Imaging(config, self.grid)
        self._echo = ShipEcho(config, self.dtype, self.device)
        self._wakes: LruCache[tuple[dict[str, Tensor], float]] = LruCache(config.wake.cache_size)
        self._stages: dict[str, Callable[[_Run], None]] = {
            "sea": self._run_sea,
            "nrcs": self._run_nrcs,
            "intensity": self._run_intensity,
            "speckle": self._run_speckle,
            "denoise": self._run_denoise,
            "normalise": self._run_normalise,
        }
        self.timings: dict[str, float] = {}
        self._clock = _Clock()
        # Built-in components are plain tensor code with no state of their own, which a batch
        # may run in threads; a plugin is not assumed to be (``batch_threads``).
        components = (self.speckle, self.denoiser, spectrum, spreading, bragg_spectrum, bragg_spreading)
        self._thread_safe = all(plugins.is_own(c) for c in components)
        self._build_speckle_tables()
        if self.config.native and self.device.type == "cpu":
            # Built (or loaded) and checked now, not inside the first scene's timings.
            resize_native.kernel_available()
            uniforms_native.kernel_available()

    def _build_speckle_tables(self) -> None:
        """Build the binade tables the speckle's C kernel will read (about a second for a K law,
        once per process), here rather than in the first scene, whose batch may run in threads."""
        builtin = self._builtin_inversions()
        if builtin is None or not self.config.native or self.dtype != torch.float32:
            return
        noise = thermal_inversions(self._speckle_looks()) if self.config.radar.nesz > 0.0 else ()
        probe = torch.empty(0, 1, 1, dtype=self.dtype, device=self.device)
        if speckle_native.applies(probe, builtin, noise):
            speckle_native.tables_for(builtin)
            if noise:
                speckle_native.tables_for(noise)

    def _speckle_looks(self) -> float:
        """The speckle model's looks, else the sensor's (the thermal noise's too)."""
        return float(getattr(self.speckle, "looks", None) or self.config.sensor_looks)

    @property
    def spectrum(self) -> OmnidirectionalSpectrum:
        """The sea spectrum (``sim.spectrum``)."""
        return self._sea.spectrum

    @property
    def spreading(self) -> Spreading:
        """The directional spreading (``sim.spreading``)."""
        return self._sea.spreading

    @property
    def band(self) -> tuple[float, float]:
        """(k_min, k_max) [rad/m], the wavenumbers the internal grid carries."""
        return self.grid.band

    @property
    def dk(self) -> float:
        """The internal grid's wavenumber step [rad/m]."""
        return self.grid.dk

    @property
    def wake_grid(self) -> WakeGrid:
        """The grid wakes are solved on: the scene grid with its azimuth margins."""
        return self.grid.wake_grid

    def plan(self, outputs: Iterable[str] | None = None) -> Plan:
        """Decide which stages and sea fields the requested ``outputs`` need.

        Raises:
            ParameterError: an unknown output name.
        """
        features = [
            name
            for name, on in (
                ("breaking", self.config.wake.breaking),
                ("turbulent_wake", self.config.turbulent_wake),
                ("ship_echo", self.config.ship_echo),
            )
            if on
        ]
        return Plan.of(outputs, self._sea.field_pairs, self.band, self.grid.size, self.grid.spacing, features)

    def simulate(
        self, scenes: Scene | Sequence[Scene], outputs: Iterable[str] | None = None
    ) -> dict[str, Tensor]:
        """Simulate one scene or a batch of scenes in one call.

        Args:
            scenes: a Scene or a sequence of them (one batch).
            outputs: layer names (``LAYERS``); all of them if ``None``.

        Returns:
            Each requested layer as a (B, H, W) tensor, plus ``grid_spacing_m``,
            ``pixel_spacing_m`` and ``range_to_velocity_s`` (B,) and
            ``reference_nrcs`` (B,), the NRCS that ``intensity`` is relative to. With a ship
            feature planned and a ship in the batch, also (B,) float64, NaN for the scenes
            without one:
            ``breaking_energy_fraction`` (the share of the wake's energy breaking removed),
            ``ship_echo_rcs_m2``, ``ship_echo_azimuth_offset_m`` and
            ``ship_echo_fraction_in_scene``.
        """
        batch = SceneBatch.of(scenes, self.dtype, self.device)
        threads = self.batch_threads(len(batch.scenes))
        if threads > 1:
            result, self.timings = self._simulate_in_threads(batch, outputs, threads)
        else:
            result, self.timings = self._simulate_batch(batch, outputs)
        return result

    def batch_threads(self, scenes: int) -> int:
        """How many Python threads a call of ``scenes`` scenes runs in (``MAX_BATCH_THREADS`` at
        most), each on an equal share of the torch threads.

        On the CPU, eager, with built-in components: one per torch intra-op thread
        (``torch.get_num_threads()``), at most one per scene and ``MAX_BATCH_THREADS``; on two
        cores, two threads on one torch thread each. A scene's ops are small (a 294^2
        plane is 86,000 values), so two intra-op threads sped a batch of 8 `fast` scenes up
        1.19 times, and two threads of whole scenes 1.49 times (docs/simulator.md). Otherwise
        1: on a GPU the device is the parallelism; ``torch.compile``'s frames are not made for
        threads; a plugin may hold state. ``torch.set_num_threads(1)`` keeps every call on
        its caller's thread.
        """
        if self.device.type != "cpu" or self.config.compile or not self._thread_safe:
            return 1
        return max(1, min(scenes, torch.get_num_threads(), MAX_BATCH_THREADS))

    def scenes_per_chunk(self) -> int | None:
        """The most scenes one pass of the stages takes on this thread; None for no limit.

        On the CPU, the largest power of two whose real planes on the margin-extended grid
        stay within ``CHUNK_PLANE_BYTES``: 32 at ``fast``, 8 at ``standard``, 1 at
        ``reference``. A longer batch (or thread's part of it) goes through in consecutive
        chunks of that many, joined; a power of two divides the usual batch sizes (8, 16, 32),
        whose chunks are then one shape to a compiled kernel. Each scene's layers do not depend
        on its batch (tested bitwise), so the chunks joined are the whole batch's. On a GPU, the
        whole batch at once: the device's caching allocator reuses its blocks, and the batch is
        its parallelism.
        """
        if self.device.type != "cpu":
            return None
        fits = CHUNK_PLANE_BYTES // (self.wake_grid.rows * self.grid.size * self.dtype.itemsize)
        return 1 << max(0, fits.bit_length() - 1)

    def _simulate_in_threads(
        self, batch: SceneBatch, outputs: Iterable[str] | None, threads: int
    ) -> tuple[dict[str, Tensor], dict[str, float]]:
        """``_simulate_batch`` of consecutive parts of the batch in ``threads`` threads, joined.

        Each scene's layers do not depend on its batch (tested bitwise), so the parts joined
        are the whole batch's. The wakes are solved first, here, on every torch thread, so
        that no two parts solve the same one; each part then runs torch on its share of the
        threads, and this thread's torch threads are set back after.
        """
        outputs = None if outputs is None else tuple(outputs)
        plan = self.plan(outputs)
        self._clock.timings, self._clock.nested = {}, 0.0
        if plan.uses_wake:
            ships = {_wake_key(s): s for s in batch.scenes if s.ship != NO_SHIP}
            for scene in ships.values():
                self._timed("wake", self._solved_wake, scene)
        before = dict(self._clock.timings)
        b = len(batch.scenes)
        parts = [batch.scenes[i * b // threads : (i + 1) * b // threads] for i in range(threads)]
        previous = torch.get_num_threads()

        def run(part: list[Scene]) -> tuple[dict[str, Tensor], dict[str, float]]:
            # This thread's own setting (OpenMP's and MKL's are per thread): one on two cores.
            torch.set_num_threads(max(1, previous // threads))
            return self._simulate_batch(SceneBatch.of(part, self.dtype, self.device), outputs)

        try:
            # The process's threads, not new ones per call (``wakeml.simulator.threads``: a fork
            # right after threads exit can hang the child); every part ends before this returns.
            pending = [simulation_pool(MAX_BATCH_THREADS).submit(run, part) for part in parts]
            wait(pending)
            done = [future.result() for future in pending]
        finally:
            torch.set_num_threads(previous)
        return _joined_parts(done, [len(p) for p in parts], before)

    def _simulate_batch(
        self, batch: SceneBatch, outputs: Iterable[str] | None
    ) -> tuple[dict[str, Tensor], dict[str, float]]:
        """``simulate`` of ``batch`` on the calling thread, in chunks of ``scenes_per_chunk``,
        and its stage timings."""
        chunk = self.scenes_per_chunk()
        b = len(batch.scenes)
        if chunk is None or b <= chunk:
            return self._simulate_chunk(batch, outputs)
        outputs = None if outputs is None else tuple(outputs)
        parts = [batch.scenes[i : i + chunk] for i in range(0, b, chunk)]
        done = [self._simulate_chunk(SceneBatch.of(part, self.dtype, self.device), outputs) for part in parts]
        return _joined_parts(done, [len(p) for p in parts], {})

    def _simulate_chunk(
        self, batch: SceneBatch, outputs: Iterable[str] | None
    ) -> tuple[dict[str, Tensor], dict[str, float]]:
        """``simulate`` of ``batch`` in one pass of the stages on the calling thread, and its
        stage timings."""
        plan = self.plan(outputs)
        self._clock.timings, self._clock.nested = {}, 0.0
        b, n = len(batch.scenes), plan.grid_size
        beta = range_to_velocity(self.config.radar, batch.incidence)
        has_ship = any(scene.ship != NO_SHIP for scene in batch.scenes)
        needs_wake = has_ship and plan.uses_wake
        wake, removed = self._timed("wake", self._wake_batch, batch) if needs_wake else (None, [])
        run = _Run(batch, plan, beta, wake)
        if plan.applies("breaking") and needs_wake:
            run.ship["breaking_energy_fraction"] = torch.tensor(removed, dtype=torch.float64)
        for stage in plan.stages:
            self._timed(stage, self._stages[stage], run)
        if "wake_elevation" in plan.outputs:
            run.layers["wake_elevation"] = (
                self.grid.crop(run.wake["elevation"])
                if run.wake is not None
                else torch.zeros(b, n, n, dtype=self.dtype, device=self.device)
            )

        result = {name: run.layers[name] for name in plan.outputs}
        result["grid_spacing_m"] = torch.tensor(plan.grid_spacing_m, dtype=torch.float64)
        result["pixel_spacing_m"] = torch.tensor(self.config.pixel_spacing_m, dtype=torch.float64)
        result["range_to_velocity_s"] = beta.reshape(b).to(torch.float64).cpu()
        if "reference_nrcs" in run.layers:
            result["reference_nrcs"] = run.layers["reference_nrcs"].reshape(b).to(torch.float64).cpu()
        result.update(run.ship)
        return result, self._clock.timings

    # ---------------------------------------------------------------- stages
    def _run_sea(self, run: _Run) -> None:
        each = self._sea(run.batch, run.plan.sea_fields)
        if "elevation" in each[0]:
            elevation = [one["elevation"] for one in each]
            run.layers["sea_elevation"] = elevation[0] if len(each) == 1 else torch.cat(elevation)
        # The radar needs slopes and velocities only, continued over the azimuth margins.
        sea = {name: self.grid.extend([one[name] for one in each]) for name in each[0] if name != "elevation"}
        run.sea = add_wake(sea, run.wake, run.batch.incidence) if run.wake is not None else sea

    def _run_nrcs(self, run: _Run) -> None:
        damping = None
        if run.plan.applies("turbulent_wake") and run.wake is not None:
            damping = run.wake["turbulent_damping"]
        run.nrcs = self._backscatter(run.batch, run.sea, damping)
        run.layers["nrcs"] = self.grid.crop(run.nrcs)

    def _run_intensity(self, run: _Run) -> None:
        assert run.nrcs is not None, "the nrcs stage runs before intensity"
        wake_elevation = self.grid.crop(run.wake["elevation"]) if run.wake is not None else None
        echo = None
        if run.plan.applies("ship_echo") and run.wake is not None:
            hulls = [self.hull(s) if s.ship != NO_SHIP else None for s in run.batch.scenes]
            echoes = self._timed("ship_echo", self._echo, run.batch.scenes, hulls, run.beta)
            echo = echoes.nrcs
            run.ship.update(
                ship_echo_rcs_m2=echoes.rcs_m2,
                ship_echo_azimuth_offset_m=echoes.azimuth_offset_m,
                ship_echo_fraction_in_scene=echoes.fraction_in_scene,
            )
        on_noise_grid, reference = self._imaging(run.nrcs, run.sea, run.beta, wake_elevation, echo)
        if run.plan.keeps("intensity"):
            run.layers["intensity"] = self._output_sized(on_noise_grid)
        run.noise_grid["intensity"] = on_noise_grid
        run.layers["reference_nrcs"] = reference

    def _run_speckle(self, run: _Run) -> None:
        intensity = run.noise_grid["intensity"]
        scenes = run.batch.scenes
        nesz = self.config.radar.nesz
        # On the image's scale: the NESZ over each scene's open-sea reference NRCS.
        mean = nesz / run.layers["reference_nrcs"] if nesz > 0.0 else None
        looks = self._speckle_looks()
        builtin = self._builtin_inversions()
        noise = thermal_inversions(looks) if mean is not None else ()
        fused_inversions = self._fused_inversions()
        if builtin is not None and self.config.native and speckle_native.applies(intensity, builtin, noise):
            by_binades = speckle_native.speckled_intensity_by_binades
            noisy = self._speckle_from_uniforms(by_binades, intensity, scenes, mean, looks, builtin)
        elif fused_inversions is not None:
            assert self._speckled is not None
            noisy = self._speckle_from_uniforms(
                self._speckled, intensity, scenes, mean, looks, fused_inversions
            )
        else:
            noisy = self.speckle(intensity, speckle_generators(scenes, self.device))
            if mean is not None:
                generators = noise_generators(scenes, self.device)
                noisy = noisy + thermal_noise(tuple(intensity.shape), mean, looks, generators)
        run.noise_grid["noisy_intensity"] = noisy
        if run.plan.keeps("noisy_intensity"):
            run.layers["noisy_intensity"] = self._output_sized(noisy)

    def _builtin_inversions(self) -> tuple[Inversion, ...] | None:
        """The speckle model's draws where it is a ``KSpeckle`` or ``GammaSpeckle`` itself (not a
        plugin, or a subclass with a ``__call__`` of its own), else None; taken anew whenever
        ``self.speckle`` has been replaced."""
        if type(self.speckle) not in (KSpeckle, GammaSpeckle):
            return None
        if self._inversions_of is not self.speckle:
            self._inversions_of, self._inversions = self.speckle, self.speckle.inversions
        return self._inversions

    def _fused_inversions(self) -> tuple[Inversion, ...] | None:
        """The speckle model's draws where they run fused (``sim.compile`` and a built-in model),
        else None."""
        return None if self._speckled is None else self._builtin_inversions()

    def _speckle_from_uniforms(
        self,
        speckled: Callable[..., Tensor],
        intensity: Tensor,
        scenes: list[Scene],
        mean: Tensor | None,
        looks: float,
        speckle: tuple[Inversion, ...],
    ) -> Tensor:
        """The speckle and thermal noise of ``_run_speckle`` from the same streams, drawn eagerly
        and mapped to the noisy intensity by ``speckled`` in one go: the C kernel
        (``wakeml.physics.speckle_native``, ``sim.native``) or one compiled kernel
        (``sim.compile``)."""
        if len(scenes) != intensity.shape[0]:
            raise ValueError(f"{len(scenes)} scenes for a batch of {intensity.shape[0]} intensities")
        shape, device = tuple(intensity.shape[1:]), intensity.device
        noise = thermal_inversions(looks) if mean is not None else ()
        for inversion in (*speckle, *noise):
            if inversion.table is not None:
                # Copied to the device here, eagerly, so the compiled kernel only reads the copy.
                inversion.table.coefficients_on(device)
        native = self.config.native
        uniforms = draw_uniforms(shape, speckle_generators(scenes, self.device), len(speckle), device, native)
        if mean is None:
            return speckled(intensity, uniforms, speckle)
        noise_uniforms = draw_uniforms(
            shape, noise_generators(scenes, self.device), len(noise), device, native
        )
        return speckled(intensity, uniforms, speckle, mean, noise_uniforms, noise)

    def _run_denoise(self, run: _Run) -> None:
        noisy = run.noise_grid["noisy_intensity"]
        denoised = scene_by_scene(self._denoise, noisy.shape[0], noisy, self.speckle.statistics)
        run.layers["denoised_intensity"] = self._output_sized(denoised)

    def _output_sized(self, images: Tensor) -> Tensor:
        """(B, H, W) images on the noise grid resized to the output's pixels (``resize_images``), by
        its C kernel under ``sim.native`` (``wakeml.physics.resize_native``)."""
        size = self.config.output_size
        if tuple(images.shape[1:]) != (size, size) and self.config.native and resize_native.applies(images):
            return resize_native.native_resize(images, size)
        return resize_images(images, size)

    def _run_normalise(self, run: _Run) -> None:
        run.layers.update(normalise(run.layers, run.plan.outputs))

    def _timed(self, stage: str, fn: Callable[..., Any], *args: Any) -> Any:
        """``fn(*args)``, its time added to ``timings[stage]`` less that of the timed calls inside
        it (the echo inside ``intensity``), so that the entries add up to the call's time."""
        clock = self._clock
        outer, clock.nested = clock.nested, 0.0
        start = time.perf_counter()
        try:
            return fn(*args)
        finally:
            elapsed = time.perf_counter() - start
            clock.timings[stage] = clock.timings.get(stage, 0.0) + elapsed - clock.nested
            clock.nested = outer + elapsed

    # ------------------------------------------------------------------ wake
    def hull(self, scene: Scene) -> Hull:
        """The hull of the scene's ship (Table 1 dimensions, the configured form)."""
        ship = SHIPS[scene.ship]
        return Hull(ship.length, ship.beam, ship.draft, self.config.wake.hull_form)

    def forget_wakes(self) -> None:
        """Drop the cached wakes of each (ship, speed, heading); a rotated solver keeps its own
        heading-0 solves and per-heading sampling matrices. What a long grid-mode stream has
        cached, from a short one's caches: the benchmark's streams start from there."""
        self._wakes.clear()

    def wake(self, scene: Scene) -> dict[str, Tensor]:
        """The scene ship's wake fields on the wake grid (``wakeml.simulator.wake.WAKE_FIELDS``), cached.

        A wake depends on the ship, its speed and its heading only, so it is
        computed once and reused across winds, seeds and incidences. With
        ``sim.wake.breaking`` it is the capped wake; with ``sim.turbulent_wake`` it also
        holds ``turbulent_damping``, the fraction of the Bragg spectrum removed.
        """
        return self._solved_wake(scene)[0]

    def _solved_wake(self, scene: Scene) -> tuple[dict[str, Tensor], float]:
        def solve() -> tuple[dict[str, Tensor], float]:
            hull = self.hull(scene)
            fields = self.wake_solver.solve(
                hull, scene.ship_speed, scene.heading, self.wake_grid, self.config.radar.relaxation_rate
            )
            removed = 0.0
            settings = self.config.wake
            if settings.breaking:
                fields, removed = capped_wake(
                    fields, scene.ship_speed, self.wake_grid, settings.breaking_steepness
                )
            if self.config.turbulent_wake:
                band = self._timed(
                    "turbulent_wake", bragg_damping, hull, scene.heading, self.wake_grid, settings
                )
                fields = {**fields, "turbulent_damping": band}
            return fields, removed

        return self._wakes.get(_wake_key(scene), solve)

    def _wake_batch(self, batch: SceneBatch) -> tuple[dict[str, Tensor], list[float]]:
        """The batch's wake fields (zero for scenes without a ship) and the share of each wake's
        energy breaking removed (NaN without a ship)."""
        solved = [self._solved_wake(s) if s.ship != NO_SHIP else None for s in batch.scenes]
        first = next(w for w, _ in (x for x in solved if x is not None))
        fields = {
            name: stack([x[0][name] if x is not None else torch.zeros_like(values) for x in solved])
            for name, values in first.items()
        }
        return fields, [x[1] if x is not None else math.nan for x in solved]

    def directional_spectrum(self, scene: Scene) -> Tensor:
        """Psi(k) [m^4] of the scene's sea on the internal grid, 0 outside the carried band."""
        scale = self._sea.amplitude_scale(scene)
        return scale**2 / (2.0 * self.dk * self.dk)


def _wake_key(scene: Scene) -> tuple[str, float, float]:
    """What a scene's wake depends on: its ship, speed and heading."""
    return scene.ship, scene.ship_speed, scene.heading


def _joined_parts(
    done: list[tuple[dict[str, Tensor], dict[str, float]]], sizes: list[int], timings: dict[str, float]
) -> tuple[dict[str, Tensor], dict[str, float]]:
    """The results of consecutive parts of a batch (``sizes`` scenes each) joined, and their
    stage timings added to ``timings``."""
    for _, part_timings in done:
        for stage, seconds in part_timings.items():
            timings[stage] = timings.get(stage, 0.0) + seconds
    return joined([result for result, _ in done], sizes), timings


def joined(parts: list[dict[str, Tensor]], sizes: list[int]) -> dict[str, Tensor]:
    """The results of consecutive parts of a batch as the whole batch's: per-scene tensors
    concatenated, the grid's 0-d figures taken once, and a per-scene ship figure that a part
    without a ship lacks filled with NaN for that part's scenes (as a batch fills its own)."""
    out: dict[str, Tensor] = {}
    for key in dict.fromkeys(k for part in parts for k in part):
        first = next(part[key] for part in parts if key in part)
        if first.dim() == 0:
            out[key] = first
            continue
        out[key] = torch.cat(
            [
                part[key] if key in part else torch.full((size,), math.nan, dtype=first.dtype)
                for part, size in zip(parts, sizes, strict=True)
            ]
        )
    return out


_SIMULATORS: LruCache[Simulator] = LruCache(4)
"""The simulators of the last settings used, with their caches."""


def get_simulator(
    sim: SimConfig | dict[str, Any] | None = None, device: torch.device | str = "cpu"
) -> Simulator:
    """A simulator for these settings (``sim.name`` picks it from ``wakeml.simulators``),
    reused across calls with its caches."""
    config = sim if isinstance(sim, SimConfig) else SimConfig.from_mapping(sim)
    key = json.dumps([config.to_dict(), str(torch.device(device))], sort_keys=True, default=str)
    return _SIMULATORS.get(key, lambda: plugins.load_simulator(config.name)(config, device))


def simulate(
    scenes: Scene | Sequence[Scene],
    outputs: Iterable[str] | None = None,
    sim: SimConfig | dict[str, Any] | None = None,
    device: torch.device | str = "cpu",
) -> dict[str, Tensor]:
    """Simulate one Scene or a batch of them (docs/design.md §3.7).

    Args:
        scenes: a Scene or a list of Scenes, computed as one batch.
        outputs: layer names to return (``LAYERS``); all if ``None``.
        sim: simulator settings (``SimConfig`` or a mapping of ``sim.*`` keys).
        device: torch device for the physics.

    Returns:
        Dict of batched tensors keyed as in docs/design.md §3.4.
    """
    return get_simulator(sim, device).simulate(scenes, outputs)
