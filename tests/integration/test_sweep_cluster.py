"""``binform sweep --scheduler``: a `dask scheduler` and two `dask worker` processes started
here on 127.0.0.1, as a user starts them on a cluster. Both engines give the rows of a local
sweep; a worker killed while it runs a distributed point (its `binform run` with it) leaves a
complete table, the point run again on the other worker; nothing is left running."""

from __future__ import annotations

import csv
import os
import signal
import socket
import subprocess
import sys
import time
from collections.abc import Iterator
from pathlib import Path

import pytest

from conftest import PAPER
from support import binform, processes_of

pytestmark = pytest.mark.integration

DASK = [sys.executable, "-m", "distributed.cli.dask_scheduler"]
WORKER = [sys.executable, "-m", "distributed.cli.dask_worker"]
RESULTS = ["status", "band", "band_rms", "settling_time", "steps", "messages_per_edge_per_s"]
SCENARIO = str(PAPER / "a_leader_only.yaml")


def free_port() -> int:
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return int(s.getsockname()[1])


def rows(out: Path) -> list[dict[str, str]]:
    with open(out / "sweep.csv") as f:
        return list(csv.DictReader(f))


def results(table: list[dict[str, str]]) -> list[list[str]]:
    return [[row["point"], *(row[key] for key in RESULTS)] for row in table]


def wait_for_workers(address: str, count: int) -> None:
    from distributed import Client

    with Client(address, timeout=30) as client:
        client.wait_for_workers(count, timeout=60)


@pytest.fixture(scope="module")
def cluster(
    tmp_path_factory: pytest.TempPathFactory,
) -> Iterator[tuple[str, list[subprocess.Popen]]]:
    """The scheduler (a task whose worker died runs once more, as the README tells cluster
    users to set) and two one-thread workers without a nanny (a killed one stays dead)."""
    logs = tmp_path_factory.mktemp("dask")
    port = free_port()
    address = f"tcp://127.0.0.1:{port}"
    env = {**os.environ, "DASK_DISTRIBUTED__SCHEDULER__ALLOWED_FAILURES": "1"}
    commands = {"scheduler": [*DASK, "--host", "127.0.0.1", "--port", str(port), "--no-dashboard"]}
    for name in ("w1", "w2"):
        commands[name] = [*WORKER, address, "--nthreads", "1", "--no-nanny", "--name", name,
                          "--no-dashboard", "--host", "127.0.0.1"]  # fmt: skip
    started: list[subprocess.Popen] = []
    try:
        for name, command in commands.items():
            with open(logs / f"{name}.log", "w") as log:
                started.append(
                    subprocess.Popen(command, stdout=log, stderr=subprocess.STDOUT, env=env)
                )
        wait_for_workers(address, 2)
        yield address, started
    finally:
        for process in reversed(started):
            process.terminate()
        for process in started:
            try:
                process.wait(20)
            except subprocess.TimeoutExpired:
                process.kill()
                process.wait()


def test_a_reference_sweep_on_the_cluster_equals_the_local_sweep(cluster, tmp_path):
    address, _ = cluster
    grid = ["--set", "time.dt=0.016,0.008,0.004,0.003", "--set", "time.duration=8"]
    remote = binform("sweep", SCENARIO, *grid, "--out", str(tmp_path / "remote"),
                     "--scheduler", address)  # fmt: skip
    binform("sweep", SCENARIO, *grid, "--out", str(tmp_path / "local"))
    assert f"on the Dask cluster at {address} (2 worker threads)" in remote.stderr
    got, want = rows(tmp_path / "remote"), rows(tmp_path / "local")
    assert results(got) == results(want)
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
        started[2].send_signal(signal.SIGKILL)  # worker 2
        started[2].wait()
        stdout, stderr = sweep.communicate(timeout=180)
    finally:
        if sweep.poll() is None:
            sweep.kill()
    assert sweep.returncode == 0, stderr
    reference = binform("sweep", SCENARIO, *grid, "--out", str(tmp_path / "ref"))
    assert reference.returncode == 0
    got = rows(out)
    assert [r["status"] for r in got] == ["ok", "ok"], got
    assert results(got) == results(rows(tmp_path / "ref"))
    assert all((out / r["run_dir"] / "bag" / "metadata.yaml").is_file() for r in got)
    assert len([x for x in stdout.splitlines() if x.startswith("[")]) == 2
    assert processes_of(out) == []  # no binform run of either point outlives the sweep
