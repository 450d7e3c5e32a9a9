"""Scenario files that must be refused at once, with the field and the fix, and nothing else:
no traceback, no memory blow-up."""

from __future__ import annotations

import copy
import os
import tracemalloc
from pathlib import Path

import pytest
import yaml

from binform_sim.scenario import ScenarioError, load_scenario
from support import PAPER

GOOD = yaml.safe_load((PAPER / "a_leader_only.yaml").read_text())


PEAK_BYTES = 16 * 2**20  # what reading a refused file may allocate at most


def refused(path: Path, *words: str) -> str:
    """The refusal of ``path``, which allocated little on the way (numpy's arrays count:
    tracemalloc traces them): nothing too large is built before it is refused."""
    tracemalloc.start()
    try:
        with pytest.raises(ScenarioError) as caught:
            load_scenario(path)
        peak = tracemalloc.get_traced_memory()[1]
    finally:
        tracemalloc.stop()
    assert peak < PEAK_BYTES, f"{peak / 2**20:.0f} MiB allocated to refuse {path}"
    text = str(caught.value)
    for word in words:
        assert word in text, text
    return text


def write(tmp_path: Path, data: bytes | str) -> Path:
    path = tmp_path / "bad.yaml"
    path.write_bytes(data if isinstance(data, bytes) else data.encode())
    return path


def with_change(tmp_path: Path, base: dict | None = None, **changes: object) -> Path:
    """Paper run A (or ``base``) with ``a__b=value`` setting field a.b."""
    doc = yaml.safe_load(yaml.safe_dump(GOOD if base is None else base))
    for dotted, value in changes.items():
        node = doc
        *parents, leaf = dotted.split("__")
        for part in parents:
            node = node[part]
        node[leaf] = value
    return write(tmp_path, yaml.safe_dump(doc))


@pytest.mark.parametrize(
    ("data", "words"),
    [
        (bytes(range(256)) * 4, ("binary",)),
        ("name: x\n".encode("utf-16"), ("binary",)),  # UTF-16 holds NUL bytes
        (b"name: \xff\xfe caf\xe9\n", ("not UTF-8", "save the file as UTF-8")),
        ("a: &x [1, *x]\n", ("alias *x", "inside the value it names")),
        (
            "a: &x [[[[[[[[[[[[[[[[[[[[1]]]]]]]]]]]]]]]]]]]]\nb: [[[[[[[[[[[[[[*x]]]]]]]]]]]]]]\n",
            ("nests",),
        ),
        ("x: " + "[" * 5000 + "]" * 5000 + "\n", ("nest",)),
        ("x:\n" + "".join("  " * k + "- \n" for k in range(40)), ("nests deeper",)),
        ("x: [1, 2\n", ("not valid YAML",)),
    ],
)
def test_unreadable_files_are_refused(tmp_path: Path, data: bytes | str, words: tuple) -> None:
    refused(write(tmp_path, data), *words)


@pytest.mark.parametrize(
    ("text", "where"),
    [
        ("time: {dt: 0.001, duration: 30, dt: 0.01}\n", ("line 1, column 33", "line 1, column 8")),
        ("plant: {model: linear}\nname: x\nplant: {model: cubic}\n", ("line 3", "line 1")),
        ("graph:\n  edges: [[2, 1]]\n  z:\n    - {a: 1, a: 2}\n", ("line 4", "line 4")),
    ],
)
def test_a_key_given_twice_is_refused_naming_both_lines(
    tmp_path: Path, text: str, where: tuple[str, str]
) -> None:
    """YAML keeps the last of two equal keys: a typo would silently change the run."""
    message = refused(write(tmp_path, text), "a second time", "keep one of the two")
    second, first = where
    assert message.index(second) < message.index(f"first at {first}"), message


def test_an_empty_reference_velocity_is_named_not_asserted(tmp_path: Path) -> None:
    """Found by the loader fuzz (issue 21): reference_velocity: {} ended in an assert."""
    refused(with_change(tmp_path, reference_velocity={}), "reference_velocity", "missing or empty")


def test_an_alias_bomb_is_refused_at_once(tmp_path: Path) -> None:
    """9^12 values from 13 short lines: refused from the aliases' counts, before anything
    (the composer's node graph, a walk over it) is built."""
    lines = ["a0: &a0 [x, x, x, x, x, x, x, x, x]"]
    lines += [f"a{k}: &a{k} [{', '.join([f'*a{k - 1}'] * 9)}]" for k in range(1, 12)]
    refused(write(tmp_path, "\n".join(lines) + "\nname: *a11\n"), "more than", "alias counts")


def test_a_file_with_the_anchors_safe_dump_writes_reads_as_written(tmp_path: Path) -> None:
    """PyYAML writes an anchor and aliases for a value used twice; such a file is the same
    scenario, and no two fields share one object."""
    from binform_sim.scenario.text import parse_yaml

    doc = yaml.safe_load(yaml.safe_dump(GOOD))
    doc["reference_velocity"]["G"] = copy.deepcopy(doc["reference_velocity"]["Gamma"])
    plain = write(tmp_path, yaml.safe_dump(doc))
    doc["reference_velocity"]["G"] = doc["reference_velocity"]["Gamma"]  # one object
    text = yaml.safe_dump(doc)
    assert "&id001" in text and "*id001" in text and "*id" not in plain.read_text()
    parsed, problems = parse_yaml(text)
    assert problems == [] and parsed == yaml.safe_load(plain.read_text())
    assert parsed["reference_velocity"]["G"] is not parsed["reference_velocity"]["Gamma"]
    aliased = tmp_path / "aliased.yaml"
    aliased.write_text(text)
    assert repr(load_scenario(aliased).agent_config(2)) == repr(
        load_scenario(plain).agent_config(2)
    )


def test_a_directory_and_a_huge_file(tmp_path: Path) -> None:
    refused(tmp_path, "is a directory")
    fifo = tmp_path / "fifo.yaml"
    os.mkfifo(fifo)  # reading it would block forever
    for special in (fifo, Path("/dev/zero")):
        assert "does not exist" not in refused(special, "is not a regular file")
    big = tmp_path / "big.yaml"
    big.write_bytes(b"# " + b"x" * (5 * 2**20) + b"\n")
    refused(big, "more than the limit", "binform scenario generate")


@pytest.mark.parametrize(
    ("changes", "words"),
    [
        ({"initial__x": "-" * 200_000 + "1"}, ("initial.x", "limit")),
        ({"reference_velocity__Phi": {"zeros": [200000, 200000]}}, ("Phi", "limit")),
        ({"reference_velocity__Phi": {"eye": 1000000}}, ("Phi", "limit")),
        ({"reference_velocity__Phi": {"kron": [{"eye": 3000}, {"eye": 3000}]}}, ("limit",)),
        ({"time__duration": 1e9}, ("time.duration", "limit")),
        ({"graph__edges": [[2, True], [3, 2]]}, ("graph.edges[1]", "[head, tail]")),
    ],
)
def test_values_beyond_the_bounds_are_refused(tmp_path: Path, changes: dict, words: tuple) -> None:
    refused(with_change(tmp_path, **changes), *words)


OBSERVER = yaml.safe_load((PAPER / "d_sec5_observer.yaml").read_text())
REALTIME = yaml.safe_load((PAPER.parent / "realtime" / "a_leader_only.yaml").read_text())


@pytest.mark.parametrize(
    ("base", "changes", "words"),
    [
        (GOOD, {"time__duration": 1e308}, ("time.duration", "limit of 1e+12")),
        (GOOD, {"time__dt": 1e-300}, ("time.dt", "whole number of nanoseconds")),
        (GOOD, {"agents": 1e30}, ("agents", "from 2 to 10000")),
        (GOOD, {"agents": 2**63}, ("agents", "from 2 to 10000")),
        (REALTIME, {"realtime__control_rate_hz": 1e-300}, ("control_rate_hz", "too long")),
        (REALTIME, {"realtime__plant_rate_hz": 1e308}, ("realtime.",)),
        (
            OBSERVER,
            {"disturbance__Phi": [[1e308 * (i == j) for j in range(6)] for i in range(6)]},
            ("disturbance.Phi", "limit of 1e+12"),
        ),
        (
            OBSERVER,
            {
                "disturbance__w0": [1e308] * 6,
                "disturbance__Gamma": [[1, 1, 1, 0, 0, 0], [0, 0, 0, 1, 1, 1]],
            },
            ("disturbance.w0", "limit of 1e+12"),
        ),
    ],
)
def test_extreme_numbers_are_refused_naming_the_field(
    tmp_path: Path, base: dict, changes: dict, words: tuple
) -> None:
    """Issue 21: each of these ended in an OverflowError or LinAlgError traceback, or never
    ended (a team of 10^30 agents was being built before any check)."""
    refused(with_change(tmp_path, base, **changes), *words)
