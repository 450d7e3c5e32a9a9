"""What each process of a run runs before exec (binform_sim.run.node_process.before_exec):
its scheduling policy and niceness by its role and the run's mode, seen from a real child."""

from __future__ import annotations

import os
import subprocess
import sys

import pytest

from binform_sim.run.node_process import REALTIME_NICENESS, RECORDER_NICENESS, before_exec
from binform_sim.run.plan import RECORDER

PROMPT = REALTIME_NICENESS if os.geteuid() == 0 else 0  # without the permission: normal


@pytest.mark.parametrize(
    ("mode", "nodes", "policy", "niceness"),
    [
        ("lockstep", ["agent_1"], os.SCHED_BATCH, 0),
        ("lockstep", ["agent_1", "plant_sim", RECORDER], os.SCHED_BATCH, 0),  # a container
        ("lockstep", [RECORDER], os.SCHED_BATCH, RECORDER_NICENESS),
        ("realtime", ["agent_1", "plant_sim"], os.SCHED_OTHER, PROMPT),
        ("realtime", ["agent_1", RECORDER], os.SCHED_OTHER, 0),
        ("realtime", [RECORDER], os.SCHED_OTHER, RECORDER_NICENESS),
    ],
)
def test_a_process_runs_with_the_policy_and_niceness_of_its_role(
    mode: str, nodes: list[str], policy: int, niceness: int
) -> None:
    seen = subprocess.run(
        [sys.executable, "-c", "import os; print(os.sched_getscheduler(0), os.nice(0))"],
        preexec_fn=before_exec(nodes, mode),
        capture_output=True,
        text=True,
        check=True,
    ).stdout.split()
    assert [int(seen[0]), int(seen[1])] == [policy, os.nice(0) + niceness]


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
