"""Property: whatever file it is given, the scenario loader returns a Scenario or raises
ScenarioError (the field and the fix), and nothing else, quickly and in bounded memory.

Three generators: random bytes; random YAML documents; and the paper's run A with one
field anywhere in it replaced by a random value (the files a user really gets wrong)."""

from __future__ import annotations

import os
import time
import tracemalloc
from pathlib import Path
from typing import Any

import yaml
from hypothesis import HealthCheck, example, given, settings
from hypothesis import strategies as st

from binform_sim.scenario import ScenarioError, load_scenario
from support import PAPER

GOOD = yaml.safe_load((PAPER / "a_leader_only.yaml").read_text())
SECONDS_PER_FILE = 5.0
PEAK_MB = 200.0
# The suite draws the same examples on every run (a submission must not pass or fail CI by
# luck); BINFORM_FUZZ=N draws N new random ones per test instead (docs/reference/scenario.md):
#   BINFORM_FUZZ=2000 .venv/bin/python -m pytest tests/unit/test_loader_fuzz.py -n 0
RANDOM_EXAMPLES = int(os.environ.get("BINFORM_FUZZ", "0") or 0)
FUZZ = settings(
    max_examples=RANDOM_EXAMPLES or 60,
    derandomize=not RANDOM_EXAMPLES,
    database=None,  # no example store between runs either
    deadline=None,  # bounded below by SECONDS_PER_FILE, on the slowest CI machine too
    suppress_health_check=[HealthCheck.function_scoped_fixture, HealthCheck.too_slow],
)
EXTREME = [0, -0.0, 5e-324, 1e-300, 1e308, -1e308, 2**63, 10**30, float("inf"), float("nan")]

scalars = st.one_of(
    st.none(),
    st.booleans(),
    st.integers(min_value=-(10**12), max_value=10**12),
    st.floats(allow_nan=True, allow_infinity=True),
    st.sampled_from(EXTREME),
    st.text(max_size=30),
    st.sampled_from(["1e9", "eye 3", "zeros 2 2", "-1", "nan", "inf", "2*pi", "[1, 2]", ""]),
)
documents = st.recursive(
    scalars,
    lambda inner: st.one_of(
        st.lists(inner, max_size=6), st.dictionaries(st.text(max_size=10), inner, max_size=6)
    ),
    max_leaves=40,
)


def paths(doc: Any, prefix: tuple = ()) -> list[tuple]:
    """Every path to a value inside ``doc`` (dict keys and list indices)."""
    out = [prefix]
    if isinstance(doc, dict):
        for key, value in doc.items():
            out += paths(value, (*prefix, key))
    elif isinstance(doc, list):
        for index, value in enumerate(doc):
            out += paths(value, (*prefix, index))
    return out


GOOD_PATHS = [p for p in paths(GOOD) if p]


def replaced(doc: Any, path: tuple, value: Any) -> Any:
    copy = yaml.safe_load(yaml.safe_dump(doc))
    node = copy
    for part in path[:-1]:
        node = node[part]
    node[path[-1]] = value
    return copy


def load_bounded(path: Path) -> None:
    """Load ``path``: only ScenarioError may escape, within the time and memory bounds."""
    tracemalloc.start()
    started = time.monotonic()
    try:
        load_scenario(path)
    except ScenarioError as exc:
        assert str(exc)  # a message, naming what was wrong
    finally:
        elapsed = time.monotonic() - started
        _, peak = tracemalloc.get_traced_memory()
        tracemalloc.stop()
    assert elapsed < SECONDS_PER_FILE, f"{elapsed:.1f} s"
    assert peak / 2**20 < PEAK_MB, f"{peak / 2**20:.0f} MB"


@FUZZ
@given(data=st.binary(max_size=2000))
def test_random_bytes(tmp_path_factory, data: bytes) -> None:
    path = tmp_path_factory.mktemp("fuzz") / "bytes.yaml"
    path.write_bytes(data)
    load_bounded(path)


@FUZZ
@given(doc=documents)
def test_random_documents(tmp_path_factory, doc: Any) -> None:
    path = tmp_path_factory.mktemp("fuzz") / "doc.yaml"
    path.write_text(yaml.safe_dump(doc))
    load_bounded(path)


@FUZZ
@given(where=st.sampled_from(GOOD_PATHS), value=documents)
@example(where=("reference_velocity",), value={})  # an assert, found by this fuzz (issue 21)
@example(where=("time", "duration"), value=1e308)  # OverflowError
@example(where=("agents",), value=10**30)  # never ended
def test_the_paper_run_with_one_field_replaced(tmp_path_factory, where: tuple, value: Any) -> None:
    path = tmp_path_factory.mktemp("fuzz") / "changed.yaml"
    path.write_text(yaml.safe_dump(replaced(GOOD, where, value)))
    load_bounded(path)
