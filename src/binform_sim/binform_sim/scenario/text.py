"""A scenario file's text into a YAML document, within bounds a scenario never needs to pass.

Checked before anything is built, so that no file can cost more than a moment and a few MB:
its size, that it is UTF-8 text, nesting depth and node count with every alias counted as
the value it stands for (measured on the parser's events, which never recurse, so an alias
bomb, which expands exponentially, is refused before anything is built, while a file in which
``yaml.safe_dump`` wrote anchors for repeated values reads as written), and no key given twice
in one mapping (YAML keeps the last one: a second ``dt`` would silently change the run). Each
failure is a :class:`~binform_sim.scenario.model.Problem` naming the limit and the fix.
"""

from __future__ import annotations

from pathlib import Path
from typing import Any

import yaml

from binform_sim.scenario.model import Problem

MAX_FILE_BYTES = 4 * 2**20  # a 1000-agent scenario in 3-D with 20,000 edges is ~0.5 MB
MAX_DEPTH = 32  # the deepest scenario nests about 8 levels (constructors inside sections)
MAX_NODES = 2_000_000  # YAML scalars, sequences and mappings in the file

Loader = getattr(yaml, "CSafeLoader", yaml.SafeLoader)


def read_text(path: Path) -> tuple[str | None, list[Problem]]:
    """The file's text, or the problems that keep it from being read as a scenario."""
    if path.is_dir():
        return None, [Problem("file", "is a directory.", "pass the path of a scenario YAML file")]
    if path.exists() and not path.is_file():
        return None, [
            Problem(
                "file",
                "is not a regular file (a device, FIFO or socket).",
                "pass the path of a scenario YAML file",
            )
        ]
    if not path.is_file():
        return None, [Problem("file", "does not exist.", "pass the path of a scenario YAML file")]
    size = path.stat().st_size
    if size > MAX_FILE_BYTES:
        return None, [
            Problem(
                "file",
                f"is {size} bytes, more than the limit of "
                f"{MAX_FILE_BYTES} ({MAX_FILE_BYTES // 2**20} MiB).",
                "give positions and matrices compactly (formation.positions, "
                "constructors such as {eye: n}) or generate the scenario with "
                "`binform scenario generate`",
            )
        ]
    data = path.read_bytes()
    if b"\0" in data:
        return None, [
            Problem(
                "file",
                "is binary (it holds NUL bytes), not YAML text.",
                "pass the scenario's .yaml file",
            )
        ]
    try:
        return data.decode("utf-8"), []
    except UnicodeDecodeError as exc:
        return None, [
            Problem(
                "file",
                f"is not UTF-8 text (byte 0x{data[exc.start]:02x} at offset {exc.start}).",
                "save the file as UTF-8",
            )
        ]


def _where(mark: Any) -> str:
    return f"line {mark.line + 1}, column {mark.column + 1}" if mark else "file"


def _repeated_key(root: yaml.Node) -> Problem | None:
    """The first key that a mapping of the document gives twice, naming both lines (a node
    that aliases share is looked at once)."""
    stack, seen = [root], set()
    while stack:
        node = stack.pop()
        if id(node) in seen:
            continue
        seen.add(id(node))
        if isinstance(node, yaml.MappingNode):
            first: dict[str, Any] = {}
            for key, value in node.value:
                if isinstance(key, yaml.ScalarNode):
                    if key.value in first:
                        return Problem(
                            _where(key.start_mark),
                            f"gives the key {key.value!r} a second time (first at "
                            f"{_where(first[key.value])}); YAML would keep only the last.",
                            "keep one of the two",
                        )
                    first[key.value] = key.start_mark
                stack.append(value)
        elif isinstance(node, yaml.SequenceNode):
            stack.extend(node.value)
    return None


def _too_many() -> Problem:
    return Problem(
        "file",
        f"holds more than {MAX_NODES} YAML values (an alias counts as the value it stands for).",
        "use matrix constructors and formation.positions",
    )


def _too_deep(event: Any) -> Problem:
    return Problem(
        _where(event.start_mark),
        f"nests deeper than {MAX_DEPTH} levels (an alias counts as the value it stands for).",
        "flatten the structure",
    )


def _bounds_problem(text: str) -> tuple[Problem | None, bool]:
    """The first bound the document's events pass (MAX_DEPTH levels, MAX_NODES values; an
    alias counts as the values and levels of the value its anchor names), and whether the
    document uses an alias."""
    anchored: dict[str, tuple[int, int]] = {}  # anchor -> (values, levels) of its value
    open_: list[list[Any]] = []  # per open collection: [values, levels inside, anchor]
    total, aliased = 0, False
    for event in yaml.parse(text, Loader=Loader):
        if isinstance(event, (yaml.SequenceEndEvent, yaml.MappingEndEvent)):
            size, inside, anchor = open_.pop()
            if anchor is not None:
                anchored[anchor] = (size, inside + 1)
            if open_:
                open_[-1][0] += size
                open_[-1][1] = max(open_[-1][1], inside + 1)
            continue
        if isinstance(event, yaml.AliasEvent):
            if event.anchor not in anchored:  # undefined, or inside the value it names
                return Problem(
                    _where(event.start_mark),
                    f"uses the alias *{event.anchor} inside the value it names.",
                    "write the value out",
                ), True
            aliased, opens = True, False
            size, levels = anchored[event.anchor]
        elif isinstance(event, (yaml.SequenceStartEvent, yaml.MappingStartEvent)):
            size, levels, opens = 1, 1, True
        elif isinstance(event, yaml.ScalarEvent):
            size, levels, opens = 1, 0, False
        else:
            continue
        total += size
        if total > MAX_NODES:
            return _too_many(), aliased
        if len(open_) + levels > MAX_DEPTH:
            return _too_deep(event), aliased
        if opens:
            open_.append([1, 0, event.anchor])
            continue
        if isinstance(event, yaml.ScalarEvent) and event.anchor is not None:
            anchored[event.anchor] = (1, 0)
        if open_:
            open_[-1][0] += size
            open_[-1][1] = max(open_[-1][1], levels)
    return None, aliased


def _unshared(value: Any) -> Any:
    """The document with every alias's value copied, so that no reader can change two places
    at once (PyYAML gives an alias the same object as its anchor)."""
    if isinstance(value, dict):
        return {k: _unshared(v) for k, v in value.items()}
    if isinstance(value, list):
        return [_unshared(v) for v in value]
    return value


def parse_yaml(text: str) -> tuple[Any, list[Problem]]:
    """The YAML document, or the problems (syntax, depth, size, a repeated key) that
    refuse it."""
    try:
        bounds, aliased = _bounds_problem(text)
        if bounds is not None:
            return None, [bounds]
        loader = Loader(text)
        try:
            root = loader.get_single_node()
            repeated = _repeated_key(root) if root is not None else None
            if repeated is not None:
                return None, [repeated]
            if root is None:
                return None, []
            document = loader.construct_document(root)
            return (_unshared(document) if aliased else document), []
        finally:
            loader.dispose()
    except yaml.YAMLError as exc:
        mark = getattr(exc, "problem_mark", None)
        reason = getattr(exc, "problem", None) or str(exc)
        return None, [
            Problem(_where(mark), f"is not valid YAML: {reason}.", "fix the YAML syntax there")
        ]
