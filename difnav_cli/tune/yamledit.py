"""Change values of a YAML text in place: comments, layout, key order and flow style all stay.

A tuned rule base is the input file with only the tuned numbers changed, so that a person can diff
it against the original and keep reading its comments. The loader already keeps every node's
position (``config/yamlnodes``); this module replaces the text of a scalar node between its start
and end marks and leaves every other character of the file as it was.

API
---
``set_values(text, values, path="<string>") -> str``
    ``values`` maps dotted paths ('fusion.q_v', 'fuzzy.inputs.d_min.sets.S.points.1': sequence items by
    index) to new values (float, int, bool, str). Each path must name a plain or quoted scalar that is
    not anchored or aliased (changing a shared node would change every place that uses it), has no
    explicit tag and is not a block scalar (``|``/``>``); otherwise ``DifnavError`` (exit 2) with
    file:line:col. Where the old value is followed on its line by spaces and a comment, the comment
    stays in its column when the new text allows. The result is re-read and each path checked to
    hold exactly its new value. Text that is not YAML raises the loader's ``ConfigError`` (E001...).
    Types are the caller's: an int field must be given an int (the search space gives ints for them).
``format_value(value) -> str``
    YAML text of a value: floats round-trip exactly (``repr``, the shortest text that reads back as
    the same float), with a dot in the mantissa ('1.0e-05': YAML 1.1 reads '1e-05' as a string),
    '.inf' / '-.inf' / '.nan'; ints as ints; 'true' / 'false'; strings plain where YAML reads them
    back as that string in block and flow context alike, else quoted.
``with_header(text, lines) -> str``
    The text with a '# '-prefixed header block at its top (after a BOM and '%' directives), ended
    by a blank line. Its first line is '# difnav tune: ...' (the marker is added to ``lines[0]`` if
    it lacks it); a header that already starts the file with that marker is replaced, not stacked.
``find_node(root, segments) -> Lookup``
    Walk a node tree along path segments (mapping keys; sequence indexes as decimal text); reports
    the node found, or how far the walk got, for the caller's own message.
"""

from __future__ import annotations

import math
import re
from dataclasses import dataclass
from typing import Mapping, Sequence

import yaml
from yaml.nodes import MappingNode, Node, ScalarNode, SequenceNode

from difnav_cli.config.yamlnodes import load_yaml_text, node_kind, node_position, scalar_value, shorten
from difnav_cli.errors import DifnavError
from difnav_cli.registry import suggest

#: The first words of a header written by ``difnav tune`` (after '# ').
HEADER_MARK = "difnav tune:"

# Strings written without quotes: identifier-like and read back as a string (not true/null/1.5).
_PLAIN_STR = re.compile(r"[A-Za-z_][A-Za-z0-9_./^-]*")
_RESOLVER = yaml.resolver.Resolver()
_STR_TAG = "tag:yaml.org,2002:str"
# A sequence index as a path segment: one spelling per item ('01' would name item 1 a second way).
_INDEX = re.compile(r"0|[1-9][0-9]*")


@dataclass(frozen=True)
class Lookup:
    """Result of ``find_node``: ``node`` at the path (None if the walk stopped early), the deepest
    node reached (``last``) and how many segments matched (``depth``)."""

    node: Node | None
    last: Node
    depth: int


def split_path(path: str, file: str = "<string>") -> list[str]:
    """'a.b.0' -> ['a', 'b', '0']; empty segments are a usage error (``file`` names the YAML in it)."""
    parts = path.split(".")
    if not path or any(not p for p in parts):
        raise DifnavError(f"{file}: '{shorten(path)}': expected a dotted path such as 'fusion.q_v'", exit_code=2)
    return parts


def find_node(root: Node, segments: Sequence[str]) -> Lookup:
    """Follow ``segments`` from ``root`` (first occurrence of a repeated key)."""
    node = root
    for depth, seg in enumerate(segments):
        nxt = None
        if isinstance(node, MappingNode):
            for k, v in node.value:
                if isinstance(k, ScalarNode) and k.value == seg:
                    nxt = v
                    break
        elif isinstance(node, SequenceNode) and _INDEX.fullmatch(seg) and int(seg) < len(node.value):
            nxt = node.value[int(seg)]
        if nxt is None:
            return Lookup(None, node, depth)
        node = nxt
    return Lookup(node, node, len(segments))


def describe_miss(file: str, segments: Sequence[str], look: Lookup) -> str:
    """One line saying why ``find_node`` stopped: 'FILE:L:C: 'a.b' has no key 'c'; did you mean ...'."""
    where = ".".join(segments[: look.depth]) or "the document"
    quoted = f"'{where}'" if look.depth else where
    seg = segments[look.depth]
    line, col = node_position(look.last)
    head = f"{file}:{line}:{col}: '{'.'.join(segments)}'"
    node = look.last
    if isinstance(node, MappingNode):
        keys = [k.value for k, _ in node.value if isinstance(k, ScalarNode)]
        close = suggest(seg, keys)
        hint = f"; did you mean '{close}'?" if close else (f"; its keys: {', '.join(map(str, keys))}" if keys else "")
        return f"{head}: {quoted} has no key '{shorten(seg)}'{hint}"
    if isinstance(node, SequenceNode):
        n = len(node.value)
        return f"{head}: {quoted} is a list of {n} item{'s' if n != 1 else ''}: expected an index 0..{n - 1}, " \
               f"but got '{shorten(seg)}'"
    return f"{head}: {quoted} is {node_kind(node)}, not a mapping or a list"


class _MarkingLoader(yaml.SafeLoader):
    """Composes like SafeLoader and notes nodes that are anchored or aliased, and explicit tags."""

    def __init__(self, stream):
        super().__init__(stream)
        self.shared: set[int] = set()
        self.tagged: set[int] = set()

    def compose_node(self, parent, index):
        event = self.peek_event()
        node = super().compose_node(parent, index)
        if isinstance(event, yaml.AliasEvent) or getattr(event, "anchor", None) is not None:
            self.shared.add(id(node))
        if isinstance(event, yaml.ScalarEvent) and event.tag is not None:
            self.tagged.add(id(node))
        return node


def _compose(text: str, path: str) -> tuple[Node, set[int], set[int]]:
    load_yaml_text(text, path)  # the limits and the one-line syntax errors of every other reader
    loader = _MarkingLoader(text)
    try:
        root = loader.get_single_node()
        return root, loader.shared, loader.tagged
    finally:
        loader.dispose()


def set_values(text: str, values: Mapping[str, object], path: str = "<string>") -> str:
    """``text`` with the scalar at each dotted path of ``values`` replaced by ``format_value(value)``."""
    root, shared, tagged = _compose(text, path)
    edits: list[tuple[int, int, str, str]] = []  # (start, end, new text, dotted path)
    seen: dict[int, str] = {}
    for dotted, value in values.items():
        segments = split_path(dotted, path)
        look = find_node(root, segments)
        if look.node is None:
            raise DifnavError(describe_miss(path, segments, look), exit_code=2)
        node = look.node
        line, col = node_position(node)
        at = f"{path}:{line}:{col}: '{dotted}'"
        if not isinstance(node, ScalarNode):
            raise DifnavError(f"{at}: is {node_kind(node)}, not a single value", exit_code=2)
        if id(node) in shared:
            raise DifnavError(f"{at}: the value is anchored or aliased (&/*): changing it would change every "
                              f"place that shares it; write it out", exit_code=2)
        if id(node) in tagged:
            raise DifnavError(f"{at}: the value has an explicit tag (!...): write it without", exit_code=2)
        if node.style in ("|", ">"):
            raise DifnavError(f"{at}: a block scalar ({node.style}) cannot be replaced in place", exit_code=2)
        if id(node) in seen:
            raise DifnavError(f"{at}: the same value as '{seen[id(node)]}', given twice", exit_code=2)
        seen[id(node)] = dotted
        edits.append((node.start_mark.index, node.end_mark.index, format_value(value), dotted))
    out = text
    for start, end, new, _ in sorted(edits, reverse=True):  # from the end: earlier offsets stay valid
        out = out[:start] + new + _keep_comment_column(out, start, end, len(new))
    _verify(out, path, values)
    return out


def _keep_comment_column(text: str, start: int, end: int, new_len: int) -> str:
    """The text after the old value, with the spaces before the comment that ends its line (if any)
    resized by the change in length, so the comment keeps its column (at least one space stays)."""
    rest = text[end:]
    if "\n" in text[start:end]:
        return rest
    eol = rest.find("\n")
    line = rest if eol < 0 else rest[:eol]
    hash_at = _comment_start(line)
    if hash_at is None:
        return rest
    gap_start = len(line[:hash_at].rstrip(" "))
    if gap_start == hash_at:  # a tab before the comment: leave it
        return rest
    spaces = (hash_at - gap_start) - (new_len - (end - start))
    return rest[:gap_start] + " " * max(1, spaces) + rest[hash_at:]


def _comment_start(line: str) -> int | None:
    """Index of the '#' that starts a comment in the rest of a line (after a value: the flow
    punctuation, other scalars, quoted strings), or None."""
    quote = None
    i = 0
    while i < len(line):
        c = line[i]
        if quote == "'":
            if c == "'" and line[i + 1:i + 2] == "'":
                i += 1  # '' is an escaped quote
            elif c == "'":
                quote = None
        elif quote == '"':
            if c == "\\":
                i += 1
            elif c == '"':
                quote = None
        elif c in "'\"":
            quote = c
        elif c == "#" and i > 0 and line[i - 1] in " \t":
            return i
        i += 1
    return None


def _same(a: object, b: object) -> bool:
    if isinstance(a, float) and isinstance(b, float) and math.isnan(a) and math.isnan(b):
        return True
    return type(a) is type(b) and a == b


def _verify(text: str, path: str, values: Mapping[str, object]) -> None:
    # libyaml where present: this pass reads values only, no limits or marks are needed from it
    root = yaml.compose(text, Loader=getattr(yaml, "CSafeLoader", yaml.SafeLoader))
    for dotted, value in values.items():
        node = find_node(root, split_path(dotted)).node
        got = scalar_value(node) if isinstance(node, ScalarNode) else node
        if not _same(got, _plain(value)):
            raise DifnavError(f"{path}: '{dotted}': writing {value!r} as '{format_value(value)}' read back as "
                              f"{got!r} (a bug in difnav tune's YAML writer)", exit_code=2)


def _plain(value: object) -> object:
    """A numpy scalar (np.float64, np.int64, np.bool_) as the Python scalar it holds; else ``value``."""
    if type(value) not in (bool, int, float, str, type(None)) and hasattr(value, "item"):
        return value.item()
    return value


def format_value(value: object) -> str:
    """YAML text for a float, int, bool, str or None that reads back as exactly ``value``."""
    value = _plain(value)
    if value is None:
        return "null"
    if isinstance(value, bool):
        return "true" if value else "false"
    if isinstance(value, int):
        return str(value)
    if isinstance(value, float):
        if math.isnan(value):
            return ".nan"
        if math.isinf(value):
            return ".inf" if value > 0 else "-.inf"
        text = repr(value)  # the shortest decimal that reads back as this float
        if "e" in text:
            mantissa, exponent = text.split("e")
            if "." not in mantissa:  # YAML 1.1 needs the dot: '1e-05' is a string to it
                mantissa += ".0"
            text = f"{mantissa}e{exponent}"
        return text
    if isinstance(value, str):
        if _PLAIN_STR.fullmatch(value) and _RESOLVER.resolve(ScalarNode, value, (True, False)) == _STR_TAG:
            return value
        if value.isprintable():
            return "'" + value.replace("'", "''") + "'"
        return '"' + "".join(_escape(c) for c in value) + '"'
    raise TypeError(f"format_value: cannot write a {type(value).__name__} as a YAML scalar")


def _escape(c: str) -> str:
    if c == '"':
        return '\\"'
    if c == "\\":
        return "\\\\"
    if c.isprintable():
        return c
    code = ord(c)
    return f"\\x{code:02x}" if code < 0x100 else (f"\\u{code:04x}" if code < 0x10000 else f"\\U{code:08x}")


def with_header(text: str, lines: Sequence[str]) -> str:
    """``text`` with a 'difnav tune' header comment at its top, replacing one already there."""
    newline = "\r\n" if "\r\n" in text else "\n"
    bom = "\ufeff" if text.startswith("\ufeff") else ""
    body = text[len(bom):].splitlines(keepends=True)
    i = 0
    while i < len(body) and body[i].startswith("%"):  # directives stay first
        i += 1
    head, rest = body[:i], body[i:]
    if rest and _is_mark(rest[0]):
        j = 1
        while j < len(rest) and rest[j].lstrip(" ").startswith("#"):
            j += 1
        if j < len(rest) and not rest[j].strip():
            j += 1  # the blank line that ends it
        rest = rest[j:]
    flat = [part for line in lines for part in str(line).split("\n")] or [""]
    if not flat[0].startswith(HEADER_MARK):
        flat[0] = f"{HEADER_MARK} {flat[0]}".rstrip()
    header = "".join(("# " + part.rstrip() if part.strip() else "#") + newline for part in flat)
    return bom + "".join(head) + header + newline + "".join(rest)


def _is_mark(line: str) -> bool:
    return line.startswith("# " + HEADER_MARK) or line.startswith("#" + HEADER_MARK)


__all__ = ["set_values", "format_value", "with_header", "find_node", "describe_miss", "split_path", "Lookup",
           "HEADER_MARK"]
