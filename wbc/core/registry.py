"""Registries of YAML names (tasks, solvers, updaters, references...) with "did you mean".

An entry is registered by a class decorator in the module that defines it. An entry can also be
declared *lazily*, by the module that defines it: its name is known (listed, suggested) at once,
and the module is imported the first time the entry is asked for, so that naming a solver does
not import every solver's backend.

A registry that packs may add to (``packs=True``: tasks, updaters, figures, metrics, studies)
imports every pack (:func:`wbc.core.packs.load_packs`) the first time it is asked for a name or
its list.
"""

from __future__ import annotations

import importlib
from collections.abc import Callable, Iterator
from typing import Generic, TypeVar

from wbc.core.errors import UnknownName

T = TypeVar("T")


class Registry(Generic[T]):
    """A mapping from YAML names to classes of one kind.

    Args:
        kind: what is registered, used in error messages ("task", "solver", ...).
        packs: whether packs register entries here (they are loaded on the first lookup).
    """

    def __init__(self, kind: str, packs: bool = False):
        self.kind = kind
        self.packs = packs
        self._items: dict[str, T] = {}
        self._lazy: dict[str, str] = {}

    def _load_packs(self) -> None:
        if self.packs:
            from wbc.core.packs import load_packs

            load_packs()

    def register(self, name: str) -> Callable[[T], T]:
        """Class decorator registering ``cls`` under ``name``."""

        def decorate(cls: T) -> T:
            if name in self._items:
                raise ValueError(f"{self.kind} {name!r} registered twice")
            self._items[name] = cls
            return cls

        return decorate

    def register_lazy(self, name: str, module: str) -> None:
        """Declare that importing ``module`` registers ``name`` (imported on first :meth:`get`)."""
        if name in self._items or name in self._lazy:
            raise ValueError(f"{self.kind} {name!r} registered twice")
        self._lazy[name] = module

    def get(self, name: str) -> T:
        """Return the class registered under ``name``; raise UnknownName with a hint."""
        if name not in self._items:
            self._load_packs()
        if name not in self._items and name in self._lazy:
            importlib.import_module(self._lazy[name])
        try:
            return self._items[name]
        except KeyError:
            raise UnknownName(self.kind, name, self.names()) from None

    def names(self) -> list[str]:
        """Registered names, sorted."""
        self._load_packs()
        return sorted({*self._items, *self._lazy})

    def items(self) -> list[tuple[str, T]]:
        """``(name, class)`` of every entry, sorted by name (imports the lazy ones)."""
        return [(name, self.get(name)) for name in self.names()]

    def __contains__(self, name: str) -> bool:
        if name not in self._items:
            self._load_packs()
        return name in self._items or name in self._lazy

    def __iter__(self) -> Iterator[str]:
        return iter(self.names())
