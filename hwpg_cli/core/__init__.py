"""The core of hwpg: what strategies import, and what imports no strategy.

- :mod:`~hwpg_cli.core.context`: the stage context strategies are built from, and
  :func:`~hwpg_cli.core.context.is_multibody`.
- :mod:`~hwpg_cli.core.registry`: typed strategy registries.
- :mod:`~hwpg_cli.core.algorithms`: the ``:SetAlgoForZmpTrajectory`` table.
- :mod:`~hwpg_cli.core.parameters`: the core parameter commands (registered on import
  of this package, so a script's core parameters parse without any plugin).
"""

from hwpg_cli.core import parameters as _parameters  # noqa: F401  (registers the core commands)
from hwpg_cli.core.algorithms import ALGORITHMS, Algorithm, algorithm_names, register_algorithm
from hwpg_cli.core.context import StageContext, is_multibody
from hwpg_cli.core.registry import NamedRegistry, Registry, Strategy, UnknownStrategy

__all__ = ["ALGORITHMS", "Algorithm", "NamedRegistry", "Registry", "StageContext", "Strategy", "UnknownStrategy",
           "algorithm_names", "is_multibody", "register_algorithm"]
