"""Name -> class registries: the one seam for extension.

A controller, a fusion strategy or a membership shape is a small class registered under the name
the YAML uses. Registering a name twice is an error; looking up an unknown name raises
``UnknownName`` listing the known names and the closest match.
"""

from __future__ import annotations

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


def edit_distance(a: str, b: str) -> int:
    """Insertions, deletions, substitutions and swaps of two neighbours turning ``a`` into ``b``
    (the optimal-string-alignment distance)."""
    prev2, prev = None, list(range(len(b) + 1))
    for i in range(1, len(a) + 1):
        row = [i] + [0] * len(b)
        for j in range(1, len(b) + 1):
            cost = a[i - 1] != b[j - 1]
            row[j] = min(prev[j] + 1, row[j - 1] + 1, prev[j - 1] + cost)
            if i > 1 and j > 1 and a[i - 1] == b[j - 2] and a[i - 2] == b[j - 1]:
                row[j] = min(row[j], prev2[j - 2] + 1)
        prev2, prev = prev, row
    return prev[-1]


def suggest(name: str, known: list[str] | tuple[str, ...]) -> str | None:
    """A known name close to ``name``, or None: a slip of one edit (two in names of 10 characters or
    more: an insertion, deletion, substitution or swap of neighbours, letter case ignored), else a
    known name that starts the given one or that it starts (``simulate`` -> ``sim``,
    ``heading`` -> ``heading_deg``), at least 3 characters long. A word that merely shares letters
    (``simulate`` and ``emulate``, ``kalman`` and ``damn``) is not close."""
    text = name.casefold()
    limit = 1 if len(text) < 10 else 2
    best, best_d = None, limit + 1
    for k in known:
        d = edit_distance(text, k.casefold())
        if d < best_d and d < len(text):
            best, best_d = k, d
    if best is not None:
        return best
    for k in known:
        kf = k.casefold()
        if (len(kf) >= 3 and text.startswith(kf)) or (len(text) >= 3 and kf.startswith(text)):
            return k
    return None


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
