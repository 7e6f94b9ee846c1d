"""The built-in physical components, selected by name from the config.

Each group maps a name to a factory taking that component's parameters as
keyword arguments. Unknown names and parameters fail with the group's choices.
"""

from collections.abc import Callable, Mapping
from typing import Any

from wakeml.errors import ParameterError
from wakeml.physics.denoise import Frost, Lee, Median
from wakeml.physics.speckle import GammaSpeckle, KSpeckle
from wakeml.physics.spectra import Elfouhaily, Jonswap, PiersonMoskowitz
from wakeml.physics.spreading import Cos2s, Mitsuyasu

BUILTINS: dict[str, dict[str, Callable[..., Any]]] = {
    "spectrum": {"jonswap": Jonswap, "pierson_moskowitz": PiersonMoskowitz, "elfouhaily": Elfouhaily},
    "spreading": {"cos2s": Cos2s, "mitsuyasu": Mitsuyasu},
    "speckle": {"k": KSpeckle, "gamma": GammaSpeckle},
    "denoiser": {"median": Median, "lee": Lee, "frost": Frost},
}


def build_component(group: str, name: str, params: Mapping[str, Any] | None = None) -> Any:
    """Instantiate component ``name`` of ``group`` with ``params``.

    Raises:
        ParameterError: unknown group, name or parameter, naming the valid ones.
    """
    choices = BUILTINS.get(group)
    if choices is None:
        raise ParameterError(f"unknown component group {group!r}; groups: {sorted(BUILTINS)}")
    factory = choices.get(name)
    if factory is None:
        raise ParameterError(f"sim.{group} = {name!r} is not one of: {', '.join(sorted(choices))}")
    try:
        return factory(**dict(params or {}))
    except TypeError as error:
        raise ParameterError(f"sim.components.{name}: {error}") from None
