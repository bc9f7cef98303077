"""Typed strategy registries: a registry of ComGenerator hands out ComGenerators.

A family (ZMP reference, feet, CoM, posture, step planner) declares a Protocol
that extends :class:`Strategy` and one :class:`Registry` of it; a strategy
module registers its class by decorating it. The pipeline builds a strategy
with :meth:`Registry.create`, which is typed by the family's Protocol.
"""

from __future__ import annotations

from collections.abc import Hashable, Iterator, Mapping
from typing import TYPE_CHECKING, Generic, Protocol, Self, TypeVar

if TYPE_CHECKING:
    from hwpg_cli.core.context import StageContext


class Strategy(Protocol):
    """What every strategy class has: a name and a constructor from the stage context."""

    name: str

    @classmethod
    def from_context(cls, ctx: StageContext) -> Self: ...


class UnknownStrategy(KeyError):
    """A strategy name (or walk mode) nobody registered: a bug of an algorithm or a plugin, not bad input."""

    def __str__(self) -> str:
        return str(self.args[0]) if self.args else ""


K = TypeVar("K", bound=Hashable)
T = TypeVar("T", bound=Strategy)


class Registry(Mapping[K, type[T]], Generic[K, T]):
    """Strategy classes of one family, by name (or walk mode).

    Args:
        family: the family's name, for error messages.
    """

    def __init__(self, family: str) -> None:
        self.family = family
        self._classes: dict[K, type[T]] = {}

    def add(self, key: K, cls: type[T]) -> type[T]:
        """Register ``cls`` under ``key`` (a later registration of the same key replaces it)."""
        self._classes[key] = cls
        return cls

    def __getitem__(self, key: K) -> type[T]:
        try:
            return self._classes[key]
        except KeyError:
            known = ", ".join(repr(k) for k in self._classes)
            raise UnknownStrategy(f"no {self.family} {key!r} is registered (known: {known})") from None

    def __iter__(self) -> Iterator[K]:
        return iter(self._classes)

    def __len__(self) -> int:
        return len(self._classes)

    def create(self, key: K, ctx: StageContext) -> T:
        """Build the strategy registered under ``key`` for one plan."""
        return self[key].from_context(ctx)


class NamedRegistry(Registry[str, T]):
    """A registry keyed by each class's own ``name``."""

    def register(self, cls: type[T]) -> type[T]:
        """Class decorator: register ``cls`` under ``cls.name``."""
        return self.add(cls.name, cls)
