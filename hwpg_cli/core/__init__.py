"""The core of hwpg: what strategies import, and what imports no strategy.

- :mod:`~hwpg_cli.core.context`: the stage context strategies are built from, and
  :func:`~hwpg_cli.core.context.is_multibody`.
- :mod:`~hwpg_cli.core.registry`: typed strategy registries.
- :mod:`~hwpg_cli.core.algorithms`: the ``:SetAlgoForZmpTrajectory`` table.
- :mod:`~hwpg_cli.core.parameters`: the core parameter commands, and
  :mod:`~hwpg_cli.core.step_commands`: the step commands (both registered on import of
  this package, which the parser's ``new_state`` imports: a script's core parses without any plugin).
"""

from hwpg_cli.core import parameters as _parameters  # noqa: F401  (registers the core parameters)
from hwpg_cli.core import step_commands as _step_commands  # noqa: F401  (registers the step commands)
from hwpg_cli.core.algorithms import ALGORITHMS, Algorithm, algorithm_names, register_algorithm
from hwpg_cli.core.context import StageContext, is_multibody
from hwpg_cli.core.registry import NamedRegistry, Registry, Strategy, UnknownStrategy

__all__ = ["ALGORITHMS", "Algorithm", "NamedRegistry", "Registry", "StageContext", "Strategy", "UnknownStrategy",
           "algorithm_names", "is_multibody", "register_algorithm"]
