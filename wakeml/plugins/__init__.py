"""Every physical component is a plugin: the entry-point registry and the contracts.

``registry`` finds, resolves, loads and builds components by name; ``contracts`` states
the Protocol each kind of component implements; ``checks`` wraps third-party components
so that their outputs are checked at every call.
"""

from wakeml.plugins.checks import PluginError, is_own
from wakeml.plugins.contracts import (
    Denoiser,
    NoiseStatistics,
    OmnidirectionalSpectrum,
    Simulator,
    SimulatorFactory,
    SpeckleModel,
    Spreading,
)
from wakeml.plugins.registry import (
    COMPONENT_KINDS,
    GROUPS,
    OWN_PACKAGE,
    PluginInfo,
    build,
    builtin_defaults,
    installed,
    load,
    load_simulator,
    refresh,
    resolve,
)

__all__ = [
    "COMPONENT_KINDS",
    "GROUPS",
    "OWN_PACKAGE",
    "Denoiser",
    "NoiseStatistics",
    "OmnidirectionalSpectrum",
    "PluginError",
    "PluginInfo",
    "Simulator",
    "SimulatorFactory",
    "SpeckleModel",
    "Spreading",
    "build",
    "builtin_defaults",
    "installed",
    "is_own",
    "load",
    "load_simulator",
    "refresh",
    "resolve",
]
