"""The stages' per-pixel work fused by ``torch.compile`` when ``sim.compile`` is on (docs/design.md §3.7).

The facet NRCS, velocity bunching, the speckle and thermal noise
(``wakeml.physics.speckle.speckled_intensity``) and the median filter are chains of
tens of elementwise passes over the grid; run one pass at a time, each reads and
writes the whole grid again, and memory traffic, not arithmetic, sets their cost. Inductor
fuses each chain into one vectorised C++ loop. Its compiled code is cached on disk
(``TORCHINDUCTOR_CACHE_DIR``, by default under the temporary directory), so a
process pays the compilation once (seconds) and later processes, DataLoader workers
included, reuse it.

Compiled and eager kernels compute the same expressions; they differ by float
rounding only (fused multiply-adds, vectorised transcendentals), well inside the
float32 tolerance of the stability tests. A machine without a working C++ compiler
falls back to the eager kernels with one warning.

Inductor compiles in this process, not in its pool of compile workers: a DataLoader
forks its workers from the training process, and a fork taken while that pool runs
deadlocks the child (seen here with one worker); compiling serially costs seconds once.
"""

import functools
import inspect
import logging
import warnings
from collections.abc import Callable
from typing import Any, TypeVar

import torch

F = TypeVar("F", bound=Callable[..., Any])

RECOMPILE_LIMIT = 64
"""Entries Dynamo keeps per kernel (its default is 8). Each simulator's configuration adds one or
two to a kernel (the speckle's draws, the precision, a static then a dynamic batch size), and
every simulator of a process shares them; past the limit Dynamo compiles no more of them, and
the calls that match none of its entries run eagerly from then on, with one logged warning.
At 8, the fourth speckle setting in one process lost its fused speckle (tested). The entries are
bounded by the settings' structure, not by their values: the draws' parameters are tensors to it.
Set on the kernels' own ``torch.compile`` where torch takes it there (2.14 does), so other code
compiled in the process keeps its own limit; else on Dynamo's global setting, only ever raised."""

_COMPILE_TAKES_LIMIT = "recompile_limit" in inspect.signature(torch.compile).parameters

_FALLBACK: dict[str, bool] = {"eager": False}
"""Set once compilation has failed in this process: every kernel then runs eagerly."""


def fused(fn: F, enabled: bool) -> F:
    """``fn`` compiled by inductor when ``enabled`` (dynamic in the batch size), else ``fn`` itself.

    Args:
        fn: a function of tensors (and of settings fixed for its owner's life).
        enabled: ``sim.compile``.
    """
    if not enabled:
        return fn
    _configure_inductor()
    limit = {"recompile_limit": RECOMPILE_LIMIT} if _COMPILE_TAKES_LIMIT else {}
    compiled = torch.compile(fn, dynamic=None, **limit)

    @functools.wraps(fn)
    def run(*args: Any, **kwargs: Any) -> Any:
        if _FALLBACK["eager"]:
            return fn(*args, **kwargs)
        try:
            return compiled(*args, **kwargs)
        except torch._dynamo.exc.BackendCompilerFailed as error:  # no compiler, or it failed
            _FALLBACK["eager"] = True
            warnings.warn(
                f"sim.compile: torch.compile failed ({type(error.inner_exception).__name__}); "
                "the simulator runs its eager kernels",
                RuntimeWarning,
                stacklevel=2,
            )
            return fn(*args, **kwargs)

    return run  # type: ignore[return-value]


@functools.cache
def _configure_inductor() -> None:
    import torch._dynamo.config as dynamo_config
    import torch._inductor.config as inductor_config

    inductor_config.compile_threads = 1
    if not _COMPILE_TAKES_LIMIT:
        dynamo_config.recompile_limit = max(dynamo_config.recompile_limit, RECOMPILE_LIMIT)
    # Inductor imports torch's C++-extension helper, which warns on every CPU-only machine
    # that it found no CUDA runtime: true and irrelevant to CPU kernels.
    logging.getLogger("torch.utils.cpp_extension").setLevel(logging.ERROR)


def scene_by_scene(fn: Callable[..., torch.Tensor], batch: int, *args: Any) -> torch.Tensor:
    """``fn(*args)`` one scene at a time, the results concatenated along the batch.

    Eager elementwise chains over a batch of grids stream every intermediate through
    memory, which a single scene's grid (a few MB) mostly avoids, so a batch of 8 cost
    more per scene than one scene alone (12 % at ``standard`` for the facet NRCS). Each
    scene's values are those of the whole batch exactly, as the work is per pixel.

    Args:
        fn: a function of per-scene tensors, returning (B, ...).
        batch: B; every tensor argument whose first dimension is B is sliced to one scene,
            anything else is passed whole.
        args: the arguments.
    """
    if batch == 1:
        return fn(*args)

    def one(i: int) -> list[Any]:
        return [
            a[i : i + 1] if isinstance(a, torch.Tensor) and a.dim() > 0 and a.shape[0] == batch else a
            for a in args
        ]

    return torch.cat([fn(*one(i)) for i in range(batch)])
