"""Fields of a scenario document addressed by dotted paths, as ``binform sweep --set`` gives them.

A path is dot-separated mapping keys with list indices either in brackets or as a segment of
digits: ``time.dt``, ``initial.x[2][0]``, ``initial.x.2.0``, ``plant.per_agent.2.a`` (a
digits segment in a mapping is the integer key YAML reads ``2:`` as, or the string key
``"2"`` if only that exists). Values are YAML scalars or flow collections: ``0.002``,
``"sqrt(3)"``, ``[1, 1]``. Setting a field copies the document; a missing mapping key (and any
missing mapping above it) is created, a missing list entry or a step into a scalar is refused.
Whether a created key is a field the scenario knows is for the scenario reader to say.
"""

from __future__ import annotations

import copy
import re
from collections.abc import Sequence
from dataclasses import dataclass
from typing import Any

import yaml

Token = str | int  # str: a key (or a digits segment, resolved on use); int: a [i] index
_SEGMENT = re.compile(r"^(?P<key>[^.\[\]]*)(?P<indices>(\[\s*-?\d+\s*\])*)$")
_INDEX = re.compile(r"\[\s*(-?\d+)\s*\]")
_NUMBER = re.compile(
    r"^[-+]?(\d+\.?\d*|\.\d+)([eE][-+]?\d+)?$"
)  # 1e-3, which YAML 1.1 keeps a string


class FieldPathError(ValueError):
    """A path that does not parse or cannot address the document; the message says why."""


@dataclass(frozen=True)
class Axis:
    """One ``--set PATH=V1,V2,...``: the path as given, its tokens and its values."""

    path: str
    tokens: tuple[Token, ...]
    values: tuple[Any, ...]
    option: str  # the whole --set text, for messages


def parse_path(text: str) -> tuple[Token, ...]:
    """``"initial.x[2][0]"`` -> ``("initial", "x", 2, 0)``; FieldPathError when malformed."""
    text = text.strip()
    if not text:
        raise FieldPathError("the path is empty; give a dotted path such as time.dt")
    tokens: list[Token] = []
    for segment in text.split("."):
        match = _SEGMENT.match(segment.strip())
        if match is None or (not match["key"] and not match["indices"]):
            raise FieldPathError(
                f"segment {segment!r} of {text!r} is not a key or a key followed by [index]s; "
                "write e.g. time.dt or initial.x[2][0]"
            )
        if match["key"]:
            tokens.append(match["key"])
        elif not tokens:
            raise FieldPathError(f"{text!r} starts with an index; start with a top-level key")
        tokens.extend(int(i) for i in _INDEX.findall(match["indices"]))
    return tuple(tokens)


def split_values(text: str) -> list[str]:
    """Split ``V1,V2,...`` on the commas outside brackets, braces and quotes."""
    parts, depth, quote, start = [], 0, "", 0
    for i, ch in enumerate(text):
        if quote:
            if ch == quote:
                quote = ""
        elif ch in "\"'":
            quote = ch
        elif ch in "[{":
            depth += 1
        elif ch in "]}":
            depth -= 1
        elif ch == "," and depth == 0:
            parts.append(text[start:i])
            start = i + 1
    parts.append(text[start:])
    return parts


def parse_value(text: str) -> Any:
    """One value as YAML reads it (``0.002`` a float, ``"sqrt(3)"`` a string, ``[1, 1]`` a
    list), and ``1e-3`` a float too (YAML 1.1 reads a mantissa without a dot as a string);
    FieldPathError for an empty value or one that is not valid YAML."""
    if not text.strip():
        raise FieldPathError("a value is empty (two commas in a row, or a trailing comma)")
    if _NUMBER.match(text.strip()) and not text.strip().lstrip("+-").isdigit():
        return float(text)
    try:
        return yaml.safe_load(text)
    except yaml.YAMLError as exc:
        raise FieldPathError(f"value {text.strip()!r} is not valid YAML ({exc})") from None


def parse_axis(option: str) -> Axis:
    """``"time.dt=0.004,0.002"`` -> an :class:`Axis`; FieldPathError naming the fix."""
    path, sep, values = option.partition("=")
    if not sep:
        raise FieldPathError("give PATH=V1,V2,..., e.g. --set time.dt=0.004,0.002,0.001")
    tokens = parse_path(path)
    parsed = tuple(parse_value(v) for v in split_values(values))
    return Axis(path.strip(), tokens, parsed, option)


def _canonical(tokens: tuple[Token, ...]) -> tuple[Token, ...]:
    """A digits segment and an index as the same token: initial.x.2 is initial.x[2]."""
    return tuple(int(t) if isinstance(t, str) and t.isdigit() else t for t in tokens)


def conflicts(axes: Sequence[Axis], same: bool = True) -> list[str]:
    """Why some ``--set``s cannot be applied together: two that set the same field, or one a
    field inside the other's (``time=5`` and ``time.duration=1``: the second would step
    into a number, or the first overwrite the second; ``same=False``: those only). Empty
    when they can be applied, in any order."""
    out = []
    for n, later in enumerate(axes):
        for earlier in axes[:n]:
            a, b = _canonical(earlier.tokens), _canonical(later.tokens)
            if a == b and same:
                out.append(
                    f"--set {later.option!r}: {path_text(b)} is also set by "
                    f"--set {earlier.option!r}; give each field once"
                )
            elif a != b and (a == b[: len(a)] or b == a[: len(b)]):
                outer, inner = (earlier, later) if len(a) < len(b) else (later, earlier)
                out.append(
                    f"--set {earlier.option!r} and --set {later.option!r} conflict: "
                    f"{inner.path} is inside {outer.path}; set {inner.path} alone, or "
                    f"{outer.path} whole"
                )
    return out


def path_text(tokens: tuple[Token, ...]) -> str:
    """The canonical spelling of a path: keys dotted, indices in brackets."""
    out = ""
    for token in tokens:
        out += f"[{token}]" if isinstance(token, int) else (f".{token}" if out else token)
    return out


def _key(node: dict[Any, Any], token: str) -> Any:
    """The key of ``node`` that ``token`` names (an int key for a digits segment if present)."""
    if token.isdigit() and int(token) in node:
        return int(token)
    if token in node:
        return token
    return int(token) if token.isdigit() else token


def _step(node: Any, token: Token, where: str, create: bool) -> tuple[Any, Any]:
    """(container, key) of ``token`` inside ``node``; creates nothing itself."""
    if isinstance(node, list):
        if isinstance(token, str) and not token.isdigit():
            raise FieldPathError(f"{where} is a list: address its entries by index, e.g. [0]")
        index = int(token)
        if not -len(node) <= index < len(node):
            raise FieldPathError(
                f"{where} has {len(node)} entries, so index {index} does not exist "
                f"(use 0..{len(node) - 1})"
            )
        return node, index
    if isinstance(node, dict):
        if isinstance(token, int):
            raise FieldPathError(f"{where} is a mapping, not a list: address it by key")
        key = _key(node, token)
        if key not in node and not create:
            raise FieldPathError(f"{where} has no field {token!r}")
        return node, key
    raise FieldPathError(
        f"{where} is a {type(node).__name__} ({node!r}), so it has no field {token!r}"
    )


def get_field(doc: Any, tokens: tuple[Token, ...]) -> Any:
    """The value at ``tokens``; FieldPathError if it does not exist."""
    node, where = doc, "the scenario"
    for n, token in enumerate(tokens):
        container, key = _step(node, token, where, create=False)
        node, where = container[key], path_text(tokens[: n + 1])
    return node


def has_field(doc: Any, tokens: tuple[Token, ...]) -> bool:
    """True when the document holds a value at ``tokens``."""
    try:
        get_field(doc, tokens)
    except FieldPathError:
        return False
    return True


def with_field(doc: Any, tokens: tuple[Token, ...], value: Any) -> Any:
    """A deep copy of ``doc`` with ``value`` at ``tokens``: missing mapping keys along the way
    are created (as empty mappings, the last one as the value); FieldPathError for a missing
    list entry or a step into a scalar."""
    out = copy.deepcopy(doc)
    node, where = out, "the scenario"
    for n, token in enumerate(tokens):
        container, key = _step(node, token, where, create=True)
        if n == len(tokens) - 1:
            container[key] = copy.deepcopy(value)
            break
        if isinstance(container, dict) and (key not in container or container[key] is None):
            nxt = tokens[n + 1]
            if isinstance(nxt, int):
                raise FieldPathError(
                    f"{path_text(tokens[: n + 1])} does not exist, so it has no entry [{nxt}]"
                )
            container[key] = {}
        node, where = container[key], path_text(tokens[: n + 1])
    return out
