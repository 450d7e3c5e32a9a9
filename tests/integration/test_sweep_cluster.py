"""``binform sweep --scheduler``: a `dask scheduler` and two `dask worker` processes started
here on 127.0.0.1, as a user starts them on a cluster. Both engines give the rows of a local
sweep; a worker killed while it runs a distributed point (its `binform run` with it) leaves a
complete table, the point run again on the other worker; a point whose worker dies twice is
a failed row naming the last one; nothing is left running."""

from __future__ import annotations

import contextlib
import os
import signal
import socket
import subprocess
import sys
import time
from collections.abc import Iterator
from pathlib import Path

import pytest

import support
from support import PAPER, binform, processes_of, sweep_results, sweep_rows

pytestmark = pytest.mark.integration

SCENARIO = str(PAPER / "a_leader_only.yaml")


@contextlib.contextmanager
def dask_cluster(logs: Path) -> Iterator[tuple[str, dict[str, subprocess.Popen[bytes]]]]:
    """A `dask scheduler` (a task whose worker died runs once more, as the docs tell cluster
    users to set) and two one-thread `dask worker`s, w1 and w2, without a nanny (a killed
    one stays dead); all stopped at the end."""
    env = {**os.environ, "DASK_DISTRIBUTED__SCHEDULER__ALLOWED_FAILURES": "1"}
    with support.dask_cluster(logs, ("w1", "w2"), nanny=False, env=env) as started:
        yield started


@pytest.fixture(scope="module")
def cluster(
    tmp_path_factory: pytest.TempPathFactory,
) -> Iterator[tuple[str, dict[str, subprocess.Popen]]]:
    with dask_cluster(tmp_path_factory.mktemp("dask")) as started:
        yield started


def running_on(address: str) -> str | None:
    """The name of the worker a task runs on (None while none does)."""
    from distributed import Client

    with Client(address, timeout=30) as client:
        names = {a: w["name"] for a, w in client.scheduler_info()["workers"].items()}
        busy = [names[a] for a, keys in client.processing().items() if keys and a in names]
    return busy[0] if busy else None


def test_a_reference_sweep_on_the_cluster_equals_the_local_sweep(cluster, tmp_path):
    address, _ = cluster
    grid = ["--set", "time.dt=0.016,0.008,0.004,0.003", "--set", "time.duration=8"]
    remote = binform("sweep", SCENARIO, *grid, "--out", str(tmp_path / "remote"),
                     "--scheduler", address)  # fmt: skip
    binform("sweep", SCENARIO, *grid, "--out", str(tmp_path / "local"))
    assert f"on the Dask cluster at {address} (2 worker threads)" in remote.stderr
    got, want = sweep_rows(tmp_path / "remote"), sweep_rows(tmp_path / "local")
    assert sweep_results(got) == sweep_results(want)
    assert [r["status"] for r in got] == ["ok", "ok", "ok", "failed"]  # 8 s is no 3 ms steps
    assert {r["host"] for r in got} == {socket.gethostname()}
    assert all((tmp_path / "remote" / r["run_dir"] / "metrics.json").is_file() for r in got[:3])


def test_a_worker_killed_during_a_distributed_sweep_leaves_a_complete_table(cluster, tmp_path):
    """Each worker runs one point's `binform run`; worker 2 is SIGKILLed: its run gets
    SIGTERM (it dies with the worker's thread) and the scheduler gives the point to worker
    1, which runs it after its own. Both rows equal the reference engine's."""
    address, started = cluster
    grid = ["--set", "time.dt=0.01,0.005", "--set", "time.duration=1"]
    out = tmp_path / "dist"
    sweep = subprocess.Popen(
        [sys.executable, "-m", "binform_sim.cli", "sweep", SCENARIO, *grid, "--engine",
         "distributed", "--placement", "single", "--out", str(out), "--scheduler", address],
        stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True,
    )  # fmt: skip
    try:
        deadline = time.monotonic() + 60
        while sum(" run " in c for c in processes_of(out)) < 2 and sweep.poll() is None:
            assert time.monotonic() < deadline, "the two points never ran at once"
            time.sleep(0.05)
        started["w2"].send_signal(signal.SIGKILL)
        started["w2"].wait()
        stdout, stderr = sweep.communicate(timeout=180)
    finally:
        if sweep.poll() is None:
            sweep.kill()
    assert sweep.returncode == 0, stderr
    reference = binform("sweep", SCENARIO, *grid, "--out", str(tmp_path / "ref"))
    assert reference.returncode == 0
    got = sweep_rows(out)
    assert [r["status"] for r in got] == ["ok", "ok"], got
    assert sweep_results(got) == sweep_results(sweep_rows(tmp_path / "ref"))
    assert all((out / r["run_dir"] / "bag" / "metadata.yaml").is_file() for r in got)
    assert len([x for x in stdout.splitlines() if x.startswith("[")]) == 2
    assert processes_of(out) == []  # no binform run of either point outlives the sweep


def test_a_point_whose_worker_dies_twice_is_a_failed_row_naming_the_last_worker(tmp_path):
    """A long reference point: its worker SIGKILLed, then the worker the scheduler gave it
    to: the point is a failed row naming that worker (it was retried once), the sweep ends
    by itself (exit 1: no point ran), nothing of it left running."""
    with dask_cluster(tmp_path) as (address, started):
        out = tmp_path / "twice"
        grid = ["--set", "time.dt=0.0001", "--set", "time.duration=30"]  # 300,000 steps
        sweep = subprocess.Popen(
            [sys.executable, "-m", "binform_sim.cli", "sweep", SCENARIO, *grid, "--out",
             str(out), "--scheduler", address],
            stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True,
        )  # fmt: skip
        try:
            killed = []
            deadline = time.monotonic() + 60
            while len(killed) < 2:
                assert time.monotonic() < deadline, f"the point never ran again ({killed})"
                name = running_on(address)
                if name is not None and name not in killed:
                    started[name].send_signal(signal.SIGKILL)
                    started[name].wait()
                    killed.append(name)
                time.sleep(0.1)
            _, stderr = sweep.communicate(timeout=60)
        finally:
            if sweep.poll() is None:
                sweep.kill()
        assert sweep.returncode == 1, stderr
        (row,) = sweep_rows(out)
        assert row["status"] == "failed"
        assert row["error"].startswith("its worker died while running it, on 2 workers")
        assert "(the last: tcp://127.0.0.1:" in row["error"]
        assert processes_of(out) == []
