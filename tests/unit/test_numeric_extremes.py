"""Every number a user can type (issue 33): each numeric field of the paper's runs A and D and
of a cubic-plant scenario with every sensing and realtime field, driven through extreme
values. ``binform validate`` ends 0 or 2, never in a traceback; what it accepts, a short
``binform reference`` runs to 0, to 1 with one error line, or to 2, within a time bound.

Everything runs in this process (the command line's ``main``), so an example costs a
validation (~40 ms) and, when accepted, a reference run of 5 steps with its figures. The
examples are drawn the same on every run (derandomized); BINFORM_FUZZ=N draws N random ones
instead. benchmarks/numeric_fuzz.py runs every field x every value once (docs/reference/faults.md
has its counts)."""

from __future__ import annotations

import contextlib
import io
import os
import signal
import time
from collections.abc import Iterator
from pathlib import Path
from typing import Any

import pytest
import yaml
from hypothesis import HealthCheck, assume, example, given, settings
from hypothesis import strategies as st

from binform_sim.cli import main
from binform_sim.fuzzing import fuzzed_scenarios, numeric_leaves, replaced
from conftest import PAPER

SECONDS_PER_COMMAND = 30.0  # a hang is any command past this (a 5-step run takes ~1 s)
VALUES: list[Any] = [
    1e300,
    -1e300,
    1e-300,
    1e308,
    0,
    -1,
    float("nan"),
    float("inf"),
    float("-inf"),
    10**30,  # an integer
    10**399,  # 400 digits
    "not a number",
]
RANDOM_EXAMPLES = int(os.environ.get("BINFORM_FUZZ", "0") or 0)


def settings_for(examples: int) -> settings:
    return settings(
        max_examples=RANDOM_EXAMPLES or examples,
        derandomize=not RANDOM_EXAMPLES,
        database=None,
        deadline=None,  # bounded by SECONDS_PER_COMMAND instead
        suppress_health_check=[
            HealthCheck.function_scoped_fixture,
            HealthCheck.too_slow,
            HealthCheck.filter_too_much,
        ],
    )


BASES = fuzzed_scenarios(PAPER)
LEAVES = [(label, path) for label, doc in BASES.items() for path in numeric_leaves(doc)]


class Hang(Exception):
    pass


@contextlib.contextmanager
def bounded(seconds: float) -> Iterator[None]:
    def expire(signum: int, frame: Any) -> None:
        raise Hang(f"still running after {seconds:.0f} s")

    previous = signal.signal(signal.SIGALRM, expire)
    signal.setitimer(signal.ITIMER_REAL, seconds)
    try:
        yield
    finally:
        signal.setitimer(signal.ITIMER_REAL, 0)
        signal.signal(signal.SIGALRM, previous)


def binform(*argv: str) -> tuple[int, str]:
    """(exit code, standard error) of ``binform ARGV`` run in this process; a traceback or a
    hang fails the test."""
    err = io.StringIO()
    out = io.StringIO()
    with (
        bounded(SECONDS_PER_COMMAND),
        contextlib.redirect_stderr(err),
        contextlib.redirect_stdout(out),
    ):
        try:
            code = main(list(argv))
        except SystemExit as exc:
            code = exc.code if isinstance(exc.code, int) else 1
    return code, err.getvalue()


def error_lines(text: str) -> list[str]:
    return [line for line in text.splitlines() if line.startswith("error:")]


def validate(tmp: Path, label: str, path: tuple[Any, ...], value: Any) -> tuple[int, str, Path]:
    file = tmp / "changed.yaml"
    file.write_text(yaml.safe_dump(replaced(BASES[label], path, value), sort_keys=False))
    code, err = binform("validate", str(file))
    assert code in (0, 2), err
    if code == 2:
        assert len(error_lines(err)) == 1 and "Traceback" not in err, err
        assert all(line.startswith(("error:", "  - ")) for line in err.splitlines()), err
    return code, err, file


CASES = st.tuples(st.sampled_from(LEAVES), st.sampled_from(VALUES))


@settings_for(100)
@given(case=CASES)
@example(case=(("A", ("dimension",)), 10**399))  # OverflowError: int too large to convert
@example(case=(("A", ("time", "dt")), 1e300))  # OverflowError: float infinity to integer
@example(case=(("A", ("time", "dt")), 10**30))  # validated as "(0 steps)"
@example(case=(("A", ("time", "duration")), 1e-300))  # ran 0 steps with exit 0
@example(case=(("cubic", ("plant", "a")), 10**30))  # an unbounded RK4 sub-step count
@example(case=(("cubic", ("realtime", "command_timeout_s")), 1e300))  # died in the plant sim
@example(case=(("cubic", ("realtime", "real_time_factor")), 1e-300))  # TypeError at the timers
@example(case=(("cubic", ("sensing", "default", "event_triggered", "heartbeat")), 10**30))
def test_validate_ends_0_or_2_whatever_the_number(tmp_path_factory, case) -> None:
    (label, path), value = case
    validate(tmp_path_factory.mktemp("v"), label, path, value)


@settings_for(2)
@given(case=CASES)
@example(case=(("cubic", ("plant", "c")), 0))
@example(case=(("D", ("initial", "x", 2, 0)), -1))
def test_what_validate_accepts_runs_to_0_1_or_2(tmp_path_factory, case) -> None:
    (label, path), value = case
    tmp = tmp_path_factory.mktemp("r")
    code, _, file = validate(tmp, label, path, value)
    assume(code == 0)
    steps = (
        [] if path[0] == "time" else ["--set", f"time.duration={5 * BASES[label]['time']['dt']}"]
    )
    started = time.monotonic()
    code, err = binform("reference", str(file), "--out", str(tmp / "out"), "--quiet", *steps)
    assert code in (0, 1, 2), err
    assert "Traceback" not in err and time.monotonic() - started < SECONDS_PER_COMMAND
    if code != 0:
        assert len(error_lines(err)) == 1, err


@pytest.mark.parametrize(
    ("label", "path", "value", "words"),
    [
        ("A", ("agents",), 10**399, ("agents", "400 digits", "from 2 to 10000")),
        ("A", ("initial", "x", 0, 0), 10**399, ("initial.x", "400 digits", "limit of 1e+12")),
        ("A", ("time", "dt"), 1e300, ("time.dt", "limit of 1e+12")),
        ("A", ("time", "dt"), 10**30, ("time.dt", "limit of 1e+12")),
        ("A", ("time", "dt"), 3e9, ("time.dt", "more than a stamp holds")),
        ("A", ("time", "duration"), 1e-300, ("time.duration", "no step")),
        ("A", ("time", "duration"), 1e10, ("time.duration", "more than a stamp holds")),
        ("cubic", ("plant", "a"), 1e10, ("plant:", "RK4 sub-steps", "more than 1000")),
        ("cubic", ("plant", "per_agent", 2, "c"), 1e9, ("plant.per_agent.2:", "RK4")),
        ("cubic", ("realtime", "command_timeout_s"), 1e300, ("command_timeout_s", "limit")),
        ("cubic", ("realtime", "command_timeout_s"), 1e10, ("command_timeout_s", "stamp holds")),
        ("cubic", ("realtime", "real_time_factor"), 1e-300, ("real_time_factor", "wall time")),
        ("cubic", ("realtime", "sensor_rate_hz"), 0.01, ("sensor_rate_hz", "not one tick")),
        ("cubic", ("sensing", "seed"), 10**399, ("sensing.seed", "400 digits")),
        ("cubic", ("sensing", "default", "event_triggered", "heartbeat"), 10**30, ("heartbeat",)),
    ],
)
def test_the_issues_numbers_are_refused_naming_the_field(
    tmp_path: Path, label: str, path: tuple, value: Any, words: tuple
) -> None:
    """Issue 33, items 1-3 and 8: each of these was a traceback, a hang, a run of 0 steps
    or a run that failed after its nodes had started."""
    code, err, _ = validate(tmp_path, label, path, value)
    assert code == 2 and all(w in err for w in words), err
    assert max(len(line) for line in err.splitlines()) < 400, err  # no 400-digit echo


def test_run_refuses_them_before_anything_starts(tmp_path: Path) -> None:
    """The distributed run reads the scenario as validate does: exit 2, no output folder."""
    file = tmp_path / "cubic.yaml"
    file.write_text(yaml.safe_dump(replaced(BASES["cubic"], ("plant", "a"), 10**30)))
    code, err = binform("run", str(file), "--out", str(tmp_path / "out"))
    assert code == 2 and "plant.a" in err and not (tmp_path / "out").exists(), err


@pytest.mark.parametrize("command", ["reference", "run", "sweep"])
def test_conflicting_sets_are_one_clear_line(tmp_path: Path, command: str) -> None:
    """Issue 33, item 7: a FieldPathError traceback (reference), the same path for every
    command that takes --set."""
    code, err = binform(
        command,
        str(PAPER / "a_leader_only.yaml"),
        "--set",
        "time=5",
        "--set",
        "time.duration=1",
        "--out",
        str(tmp_path / "out"),
    )
    assert code == 2 and "Traceback" not in err, err
    assert [line for line in err.splitlines() if "conflict" in line], err
    assert "time.duration is inside time" in err and not (tmp_path / "out").exists()


@pytest.mark.parametrize("agents", ["10001", str(10**9)])
def test_generate_refuses_more_agents_than_a_scenario_holds(agents: str) -> None:
    """Issue 33, item 4: ran past 60 s (3.1 GB) before."""
    started = time.monotonic()
    code, err = binform("scenario", "generate", "--agents", agents, "--dim", "2")
    assert code == 2 and "give 2 to 10000" in err and time.monotonic() - started < 5


def test_an_empty_file_is_told_what_a_scenario_holds(tmp_path: Path) -> None:
    """Issue 33, item 12: "add a 'scenario:' section", which the format does not have."""
    for text in ("", "# only a comment\n", "[1, 2]\n"):
        (tmp_path / "e.yaml").write_text(text)
        code, err = binform("validate", str(tmp_path / "e.yaml"))
        assert code == 2 and "'scenario:'" not in err and "top-level keys" in err, err


def test_a_bad_edge_is_the_only_problem_named(tmp_path: Path) -> None:
    """Issue 33, item 12: a bad edge entry added "z_star: expected 5x2, got 6x2"."""
    edges = ("graph", "edges", 2)
    for bad in ([4, "x"], [4, 9], [4, 4]):
        code, err, _ = validate(tmp_path, "A", edges, bad)
        assert code == 2 and "graph.edges[3]" in err and "z_star" not in err, err
