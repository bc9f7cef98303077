"""The check family: a check is a function of the :class:`CheckContext`, registered by name."""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass

from hwpg_cli.validation.context import CheckContext
from hwpg_cli.validation.report import CheckResult

CheckFunction = Callable[[CheckContext], CheckResult]


@dataclass(frozen=True)
class Check:
    """A registered check.

    Attributes:
        name: identifier, also the name of its dataset in ``/validation``.
        title: what it checks, in a few words.
        function: computes the result.
        needs_model: it needs the pinocchio model (skipped on point-mass plans).
    """

    name: str
    title: str
    function: CheckFunction
    needs_model: bool = False


#: name → check, in the order they run
CHECKS: dict[str, Check] = {}


def register_check(name: str, title: str, needs_model: bool = False) -> Callable[[CheckFunction], CheckFunction]:
    """Decorator: register ``function(ctx) -> CheckResult`` as the check ``name``."""

    def deco(function: CheckFunction) -> CheckFunction:
        CHECKS[name] = Check(name, title, function, needs_model)
        return function

    return deco


def check_names() -> list[str]:
    return list(CHECKS)
