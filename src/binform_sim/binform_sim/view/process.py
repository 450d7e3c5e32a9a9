"""The view as a child process, for whoever serves it next to a run or a replay.

:class:`ViewProcess` writes the view's parameters file, starts ``python -m
binform_sim.view.node`` in a process group of its own (a terminal's Ctrl-C reaches only
the parent, which stops it; in the parent's session, so that the two weigh one program)
with PR_SET_PDEATHSIG (it never outlives its parent), waits until its server listens,
copies its output to a log, and stops it with SIGINT (then SIGTERM, SIGKILL)."""

from __future__ import annotations

import contextlib
import ctypes
import os
import signal
import subprocess
import threading
import time
from pathlib import Path
from typing import IO

import yaml

from binform_common import topics
from binform_common.parameters import Flat, parameters_file
from binform_common.reports import PREFIX
from binform_sim.view.config import NODE_NAME, READY_LINE, view_command

READY_TIMEOUT_S = 30.0
STOP_GRACE_S = 5.0
PR_SET_PDEATHSIG = 1


class ViewError(RuntimeError):
    """The view did not start serving; the message says why (its output's end)."""


def _die_with_parent() -> None:
    ctypes.CDLL("libc.so.6", use_errno=True).prctl(PR_SET_PDEATHSIG, signal.SIGTERM)


class ViewProcess:
    """One view node, started by :meth:`start` and ended by :meth:`stop`."""

    def __init__(self, params: Flat, params_file: Path, log: Path | IO[str] | None) -> None:
        self.params_file = params_file
        params_file.parent.mkdir(parents=True, exist_ok=True)
        namespace = str(params.get("namespace", topics.ROOT))
        named = parameters_file(topics.parameters_key(namespace, NODE_NAME), params)
        params_file.write_text(yaml.safe_dump(named, sort_keys=False))
        self.command = view_command(params_file, namespace)
        self.log = log
        self.process: subprocess.Popen[str] | None = None
        self.url = ""
        self.lines: list[str] = []
        self.ready = threading.Event()

    def launch(self, env: dict[str, str]) -> None:
        """Start the view without waiting for it (:attr:`url` is set once it listens)."""
        self.process = subprocess.Popen(
            self.command,
            env=env,
            stdout=subprocess.PIPE,
            stderr=subprocess.STDOUT,
            text=True,
            process_group=0,
            preexec_fn=_die_with_parent,
        )
        threading.Thread(target=self._follow, args=(self.ready,), daemon=True).start()

    def start(self, env: dict[str, str], timeout: float = READY_TIMEOUT_S) -> str:
        """Start the view and return its ws:// URL once it listens; ViewError otherwise."""
        self.launch(env)
        assert self.process is not None
        deadline = time.monotonic() + timeout
        while not self.ready.wait(0.05):
            if self.process.poll() is not None or time.monotonic() > deadline:
                self.stop()
                tail = "\n".join(self.lines[-10:])
                raise ViewError(f"the view did not start serving ({self.command[2]}):\n{tail}")
        return self.url

    def _follow(self, ready: threading.Event) -> None:
        assert self.process is not None and self.process.stdout is not None
        log = self.log
        with contextlib.ExitStack() as stack:
            out: IO[str] | None = None
            if isinstance(log, Path):
                out = stack.enter_context(open(log, "w"))
            elif log is not None:
                out = log
            for line in self.process.stdout:
                self.lines = (self.lines + [line.rstrip()])[-30:]
                if out is not None and (isinstance(log, Path) or not line.startswith(PREFIX)):
                    out.write(line)  # a terminal gets no bookkeeping lines, a log file all
                    out.flush()
                if not ready.is_set() and line.startswith(READY_LINE):
                    self.url = "ws://" + line.strip().removeprefix(READY_LINE)
                    ready.set()

    def release(self) -> bool:
        """Tell a ``wait_for_start`` view that the run has started (SIGUSR1), once it
        listens (its handler is installed by then); False while it cannot be told yet."""
        if self.process is None or not self.ready.is_set() or self.process.poll() is not None:
            return False
        with contextlib.suppress(ProcessLookupError):
            os.kill(self.process.pid, signal.SIGUSR1)
        return True

    def stop(self) -> int | None:
        """SIGINT, then SIGTERM, then SIGKILL; the exit code (None if never started)."""
        process = self.process
        if process is None:
            return None
        for sig, wait in (
            (signal.SIGINT, STOP_GRACE_S),
            (signal.SIGTERM, 2.0),
            (signal.SIGKILL, 2.0),
        ):
            if process.poll() is not None:
                break
            with contextlib.suppress(ProcessLookupError):
                os.killpg(process.pid, sig)
            with contextlib.suppress(subprocess.TimeoutExpired):
                process.wait(wait)
        return process.returncode
