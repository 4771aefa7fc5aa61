"""Name -> class registries: the one seam for extension.

A controller, a fusion strategy or a membership shape is a small class registered under the name
the YAML uses. Registering a name twice is an error; looking up an unknown name raises
``UnknownName`` listing the known names and the closest match.
"""

from __future__ import annotations

import difflib
from typing import Callable, Generic, Iterator, TypeVar

T = TypeVar("T")


class UnknownName(KeyError):
    """An unknown registry name; ``str()`` is a one-line message with a suggestion."""

    def __init__(self, kind: str, name: str, known: list[str]):
        self.kind, self.name, self.known = kind, name, known
        super().__init__(name)

    def __str__(self) -> str:
        msg = f"unknown {self.kind} '{self.name}'; known: {', '.join(self.known) or '(none)'}"
        close = suggest(self.name, self.known)
        return msg + (f"; did you mean '{close}'?" if close else "")


def suggest(name: str, known: list[str] | tuple[str, ...]) -> str | None:
    """Closest known name to ``name`` (difflib ratio >= 0.6), or None."""
    hits = difflib.get_close_matches(name, list(known), n=1, cutoff=0.6)
    return hits[0] if hits else None


class Registry(Generic[T]):
    """Maps the YAML name of a component kind (``kind``: 'controller', 'fusion strategy', ...) to a class."""

    def __init__(self, kind: str):
        self.kind = kind
        self._items: dict[str, T] = {}

    def register(self, name: str) -> Callable[[T], T]:
        def deco(obj: T) -> T:
            if name in self._items:
                raise ValueError(f"{self.kind} '{name}' is registered twice")
            self._items[name] = obj
            return obj

        return deco

    def get(self, name: str) -> T:
        try:
            return self._items[name]
        except KeyError:
            raise UnknownName(self.kind, name, sorted(self._items)) from None

    def __contains__(self, name: object) -> bool:
        return name in self._items

    def __iter__(self) -> Iterator[str]:
        return iter(self._items)

    def names(self) -> list[str]:
        return list(self._items)
