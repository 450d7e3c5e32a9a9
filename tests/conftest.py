"""Fixtures and hooks only: the paper's scenarios, a private ROS domain per test, paper run D
recorded once, and how the suite spreads over xdist workers. The helpers the tests import
are in support.py (and binform_sim.testing, which the benchmarks share).
"""

from __future__ import annotations

import contextlib
import os
import signal
from collections.abc import Iterator
from pathlib import Path

import pytest

from binform_sim.run.domains import claimed_domain

# The fixtures' helpers; the other names are here for tests that still import them from
# conftest (import them from support).
from support import (  # noqa: F401
    PAPER,
    PAPER_RUNS,
    ROOT,
    SWEEP_RESULTS,
    RecordedRun,
    record_run,
    shortened,
    stat_fields,
    sweep_results,
    sweep_rows,
)

MAX_WORKERS = 8  # each integration test starts a run of several processes


def pytest_xdist_auto_num_workers(config: pytest.Config) -> int:
    """``-n auto`` (pytest.ini): a worker per core this process may use, and one more where
    integration tests run (at most MAX_WORKERS; PYTEST_XDIST_AUTO_NUM_WORKERS overrides).
    These have wall-bound tests (realtime runs at r = 0.5, paced runs, bag play at its rate,
    pauses) that leave a core idle; a third worker on 2 cores took the suite from 257 to
    225 s (2026-12-18). The unit tests never wait, so there a third worker only adds its
    collection (about 2.5 CPU-s) and contention: tests/unit took 38-41 s with two workers
    against 42-47 s with three (2026-12-22)."""
    if (given := os.environ.get("PYTEST_XDIST_AUTO_NUM_WORKERS")) is not None:
        return int(given)
    extra = 0 if only_unit_tests(config) else 1
    return min(len(os.sched_getaffinity(0)) + extra, MAX_WORKERS)


def only_unit_tests(config: pytest.Config) -> bool:
    """Whether every path this run collects from (its arguments, else testpaths) lies in
    tests/unit."""
    given = [arg.split("::")[0] for arg in config.args] or config.getini("testpaths")
    paths = [(config.invocation_params.dir / path).resolve() for path in given]
    return all(path.is_relative_to(ROOT / "tests" / "unit") for path in paths)


def pytest_configure(config: pytest.Config) -> None:
    """An xdist worker runs in a session of its own: where the kernel schedules by session
    (autogroup), each worker then gets a session's share of the CPU, not the two of them
    one between them, beside other work on the machine (a looping ``binform run`` takes
    one). The controller passes Ctrl-C on to them (pytest_keyboard_interrupt)."""
    if os.environ.get("PYTEST_XDIST_WORKER") and os.getsid(0) != os.getpid():
        with contextlib.suppress(PermissionError):  # a process group leader cannot
            os.setsid()


def pytest_keyboard_interrupt() -> None:
    """Ctrl-C of the suite reaches the workers, which no longer share the terminal's
    process group: each stops its test as it would on a Ctrl-C of its own."""
    for pid in worker_sessions():
        with contextlib.suppress(ProcessLookupError):
            os.killpg(pid, signal.SIGINT)


def worker_sessions() -> list[int]:
    """This process's children that lead a session of their own (the xdist workers)."""
    found = []
    for entry in Path("/proc").iterdir():
        if not entry.name.isdigit():
            continue
        try:
            fields = stat_fields(int(entry.name))
        except OSError:
            continue
        pid, parent, session = int(entry.name), int(fields[1]), int(fields[3])
        if parent == os.getpid() and session == pid:
            found.append(pid)
    return found


@pytest.hookimpl(tryfirst=True)
def pytest_collection_modifyitems(items: list[pytest.Item]) -> None:
    """For pytest-xdist's ``--dist loadgroup`` (pytest.ini): the tests of one module run on
    one worker, one after another, so that a module's fixtures (a shared run) are made once;
    modules that share a session fixture name one ``xdist_group`` (e.g. paper_run_d)."""
    for item in items:
        if item.get_closest_marker("xdist_group") is None:
            item.add_marker(pytest.mark.xdist_group(item.nodeid.split("::")[0]))


@pytest.fixture(scope="session")
def paper_dir() -> Path:
    return PAPER


@pytest.fixture()
def ros_domain(monkeypatch: pytest.MonkeyPatch) -> Iterator[int]:
    """A ROS_DOMAIN_ID no other binform run holds, set (with localhost-only discovery and
    the UDP transport the runs use) in this process's environment."""
    with claimed_domain() as domain:
        monkeypatch.setenv("ROS_DOMAIN_ID", str(domain))
        monkeypatch.setenv("ROS_AUTOMATIC_DISCOVERY_RANGE", "LOCALHOST")
        monkeypatch.setenv("FASTDDS_BUILTIN_TRANSPORTS", "UDPv4")
        monkeypatch.setenv("RMW_IMPLEMENTATION", "rmw_fastrtps_cpp")
        yield domain


@pytest.fixture(scope="session")
def paper_run_d(tmp_path_factory: pytest.TempPathFactory) -> RecordedRun:
    """Paper run D (Sec. 5: the observer; every kind of topic) for 0.5 s, one process per
    node, recorded (zstd chunks, the default) and analysed: the one run that the equality,
    bag-reader and compression tests all read (tests never change it)."""
    tmp = tmp_path_factory.mktemp("paper_run_d")
    return record_run(shortened("d_sec5_observer", tmp, 0.5), tmp / "run")
