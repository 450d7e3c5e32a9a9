"""Helpers for the integration tests: the binform command line and shortened paper runs."""

from __future__ import annotations

import os
import subprocess
import sys
import threading
import time
from pathlib import Path
from typing import Any

from conftest import PAPER


def binform(
    *args: str, check: bool = True, timeout: float = 600, **kwargs
) -> subprocess.CompletedProcess:
    """Run the binform command line in a child process (inherits the test's environment)."""
    result = subprocess.run(
        [sys.executable, "-m", "binform_sim.cli", *args],
        capture_output=True,
        text=True,
        timeout=timeout,
        env=dict(os.environ),
        **kwargs,
    )
    if check and result.returncode != 0:
        raise AssertionError(
            f"binform {' '.join(args)} exited {result.returncode}:\n"
            f"{result.stdout}\n{result.stderr}"
        )
    return result


def shortened(name: str, tmp_path: Path, duration: float) -> Path:
    """config/paper/<name>.yaml with time.duration replaced."""
    import yaml

    doc = yaml.safe_load((PAPER / f"{name}.yaml").read_text())
    doc["time"]["duration"] = duration
    path = tmp_path / f"{name}_{duration:g}s.yaml"
    path.write_text(yaml.safe_dump(doc, sort_keys=False))
    return path


def wait_until_stepping(out: Path, run: subprocess.Popen, timeout: float = 90) -> None:
    """Until the plant sim of the run ``run`` writing ``out`` logs its first progress line
    (the lockstep loop is running); fails if the run exits or takes longer."""
    log = out / "logs" / "plant_sim.log"
    deadline = time.monotonic() + timeout
    while time.monotonic() < deadline:
        assert run.poll() is None, f"the run exited early ({run.returncode})"
        if log.is_file() and "progress" in log.read_text():
            return
        time.sleep(0.2)
    raise AssertionError(f"the run did not start stepping within {timeout:g} s")


def bag_messages(bag: Path) -> dict[str, list[tuple[int, bytes]]]:
    """Every (log time, bytes) per topic, read with rosbags' reader."""
    from rosbags.rosbag2 import Reader

    out: dict[str, list[tuple[int, bytes]]] = {}
    with Reader(bag) as reader:
        for connection, stamp, data in reader.messages():
            out.setdefault(connection.topic, []).append((stamp, bytes(data)))
    return out


def processes_of(out: Path) -> list[str]:
    """Command lines of live processes that mention ``out`` (a run's launcher and nodes)."""
    found = []
    for pid in filter(str.isdigit, os.listdir("/proc")):
        try:
            cmdline = Path(f"/proc/{pid}/cmdline").read_bytes().replace(b"\0", b" ").decode()
        except OSError:
            continue
        if str(out) in cmdline:
            found.append(cmdline)
    return found


def shm_files() -> set[str]:
    """Fast DDS's per-participant shared-memory segments. The ``port`` mailboxes are left
    out: participants of every process share them and Fast DDS reclaims them itself."""
    return {
        f for f in os.listdir("/dev/shm") if ("fastrtps" in f or "fastdds" in f) and "port" not in f
    }


def pid_of(out: Path, node: str) -> int:
    """The process id of ``node`` of the run in ``out``."""
    for pid in filter(str.isdigit, os.listdir("/proc")):
        try:
            argv = Path(f"/proc/{pid}/cmdline").read_bytes().split(b"\0")
        except OSError:
            continue
        if str(out).encode() in b" ".join(argv) and f"__node:={node}".encode() in argv:
            return int(pid)
    raise AssertionError(f"no process of {node} for {out}")


def bag_counts(bag: Path) -> dict[str, int]:
    """Messages per topic of a closed bag."""
    from rosbags.rosbag2 import Reader

    with Reader(bag) as reader:
        return {c.topic: c.msgcount for c in reader.connections}


class SpinningNode:
    """An ordinary rclpy node of the test (not project code) on the test's ROS domain, in a
    context of its own, spun in a background thread once :meth:`start` is called."""

    def __init__(self, name: str) -> None:
        import rclpy
        from rclpy.context import Context
        from rclpy.node import Node

        self.context = Context()
        rclpy.init(context=self.context, domain_id=int(os.environ["ROS_DOMAIN_ID"]))
        self.node = Node(
            name, context=self.context, enable_rosout=False, start_parameter_services=False
        )

    def start(self) -> None:
        from rclpy.executors import SingleThreadedExecutor

        self.executor = SingleThreadedExecutor(context=self.context)
        self.executor.add_node(self.node)
        self._stop = False
        self.thread = threading.Thread(target=self._spin, daemon=True)
        self.thread.start()

    def _spin(self) -> None:
        while not self._stop:
            self.executor.spin_once(timeout_sec=0.05)

    def close(self) -> None:
        self._stop = True
        self.thread.join(timeout=5)
        self.executor.shutdown(timeout_sec=0)
        self.node.destroy_node()
        self.context.try_shutdown()


def background_run(
    scenario: Path,
    out: Path,
    domain: int,
    *options: str,
    stdout: Any = subprocess.PIPE,
    stderr: Any = subprocess.PIPE,
) -> subprocess.Popen:
    """``binform run`` of ``scenario`` into ``out`` on ``domain``, not waited for."""
    command = [
        sys.executable,
        "-m",
        "binform_sim.cli",
        "run",
        str(scenario),
        "--out",
        str(out),
        "--domain-id",
        str(domain),
        "--quiet",
        *options,
    ]
    return subprocess.Popen(command, stdout=stdout, stderr=stderr, text=True, env=dict(os.environ))
