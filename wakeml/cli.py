"""``python -m wakeml VERB [overrides]``: one CLI, verbs over Hydra configs."""

import importlib
import sys
from collections.abc import Sequence

from wakeml.errors import ParameterError
from wakeml.plugins import PluginError

USAGE = """usage: python -m wakeml VERB [key=value ...]

verbs:
  fit        train a classifier (experiment=smoke|noise_free|noisy|denoised|table3_cpu|stream_cpu), tracked in MLflow
  tune       Bayesian search (Optuna) for a fit's learning rate, momentum and L2, tracked in MLflow
  evaluate   Table 3, confusion matrices and a labelled sample grid for trained networks
  simulate   simulate one scene; writes out=scene.npz (and png=FILE)
  bench      time the simulator per fidelity preset against its FFT floor
  plugins    list the registered components: group, name, package, version
  export     store the grid as images per scene and variant, with manifest.csv

Overrides are Hydra's, e.g. scene.wind_speed=6 sim.fidelity=reference png=scene.png.
"""


VERBS: dict[str, str] = {
    "fit": "wakeml.commands.fit",
    "evaluate": "wakeml.commands.evaluate",
    "simulate": "wakeml.commands.simulate",
    "bench": "wakeml.commands.bench",
    "plugins": "wakeml.commands.plugins",
    "export": "wakeml.commands.export",
    "tune": "wakeml.commands.tune",
}
"""Verb -> the module whose ``run(overrides) -> exit status`` carries it out, imported only when used
(a verb composes its config, builds the typed settings, makes one library call and prints)."""


def main(argv: Sequence[str] | None = None) -> int:
    """Run one verb; bad parameters exit with status 2 and a one-line reason."""
    args = list(sys.argv[1:] if argv is None else argv)
    if not args or args[0] in ("-h", "--help", "help"):
        print(USAGE)
        return 0
    verb, overrides = args[0], args[1:]
    if verb not in VERBS:
        print(f"wakeml: unknown verb {verb!r}; verbs: {', '.join(VERBS)}", file=sys.stderr)
        return 2
    try:
        return importlib.import_module(VERBS[verb]).run(overrides)
    except (ParameterError, PluginError) as error:
        print(f"wakeml {verb}: {error}", file=sys.stderr)
        return 2
