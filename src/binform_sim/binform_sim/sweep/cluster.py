"""The Dask cluster a sweep runs its points on: a local one sized to the machine, or an
existing scheduler (``--scheduler tcp://HOST:PORT``) with workers on other hosts.

A local cluster's workers are processes of their own (one thread each: a point is CPU-bound
Python). They are started with SIGINT ignored, so that a terminal's Ctrl-C, which reaches
the whole foreground process group, reaches only the sweep: the sweep then stops its points
itself (:mod:`.schedule`) and closes the cluster. Each task that dies with its worker is
given to another worker once (the scheduler's ``allowed-failures``), then ends as a failed
row; a scheduler started by hand decides this for its own cluster (docs: tutorials/sweep.md).
"""

from __future__ import annotations

import contextlib
import importlib.util
import logging
import signal
import socket
from collections.abc import Iterator
from dataclasses import dataclass
from typing import Any

import dask
from distributed import Client, LocalCluster

ALLOWED_FAILURES = 1  # a task whose worker died runs once more elsewhere, then fails
CONNECT_TIMEOUT_S = 10.0


class ClusterError(RuntimeError):
    """The cluster cannot be had; the message names the address and the fix."""


@dataclass
class Cluster:
    """A connected client, the local cluster it started (None for ``--scheduler``), the
    dashboard's address (None when none is served) and the worker threads there are."""

    client: Client
    local: LocalCluster | None
    dashboard: str | None
    threads: int

    def close(self) -> None:
        """The client, then a local cluster's workers; a Ctrl-C now (the results are
        written) would only leave a traceback, so it is ignored meanwhile."""
        with _sigint_ignored():
            with contextlib.suppress(Exception):  # closing a cluster that already went
                self.client.close()
            if self.local is not None:
                with contextlib.suppress(Exception):
                    self.local.close()


@contextlib.contextmanager
def _sigint_ignored() -> Iterator[None]:
    """SIGINT ignored while the workers are spawned: they inherit it (and so their Python
    installs no KeyboardInterrupt handler); the sweep's own handler is put back."""
    previous = signal.signal(signal.SIGINT, signal.SIG_IGN)
    try:
        yield
    finally:
        signal.signal(signal.SIGINT, previous)


def _quiet() -> None:
    """Dask's own warnings (a worker killed at close, a lost connection) are not the
    sweep's news; its errors still show."""
    for name in ("distributed", "tornado"):
        logging.getLogger(name).setLevel(logging.ERROR)


def dashboard_served() -> bool:
    """Dask serves its dashboard only with bokeh installed."""
    return importlib.util.find_spec("bokeh") is not None


def probe(scheduler: str) -> None:
    """A ``tcp://HOST:PORT`` scheduler that refuses the connection is said at once (Dask's
    client would retry until its timeout). Other protocols are left to the client."""
    protocol, _, where = scheduler.rpartition("://")
    host, _, port = where.rpartition(":")
    if protocol not in ("", "tcp") or not port.isdigit():
        return
    try:
        socket.create_connection(
            (host.strip("[]") or "127.0.0.1", int(port)), CONNECT_TIMEOUT_S
        ).close()
    except OSError as exc:
        raise ClusterError(
            f"--scheduler {scheduler}: cannot connect ({exc.strerror or exc}); start a "
            "scheduler with `dask scheduler` and workers with `dask worker ADDRESS`, or "
            "leave out --scheduler for a local cluster"
        ) from exc


def connect(scheduler: str | None, workers: int) -> Cluster:
    """A local cluster of ``workers`` one-thread worker processes (dashboard on 127.0.0.1,
    a free port), or a client of the scheduler at ``scheduler``. ClusterError if the
    scheduler does not answer within CONNECT_TIMEOUT_S or the local cluster cannot start."""
    _quiet()
    settings: dict[str, Any] = {
        "distributed.scheduler.allowed-failures": ALLOWED_FAILURES,
        # A worker's own threads wake often (its profiler every 10 ms, its event-loop tick
        # every 20 ms, its system monitor every 0.5 s) and take the GIL from the point it
        # runs: a reference point took a median 15 % more CPU in a worker than in a process
        # alone, 5 % with these (5 pairs; docs: tutorials/sweep.md).
        "distributed.worker.profile.enabled": False,
        "distributed.admin.tick.interval": "1s",
        "distributed.admin.system-monitor.interval": "5s",
        "distributed.comm.timeouts.connect": f"{CONNECT_TIMEOUT_S:g}s",
    }
    if scheduler is not None:
        probe(scheduler)
        try:
            with dask.config.set(settings):
                client = Client(scheduler, timeout=CONNECT_TIMEOUT_S)
        except (OSError, TimeoutError, ValueError) as exc:
            raise ClusterError(
                f"--scheduler {scheduler}: no Dask scheduler answered within "
                f"{CONNECT_TIMEOUT_S:g} s ({type(exc).__name__}: {exc}); start one with "
                "`dask scheduler` and workers with `dask worker ADDRESS`, or leave out "
                "--scheduler for a local cluster"
            ) from exc
        threads = sum(client.nthreads().values())
        served = "dashboard" in client.scheduler_info().get("services", {})
        return Cluster(client, None, client.dashboard_link if served else None, threads)
    dashboard = "127.0.0.1:0" if dashboard_served() else None
    try:
        with dask.config.set(settings), _sigint_ignored():
            local = LocalCluster(
                n_workers=workers,
                threads_per_worker=1,
                processes=True,
                host="127.0.0.1",
                dashboard_address=dashboard,
                memory_limit=0,  # a point's memory is the machine's, as a run's (no restarts)
                silence_logs=logging.ERROR,
            )
            client = Client(local)
    except (OSError, TimeoutError, RuntimeError) as exc:
        raise ClusterError(
            f"cannot start a local Dask cluster of {workers} workers: {exc}"
        ) from exc
    link = client.dashboard_link if dashboard is not None else None
    return Cluster(client, local, link, workers)
