"""Walk a YAML node tree and collect diagnostics with file:line:column (one pass, every error).

A ``Reader`` wraps one composed document (``yamlnodes.load_yaml``). Its helpers read a value from a
node and return it, or record a diagnostic at that node and return ``None`` (``read_params`` returns
the defaults instead), so a loader keeps going and reports every problem of a file at once. At the end
``raise_if_errors()`` raises one ``ConfigError`` carrying every diagnostic (warnings included).

API (``where`` is the dotted path used in messages, e.g. ``'controllers.corridor.k_th'``)
---
``Reader(doc_or_path)`` / ``Reader.from_file(path)``  start from a ``YamlDocument`` (its E002s included)
    or load a file (``DifnavError`` / ``ConfigError`` for unusable files, see ``yamlnodes``)
``r.root``, ``r.file``, ``r.diagnostics``
``r.error(node, code, message)`` / ``r.warning(...)`` record a diagnostic at ``node``'s position
``r.has_errors``; ``r.raise_if_errors(strict=False)`` (strict: warnings raise too)
``r.mapping(node, where, required=(), optional=(), extra=False) -> MappingView | None``
    E004 if not a mapping, E003 for a key outside required+optional (unless ``extra``), with
    "did you mean ...?", E005 for each missing required key (at the mapping's position), E004 for a
    non-string key. A repeated key is E002 (from ``yamlnodes``) and nothing more. The value of a key
    reported missing is None; reading it with any helper records nothing (the E005 said it). ``MappingView``: ``.get(key)`` value node or None, ``.key_node(key)``, ``.keys()``,
    ``.items()`` (key, key node, value node) in file order, ``in``.
``r.sequence(node, where, min_len=None, max_len=None) -> list[Node] | None``
``r.string(node, where, choices=None)``, ``r.boolean(node, where)``
``r.integer(node, where, **bounds)``, ``r.number(node, where, allow_inf=False, **bounds)``
``r.numbers(node, where, length=None, allow_inf=False) -> tuple[float, ...] | None``
    numbers: ints and floats (YAML ``.inf`` / ``-.inf`` for infinity, allowed only with
    ``allow_inf``); a plain ``1e-6`` (a string to YAML 1.1) is accepted as the number it reads as.
    ``bounds``: gt, ge, lt, le (exclusive / inclusive), checked with E006.
``r.name(node, where, registry) -> str | None``   E007 for a name the registry does not know
``child(node, key) -> Node | None``   a mapping's value node by key, recording nothing
``r.read_params(node, ParamsClass, where, reserved=()) -> ParamsClass``
    Validate a block against a frozen dataclass whose fields are ``config.fields.param``: missing
    keys take the default, unknown keys are E003 (``reserved`` keys are the caller's, e.g. ``type``),
    wrong types E004, bounds/choices from the field metadata E006. Supported field types: float,
    int, str, bool, tuple[float, ...]. A bad field keeps its default so later checks can run.

The diagnostic codes are listed in ``difnav_cli/config/__init__.py``.
"""

from __future__ import annotations

import dataclasses
import math
import os
import re
import typing
from typing import Any, Iterator

from yaml.nodes import MappingNode, Node, ScalarNode, SequenceNode

from difnav_cli.config.diagnostics import ConfigError, Diagnostic
from difnav_cli.config.fields import check_value
from difnav_cli.config.yamlnodes import YamlDocument, load_yaml, node_kind, node_position, scalar_value, shorten
from difnav_cli.registry import Registry, suggest

_TAG = "tag:yaml.org,2002:"
# A number YAML 1.1 resolves as a string because it lacks a dot (1e-6, 5E3): accept it as a number.
_PLAIN_NUMBER = re.compile(r"[-+]?(\d+(\.\d*)?|\.\d+)[eE][-+]?\d+")


class MappingView:
    """A checked mapping node: string keys -> (key node, value node), first occurrence wins."""

    def __init__(self, node: MappingNode, where: str, entries: dict[str, tuple[Node, Node]]):
        self.node, self.where, self._entries = node, where, entries

    def get(self, key: str) -> Node | None:
        entry = self._entries.get(key)
        return entry[1] if entry else None

    def key_node(self, key: str) -> Node | None:
        entry = self._entries.get(key)
        return entry[0] if entry else None

    def keys(self) -> list[str]:
        return list(self._entries)

    def items(self) -> Iterator[tuple[str, Node, Node]]:
        for key, (knode, vnode) in self._entries.items():
            yield key, knode, vnode

    def __contains__(self, key: object) -> bool:
        return key in self._entries

    def __len__(self) -> int:
        return len(self._entries)


def _join(where: str, key: str) -> str:
    return f"{where}.{key}" if where else key


def _in(where: str) -> str:
    return f" in '{where}'" if where else " at the top level"


class Reader:
    """Collects diagnostics for one YAML document while typed values are read from its nodes."""

    def __init__(self, doc: YamlDocument | str | os.PathLike):
        if not isinstance(doc, YamlDocument):
            doc = load_yaml(doc)
        self.file = doc.path
        self.root = doc.root
        self.diagnostics: list[Diagnostic] = list(doc.diagnostics)
        # dotted paths of required keys already reported missing (E005): reading their absent value
        # (None) must not add a second diagnostic at 0:0 for the same problem
        self._missing: set[str] = set()

    @classmethod
    def from_file(cls, path: str | os.PathLike) -> "Reader":
        """Load ``path`` (raises DifnavError / ConfigError for unusable files) and wrap it."""
        return cls(load_yaml(path))

    # -- recording ---------------------------------------------------------------------------
    def error(self, node: Node | None, code: str, message: str) -> None:
        self.diagnostics.append(Diagnostic(self.file, *node_position(node), "error", code, message))

    def warning(self, node: Node | None, code: str, message: str) -> None:
        self.diagnostics.append(Diagnostic(self.file, *node_position(node), "warning", code, message))

    def _reported_missing(self, node: Node | None, where: str) -> bool:
        return node is None and where in self._missing

    @property
    def has_errors(self) -> bool:
        return any(d.severity == "error" for d in self.diagnostics)

    def sorted_diagnostics(self) -> list[Diagnostic]:
        return sorted(self.diagnostics, key=lambda d: (d.line, d.column, d.code))

    def raise_if_errors(self, strict: bool = False) -> None:
        """Raise ConfigError with every diagnostic if any is an error (or, with ``strict``, a warning)."""
        if self.has_errors or (strict and self.diagnostics):
            raise ConfigError(self.sorted_diagnostics())

    # -- structure ---------------------------------------------------------------------------
    def mapping(self, node: Node | None, where: str, *, required: tuple[str, ...] | list[str] = (),
                optional: tuple[str, ...] | list[str] = (), extra: bool = False) -> MappingView | None:
        if not isinstance(node, MappingNode):
            if not self._reported_missing(node, where):
                self.error(node, "E004", f"'{where or 'document'}': expected a mapping, but got {node_kind(node)}")
            return None
        known = list(required) + [k for k in optional if k not in required]
        entries: dict[str, tuple[Node, Node]] = {}
        seen: set[str] = set()  # unknown keys too: a repeated one is already E002, one E003 is enough
        for knode, vnode in node.value:
            if isinstance(knode, ScalarNode) and knode.tag == _TAG + "merge":
                self.error(knode, "E004", f"YAML merge keys ('<<'){_in(where)} are not supported; write the keys out")
                continue
            if not (isinstance(knode, ScalarNode) and knode.tag in (_TAG + "str", _TAG + "int", _TAG + "float",
                                                                     _TAG + "bool", _TAG + "null")):
                self.error(knode, "E004", f"expected a plain key{_in(where)}, but got {node_kind(knode)}")
                continue
            key = knode.value
            if key in seen:  # duplicate: already an E002 from yamlnodes; keep the first
                continue
            seen.add(key)
            if not extra and key not in known:
                close = suggest(key, known)
                hint = f"; did you mean '{close}'?" if close else (f"; expected one of: {', '.join(known)}" if known else "")
                self.error(knode, "E003", f"unknown key '{shorten(key)}'{_in(where)}{hint}")
                continue
            entries[key] = (knode, vnode)
        for key in required:
            if key not in entries:
                self.error(node, "E005", f"missing key '{key}'{_in(where)}")
                self._missing.add(_join(where, key))
        return MappingView(node, where, entries)

    def sequence(self, node: Node | None, where: str, *, min_len: int | None = None,
                 max_len: int | None = None) -> list[Node] | None:
        if not isinstance(node, SequenceNode):
            if not self._reported_missing(node, where):
                self.error(node, "E004", f"'{where}': expected a list, but got {node_kind(node)}")
            return None
        n = len(node.value)
        if (min_len is not None and n < min_len) or (max_len is not None and n > max_len):
            want = (f"{min_len}" if min_len == max_len else
                    f"at least {min_len}" if max_len is None else
                    f"at most {max_len}" if min_len is None else f"{min_len} to {max_len}")
            self.error(node, "E004", f"'{where}': expected a list of {want} items, but got {n}")
            return None
        return list(node.value)

    # -- scalars -----------------------------------------------------------------------------
    def _scalar(self, node: Node | None, where: str, expected: str):
        if not isinstance(node, ScalarNode):
            if not self._reported_missing(node, where):
                self.error(node, "E004", f"'{where}': expected {expected}, but got {node_kind(node)}")
            return _MISSING
        try:
            return scalar_value(node)
        except ValueError as exc:
            self.error(node, "E004", f"'{where}': expected {expected}, but got {exc}")
            return _MISSING

    def string(self, node: Node | None, where: str, *, choices: tuple[str, ...] | list[str] | None = None) -> str | None:
        value = self._scalar(node, where, "a string")
        if value is _MISSING:
            return None
        if not isinstance(value, str) or node.tag != _TAG + "str":
            self.error(node, "E004", f"'{where}': expected a string, but got {node_kind(node)}")
            return None
        if choices is not None and value not in choices:
            close = suggest(value, list(choices))
            hint = f"; did you mean '{close}'?" if close else ""
            self.error(node, "E006", f"'{where}': expected one of {', '.join(choices)}, but got '{shorten(value)}'{hint}")
            return None
        return value

    def boolean(self, node: Node | None, where: str) -> bool | None:
        value = self._scalar(node, where, "true or false")
        if value is _MISSING:
            return None
        if not isinstance(value, bool):
            self.error(node, "E004", f"'{where}': expected true or false, but got {node_kind(node)}")
            return None
        return value

    def _check_bounds(self, node: Node, where: str, value: float, bounds: dict) -> bool:
        msg = check_value(value, {k: bounds.get(k) for k in ("gt", "ge", "lt", "le")}) if bounds else None
        if msg is not None:
            self.error(node, "E006", f"'{where}': {msg}")
            return False
        return True

    def integer(self, node: Node | None, where: str, **bounds) -> int | None:
        value = self._scalar(node, where, "an integer")
        if value is _MISSING:
            return None
        if isinstance(value, bool) or not isinstance(value, int):
            self.error(node, "E004", f"'{where}': expected an integer, but got {node_kind(node)}")
            return None
        return value if self._check_bounds(node, where, value, bounds) else None

    def number(self, node: Node | None, where: str, *, allow_inf: bool = False, **bounds) -> float | None:
        value = self._scalar(node, where, "a number")
        if value is _MISSING:
            return None
        if isinstance(value, str) and node.style is None and _PLAIN_NUMBER.fullmatch(value):
            value = float(value)
        if isinstance(value, bool) or not isinstance(value, (int, float)):
            hint = " (write .inf for infinity)" if isinstance(value, str) and value.lower().lstrip("+-") in ("inf", "infinity") else ""
            self.error(node, "E004", f"'{where}': expected a number, but got {node_kind(node)}{hint}")
            return None
        value = float(value)
        if math.isnan(value) or (math.isinf(value) and not allow_inf):
            self.error(node, "E006", f"'{where}': expected a finite number, but got {shorten(node.value)}")
            return None
        if math.isinf(value):  # bounds are for finite values; an open shoulder is checked by its owner
            return value
        if abs(value) > MAX_MAGNITUDE or 0.0 < abs(value) < MIN_MAGNITUDE:
            # 1e308 as a gain or radius, 1e-308 as a limit, passed every bound and then overflowed the
            # filter or divided by zero at the first cycle (the fault suite found both)
            self.error(node, "E006", f"'{where}': {shorten(node.value)} is not a plausible value: expected 0 or "
                                     f"a magnitude from {MIN_MAGNITUDE:g} to {MAX_MAGNITUDE:g} (SI units)")
            return None
        return value if self._check_bounds(node, where, value, bounds) else None

    def numbers(self, node: Node | None, where: str, *, length: int | None = None,
                allow_inf: bool = False) -> tuple[float, ...] | None:
        items = self.sequence(node, where, min_len=length, max_len=length)
        if items is None:
            return None
        out = [self.number(item, f"{where}[{i}]", allow_inf=allow_inf) for i, item in enumerate(items)]
        if any(v is None for v in out):
            return None
        return tuple(out)  # type: ignore[arg-type]

    def name(self, node: Node | None, where: str, registry: Registry) -> str | None:
        """A string that must be registered in ``registry``; E007 with the known names otherwise."""
        value = self.string(node, where)
        if value is None:
            return None
        if value not in registry:
            known = sorted(registry.names())
            close = suggest(value, known)
            hint = f"; did you mean '{close}'?" if close else ""
            self.error(node, "E007", f"'{where}': unknown {registry.kind} '{shorten(value)}'; known: "
                                     f"{', '.join(known) or '(none)'}{hint}")
            return None
        return value

    # -- parameter blocks ----------------------------------------------------------------------
    def read_params(self, node: Node | None, cls: type, where: str, *, reserved: tuple[str, ...] = ()) -> Any:
        """Validate a mapping against the ``param`` fields of dataclass ``cls``; return an instance."""
        fields = [f for f in dataclasses.fields(cls) if f.init]
        hints = typing.get_type_hints(cls)
        view = self.mapping(node, where, optional=[f.name for f in fields] + list(reserved))
        values: dict[str, Any] = {}
        if view is None:
            return cls()
        for f in fields:
            vnode = view.get(f.name)
            if vnode is None:
                continue
            value = self._typed(vnode, _join(where, f.name), hints.get(f.name, f.type))
            if value is None:
                continue
            if not isinstance(value, (bool, tuple)):
                msg = check_value(value, f.metadata) if f.metadata else None
                if msg is not None:
                    self.error(vnode, "E006", f"'{_join(where, f.name)}': {msg}")
                    continue
            values[f.name] = value
        return cls(**values)

    def _typed(self, node: Node, where: str, tp) -> Any:
        if tp is float:
            return self.number(node, where)
        if tp is bool:
            return self.boolean(node, where)
        if tp is int:
            return self.integer(node, where)
        if tp is str:
            return self.string(node, where)
        origin, args = typing.get_origin(tp), typing.get_args(tp)
        if origin is tuple and args and args[-1] is Ellipsis and args[0] is float:
            return self.numbers(node, where)
        if origin is tuple and args and all(a is float for a in args):
            return self.numbers(node, where, length=len(args))
        raise TypeError(f"read_params: unsupported field type {tp!r} for '{where}'")  # a programming error


_MISSING = object()


#: Magnitudes a number in a rule base or world may have (SI units: m, s, rad, and products of them):
#: far beyond any Pioneer-sized quantity, far inside where the filter's sums overflow.
MAX_MAGNITUDE = 1e6
MIN_MAGNITUDE = 1e-9


def child(node: Node | None, key: str) -> Node | None:
    """The value node of ``key`` in a mapping node (first occurrence), or None; records nothing."""
    if isinstance(node, MappingNode):
        for knode, vnode in node.value:
            if isinstance(knode, ScalarNode) and knode.value == key:
                return vnode
    return None


__all__ = ["Reader", "MappingView", "child"]
