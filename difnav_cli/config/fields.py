"""Parameter fields: dataclass fields that carry their unit, range and documentation.

Parameter dataclasses (controller gains, filter and robot limits, world settings) declare each field
with ``param(...)``; the YAML loader validates a parameter block against those fields (unknown keys,
types, ranges), the JSON Schema is generated from them, and ``rules show`` prints their docs.
"""

from __future__ import annotations

import dataclasses
import math
from typing import Any


def param(
    default: Any,
    *,
    unit: str = "",
    doc: str,
    gt: float | None = None,
    ge: float | None = None,
    le: float | None = None,
    lt: float | None = None,
    choices: tuple | None = None,
) -> Any:
    """A dataclass field with a default, a unit ('m', 'm/s', 'rad/s', '1', ...), a docstring and bounds.

    ``gt``/``ge``/``lt``/``le`` are exclusive/inclusive numeric bounds; ``choices`` restricts strings.
    """
    meta = {"unit": unit, "doc": doc, "gt": gt, "ge": ge, "le": le, "lt": lt, "choices": choices}
    return dataclasses.field(default=default, metadata=meta)


def check_value(value: float, meta: dict) -> str | None:
    """Return a message if ``value`` breaks the bounds in ``meta`` (from ``param``), else None."""
    if isinstance(value, float) and not math.isfinite(value):
        return f"expected a finite number, but got {value!r}"
    for key, op, word in (("gt", float.__gt__, ">"), ("ge", float.__ge__, ">="),
                          ("lt", float.__lt__, "<"), ("le", float.__le__, "<=")):
        bound = meta.get(key)
        if bound is not None and not op(float(value), float(bound)):
            return f"expected a value {word} {bound:g}, but got {value!r}"
    choices = meta.get("choices")
    if choices is not None and value not in choices:
        return f"expected one of {', '.join(map(str, choices))}, but got {value!r}"
    return None
