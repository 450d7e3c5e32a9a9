"""What each process of a run runs before exec (binform_sim.run.node_process.before_exec):
its scheduling policy and niceness by its role and the run's mode, seen from a real child."""

from __future__ import annotations

import os
import subprocess
import sys
from pathlib import Path

import pytest

from binform_sim.run.node_process import REALTIME_NICENESS, RECORDER_NICENESS, before_exec
from binform_sim.run.plan import RECORDER

REPORT = [sys.executable, "-c", "import os; print(os.sched_getscheduler(0), os.nice(0))"]


def may_lower_niceness() -> bool:
    """Whether a child of this process may lower its niceness by REALTIME_NICENESS (root,
    CAP_SYS_NICE or an RLIMIT_NICE that allows it): where it may not, a prompt process runs
    at the normal one."""
    probe = f"import os\ntry:\n    os.nice({REALTIME_NICENESS})\nexcept OSError:\n    print(0)"
    result = subprocess.run([sys.executable, "-c", probe], capture_output=True, text=True)
    return result.stdout.strip() != "0"


@pytest.mark.parametrize(
    ("mode", "nodes", "policy", "asked"),
    [
        ("lockstep", ["agent_1"], os.SCHED_BATCH, []),
        ("lockstep", ["agent_1", "plant_sim", RECORDER], os.SCHED_BATCH, []),  # a container
        ("lockstep", [RECORDER], os.SCHED_BATCH, [RECORDER_NICENESS]),
        ("realtime", ["agent_1", "plant_sim"], os.SCHED_OTHER, [REALTIME_NICENESS]),
        ("realtime", ["agent_1", RECORDER], os.SCHED_OTHER, []),
        ("realtime", [RECORDER], os.SCHED_OTHER, [RECORDER_NICENESS]),
    ],
)
def test_a_process_runs_with_the_policy_and_niceness_of_its_role(
    mode: str, nodes: list[str], policy: int, asked: list[int], tmp_path: Path, monkeypatch
) -> None:
    """The child asks for its role's niceness (recorded by os.nice in the child, whether the
    machine grants it or not) and runs with what it was granted: a lower niceness only where
    a process may lower it."""
    calls = tmp_path / "nice_calls"
    real_nice = os.nice

    def recording_nice(increment: int) -> int:  # runs in the forked child, before exec
        with calls.open("a") as f:
            f.write(f"{increment}\n")
        return real_nice(increment)

    monkeypatch.setattr(os, "nice", recording_nice)
    seen = subprocess.run(
        REPORT, preexec_fn=before_exec(nodes, mode), capture_output=True, text=True, check=True
    ).stdout.split()
    monkeypatch.undo()
    requested = [int(v) for v in calls.read_text().split()] if calls.exists() else []
    assert requested == asked
    granted = sum(a for a in asked if a > 0 or may_lower_niceness())
    assert [int(seen[0]), int(seen[1])] == [policy, os.nice(0) + granted]


@pytest.mark.parametrize("guarded", [True, False])
def test_a_loop_process_starts_with_the_stop_signals_blocked(guarded: bool) -> None:
    """A binform process of the loop starts with SIGINT and SIGTERM blocked (its host
    unblocks them once its handlers are in place), so that a stop during its start-up waits
    instead of killing it mid-import; any other process (an added node, a --prefix program)
    starts as the launcher would start it without."""
    blocked = subprocess.run(
        [sys.executable, "-c", "import signal; print(sorted(signal.pthread_sigmask(0, [])))"],
        preexec_fn=before_exec(["agent_1"], "lockstep", guarded),
        capture_output=True,
        text=True,
        check=True,
    ).stdout.strip()
    assert blocked == ("[<Signals.SIGINT: 2>, <Signals.SIGTERM: 15>]" if guarded else "[]")
