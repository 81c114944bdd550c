"""Registries of YAML names (tasks, solvers, updaters) with "did you mean" on typos."""

from __future__ import annotations

from collections.abc import Callable, Iterator
from typing import Generic, TypeVar

from wbc.errors import UnknownName

T = TypeVar("T")


class Registry(Generic[T]):
    """A mapping from YAML names to classes of one kind.

    Args:
        kind: what is registered, used in error messages ("task", "solver", ...).
    """

    def __init__(self, kind: str):
        self.kind = kind
        self._items: dict[str, T] = {}

    def register(self, name: str) -> Callable[[T], T]:
        """Class decorator registering ``cls`` under ``name``."""

        def decorate(cls: T) -> T:
            if name in self._items:
                raise ValueError(f"{self.kind} {name!r} registered twice")
            self._items[name] = cls
            return cls

        return decorate

    def get(self, name: str) -> T:
        """Return the class registered under ``name``; raise UnknownName with a hint."""
        try:
            return self._items[name]
        except KeyError:
            raise UnknownName(self.kind, name, self._items) from None

    def names(self) -> list[str]:
        """Registered names, sorted."""
        return sorted(self._items)

    def __contains__(self, name: str) -> bool:
        return name in self._items

    def __iter__(self) -> Iterator[str]:
        return iter(self.names())
