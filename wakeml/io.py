"""Writing a simulated scene: the ``.npz`` of docs/design.md §3.4, atomically (its picture: ``wakeml.reporting.plots``)."""

import json
import os
import tempfile
from collections.abc import Mapping
from pathlib import Path
from typing import Any

import numpy as np
import torch

from wakeml.errors import ParameterError

SCALARS = ("grid_spacing_m", "pixel_spacing_m")


def check_writable(key: str, path: str | Path, folder: bool = True) -> Path:
    """``path`` if it (a folder, or a file when ``folder`` is false) can be created or written,
    else a ParameterError naming ``key``: checked before any work starts, so that an hour of
    simulation never ends in a failed write.

    Raises:
        ParameterError: the path, or the first part of it that exists, is not a writable folder.
    """
    target = Path(path)
    if target.exists():
        if folder and not target.is_dir():
            raise ParameterError(f"{key} = {str(path)!r} is a file, not a folder")
        if not folder and target.is_dir():
            raise ParameterError(f"{key} = {str(path)!r} is a folder, not a file")
        if not os.access(target if folder else target.parent, os.W_OK):
            raise ParameterError(f"{key} = {str(path)!r} is not writable")
        return target
    ancestor = target.parent
    while not ancestor.exists() and ancestor != ancestor.parent:
        ancestor = ancestor.parent
    if not ancestor.is_dir():
        raise ParameterError(f"{key} = {str(path)!r} cannot be created: {str(ancestor)!r} is a file")
    if not os.access(ancestor, os.W_OK | os.X_OK):
        raise ParameterError(f"{key} = {str(path)!r} cannot be created: {str(ancestor)!r} is not writable")
    return target


def atomic_write(path: Path, write: Any) -> None:
    """Call ``write(file)`` on a temporary file beside ``path``, then rename it into place.

    A reader never sees a half-written file, and an interrupted write leaves none.
    """
    path.parent.mkdir(parents=True, exist_ok=True)
    handle, tmp = tempfile.mkstemp(dir=path.parent, prefix=f".{path.name}.", suffix=".tmp")
    try:
        with os.fdopen(handle, "wb") as file:
            write(file)
        os.chmod(tmp, 0o666 & ~_umask())  # mkstemp makes 0600; give the file the usual permissions
        os.replace(tmp, path)
    except BaseException:
        Path(tmp).unlink(missing_ok=True)
        raise


def _umask() -> int:
    mask = os.umask(0)
    os.umask(mask)
    return mask


def scene_arrays(
    layers: Mapping[str, torch.Tensor], index: int, params: Mapping[str, Any]
) -> dict[str, np.ndarray]:
    """Scene ``index`` of a batched ``simulate`` result as the arrays of the ``.npz``."""
    arrays: dict[str, np.ndarray] = {}
    for name, value in layers.items():
        if name in SCALARS:
            arrays[name] = np.asarray(float(value))
        elif value.dim() == 3:
            arrays[name] = value[index].detach().cpu().numpy()
    arrays["params"] = np.asarray(json.dumps(params, sort_keys=True, default=str))
    return arrays


def write_npz(path: str | Path, arrays: Mapping[str, np.ndarray]) -> Path:
    """Write ``arrays`` to ``path`` (compressed ``.npz``) atomically."""
    target = Path(path)
    atomic_write(target, lambda file: np.savez_compressed(file, **arrays))
    return target
