"""Datasets over simulated scenes: an indexed one over the grid and an infinite stream.

Both yield whole batches (``wakeml.batch.Batch``: (B, 1, H, W) images, (B,) labels and
the ships' speeds and headings), simulated together in one call, so that a DataLoader runs
them with ``batch_size=None``.
"""

import dataclasses
import math
from collections.abc import Iterator, Sequence
from dataclasses import dataclass
from typing import Any, Literal, Protocol

import numpy as np
import torch
from torch.utils.data import Dataset, IterableDataset, get_worker_info

from wakeml.batch import Batch, scene_motion
from wakeml.data.grid import HEADINGS, INCIDENCES, WIND_DIRECTIONS, WIND_SPEEDS, SynthWakeGrid
from wakeml.errors import ParameterError, check_choice, check_range
from wakeml.scene import SCENE_RANGES, Scene
from wakeml.seeds import derive_seed
from wakeml.ships import SHIPS
from wakeml.simulator import SimConfig, get_simulator

Variant = Literal["noise_free", "noisy", "denoised"]
VARIANT_LAYERS: dict[str, str] = {"noise_free": "image", "noisy": "noisy", "denoised": "denoised"}
"""Dataset variant -> simulator layer (the seed's I, I_n, I_d)."""


def variant_layer(variant: str, key: str = "data.variant") -> str:
    """The layer a variant reads, or a ParameterError naming ``key`` and the variants."""
    check_choice(key, variant, list(VARIANT_LAYERS))
    return VARIANT_LAYERS[variant]


def as_sim_config(sim: SimConfig | dict[str, Any] | None) -> SimConfig:
    """Simulator settings, parsed once: a SimConfig as it is, a mapping of ``sim.*`` keys checked."""
    return sim if isinstance(sim, SimConfig) else SimConfig.from_mapping(sim)


def stream_sim_config(sim: SimConfig, sampling: "StreamSampling") -> SimConfig:
    """The stream's simulator settings: ``sim``, except that a continuous stream leaves
    ``sim.wake.rotate`` off unless it is set. There every wake has a speed of its own, so a
    heading-0 solve (2.6x a direct one at ``standard``) would never be reused."""
    if sampling.mode != "continuous" or sim.wake.rotate is not None:
        return sim
    return dataclasses.replace(sim, wake=dataclasses.replace(sim.wake, rotate=False))


def simulate_batch(scenes: Sequence[Scene], variant: str, sim: SimConfig, device: str) -> torch.Tensor:
    """The (B, 1, H, W) network input of ``variant`` for ``scenes``, as float32 on the CPU."""
    layer = variant_layer(variant)
    images = get_simulator(sim, device).simulate(list(scenes), outputs=[layer])[layer]
    return images[:, None].to(torch.float32)


class FixedBatches(Dataset):
    """Fixed batches of positions in a dataset: item b is the b-th batch of ``indices``, with its targets.

    Subclasses say where a batch's images come from (``images``).

    Args:
        source: the scenes' labels and motion by position (``label(i)``, ``motion(positions)``):
            the grid, or a stored dataset.
        indices: positions in ``source`` (a split), in the order batches take them.
        variant: ``noise_free``, ``noisy`` or ``denoised``.
        batch_size: scenes per item (the last may be shorter).
    """

    def __init__(self, source: "Targets", indices: Sequence[int], variant: str, batch_size: int):
        variant_layer(variant)
        self.source, self.indices, self.variant, self.batch_size = source, list(indices), variant, batch_size

    def __len__(self) -> int:
        return math.ceil(len(self.indices) / self.batch_size)

    def positions(self, item: int) -> list[int]:
        """Positions of batch ``item``."""
        return self.indices[item * self.batch_size : (item + 1) * self.batch_size]

    def images(self, positions: list[int]) -> torch.Tensor:
        """(B, 1, H, W) network inputs of ``positions``."""
        raise NotImplementedError

    def __getitem__(self, item: int) -> Batch:
        if not 0 <= item < len(self):
            raise IndexError(f"batch {item} of {len(self)}")
        positions = self.positions(item)
        labels = torch.tensor([self.source.label(i) for i in positions], dtype=torch.int64)
        return Batch(self.images(positions), labels, self.source.motion(positions))


class Targets(Protocol):
    """What a dataset knows of each position: its class and its ship's speed and heading."""

    def label(self, position: int) -> int: ...

    def motion(self, positions: Sequence[int]) -> torch.Tensor: ...


class GridBatches(FixedBatches):
    """Fixed batches of grid scenes, e.g. one split, simulated when asked for.

    Args:
        grid, indices, variant, batch_size: as ``FixedBatches``.
        sim: simulator settings (a mapping is parsed once, here).
        device: where the simulator runs.
    """

    def __init__(
        self,
        grid: SynthWakeGrid,
        indices: Sequence[int],
        variant: str,
        batch_size: int,
        sim: SimConfig | dict[str, Any] | None = None,
        device: str = "cpu",
    ):
        super().__init__(grid, indices, variant, batch_size)
        self.grid, self.sim, self.device = grid, as_sim_config(sim), device

    def images(self, positions: list[int]) -> torch.Tensor:
        return simulate_batch([self.grid[i] for i in positions], self.variant, self.sim, self.device)


@dataclass(frozen=True)
class StreamSampling:
    """How the stream draws scenes.

    Attributes:
        mode: ``grid`` draws each parameter from the grid's values; ``continuous`` draws
            speeds, headings, winds and incidences uniformly from their ranges.
        ships: the classes drawn (all ten by default).
        wind_speed, incidence: (low, high) for ``continuous`` [m/s, deg], within a scene's valid
            ranges (``wakeml.scene.SCENE_RANGES``).
        scenes_per_wake: consecutive samples that share one ship, speed and heading (each
            with its own wind, incidence and seed). In ``grid`` mode a new heading costs
            about one scene (``sim.wake.rotate``: each of the 60 ships and speeds is solved
            once at heading 0, 1-2 s); in ``continuous`` mode every wake has its own speed and
            is solved directly (0.1-0.8 s against 0.04-0.1 s a scene on a CPU core), which
            sharing amortises.
    """

    mode: Literal["grid", "continuous"] = "grid"
    ships: tuple[str, ...] = tuple(SHIPS)
    wind_speed: tuple[float, float] = (3.0, 6.0)
    incidence: tuple[float, float] = (20.0, 45.0)
    scenes_per_wake: int = 4

    def __post_init__(self) -> None:
        check_choice("data.stream.mode", self.mode, ["grid", "continuous"])
        for ship in self.ships:
            check_choice("data.stream.ships", ship, list(SHIPS))
        for key in ("wind_speed", "incidence"):
            self._check_bounds(key)
        if self.scenes_per_wake < 1:
            raise ParameterError(f"data.stream.scenes_per_wake = {self.scenes_per_wake} must be at least 1")

    def _check_bounds(self, key: str) -> None:
        """A (low, high) range of the continuous mode: two values within the scene's range, ordered."""
        bounds = getattr(self, key)
        low, high, unit = SCENE_RANGES[key]
        valid = f"two values low <= high within [{low:g}, {high:g}] {unit}"
        if len(bounds) != 2:
            raise ParameterError(f"data.stream.{key} = {list(bounds)} must be {valid}")
        first, last = (check_range(f"data.stream.{key}", bound, low, high, unit) for bound in bounds)
        if first > last:
            raise ParameterError(f"data.stream.{key} = {list(bounds)} must be {valid}")

    def scene(self, base_seed: int, index: int) -> tuple[Scene, int]:
        """Global sample ``index`` of the stream and its label; a function of (base seed, index) alone."""
        ship_rng = np.random.default_rng([base_seed, 0, index // self.scenes_per_wake])
        rng = np.random.default_rng([base_seed, 1, index])
        key = self.ships[int(ship_rng.integers(len(self.ships)))]
        ship = SHIPS[key]
        if self.mode == "grid":
            values = dict(
                ship_speed=ship.speeds[int(ship_rng.integers(6))],
                heading=HEADINGS[int(ship_rng.integers(len(HEADINGS)))],
                wind_speed=WIND_SPEEDS[int(rng.integers(len(WIND_SPEEDS)))],
                wind_dir=WIND_DIRECTIONS[int(rng.integers(len(WIND_DIRECTIONS)))],
                incidence=INCIDENCES[int(rng.integers(len(INCIDENCES)))],
            )
        else:
            values = dict(
                ship_speed=float(ship_rng.uniform(ship.speeds[0], ship.speeds[-1])),
                heading=float(ship_rng.uniform(0.0, 360.0)),
                wind_speed=float(rng.uniform(*self.wind_speed)),
                wind_dir=float(rng.uniform(0.0, 360.0)),
                incidence=float(rng.uniform(*self.incidence)),
            )
        seed = derive_seed(base_seed + 1, index)  # apart from the grid's scene seeds
        return Scene(ship=key, seed=seed, **values), ship.label


class SceneStream(IterableDataset):
    """An endless, reproducible stream of freshly simulated batches.

    Batch b holds global samples b*B ... b*B + B - 1, and sample g is a function of
    (seed, g) alone. Rank r of R takes batches r, r + R, ...; worker w of W within a
    rank takes every W-th of those, which is the order a DataLoader interleaves its
    workers in. So the same config gives the same batches in the same order whatever
    the number of workers, no two workers or ranks share a scene, and a stream that
    starts at ``start_batch`` continues exactly where one stopped.

    Args:
        sampling: how scenes are drawn.
        variant: ``noise_free``, ``noisy`` or ``denoised``.
        batch_size: scenes per batch.
        sim: simulator settings (a mapping is parsed once, here).
        seed: base seed of the stream.
        start_batch: the first rank-local batch to yield (resume).
        rank, world_size: this process's place among data-parallel ranks.
        device: where the simulator runs.
    """

    def __init__(
        self,
        sampling: StreamSampling,
        variant: str,
        batch_size: int,
        sim: SimConfig | dict[str, Any] | None,
        seed: int = 0,
        start_batch: int = 0,
        rank: int = 0,
        world_size: int = 1,
        device: str = "cpu",
    ):
        variant_layer(variant)
        if not 0 <= rank < world_size:
            raise ParameterError(f"rank {rank} is outside [0, {world_size})")
        self.sampling, self.variant, self.batch_size = sampling, variant, batch_size
        self.sim = stream_sim_config(as_sim_config(sim), sampling)
        self.seed, self.start_batch, self.rank, self.world_size, self.device = (
            seed,
            start_batch,
            rank,
            world_size,
            device,
        )

    def global_batch(self, local: int) -> int:
        """The global batch index of this rank's ``local``-th batch."""
        return local * self.world_size + self.rank

    def scenes(self, global_batch: int) -> list[tuple[Scene, int]]:
        """The (scene, label) pairs of global batch ``global_batch``, without simulating them."""
        first = global_batch * self.batch_size
        return [self.sampling.scene(self.seed, first + j) for j in range(self.batch_size)]

    def batch(self, global_batch: int) -> Batch:
        """Global batch ``global_batch``: images, labels and the ships' motion."""
        drawn = self.scenes(global_batch)
        scenes = [scene for scene, _ in drawn]
        labels = torch.tensor([label for _, label in drawn], dtype=torch.int64)
        return Batch(
            simulate_batch(scenes, self.variant, self.sim, self.device), labels, scene_motion(scenes)
        )

    def __iter__(self) -> Iterator[Batch]:
        info = get_worker_info()
        worker, workers = (info.id, info.num_workers) if info is not None else (0, 1)
        # The DataLoader asks its workers in turn, worker 0 first: worker w owns start + w, + W, ...
        local = self.start_batch + worker
        while True:
            yield self.batch(self.global_batch(local))
            local += workers
