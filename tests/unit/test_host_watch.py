"""What a host's loop watches (binform_common.ros.watch): a wait that makes no progress is a
stall once, logged and reported with the topics waited for, a rescue is due every
RESCUE_AFTER_S, and a wait of ``timeout`` s ends in PeerTimeout naming what it waited for;
progress ends the stall with its duration."""

from __future__ import annotations

import json

import pytest

pytest.importorskip("rclpy")  # the ROS side's module: not in the ROS-free venv of tests/unit

from binform_common.ros.errors import PeerTimeout
from binform_common.ros.watch import RESCUE_AFTER_S, Progress


class Log:
    def __init__(self) -> None:
        self.lines: list[str] = []

    def warning(self, text: str) -> None:
        self.lines.append(text)


def test_a_wait_without_progress_is_one_stall_then_a_timeout(
    capsys: pytest.CaptureFixture[str],
) -> None:
    state, log = {"k": 0}, Log()
    watched = Progress(
        lambda: state["k"],
        5.0,
        lambda: "step 3: /agent_2/cmd_vel",
        lambda: True,
        lambda: ["/agent_2/cmd_vel"],
        log,
    )
    start = watched._changed
    assert not watched.look(start + 0.5 * RESCUE_AFTER_S)  # not yet a stall
    assert watched.look(start + 1.5 * RESCUE_AFTER_S) and watched.stalled  # a rescue is due
    assert not watched.look(start + 2.0 * RESCUE_AFTER_S)  # the next one RESCUE_AFTER_S later
    assert watched.look(start + 2.6 * RESCUE_AFTER_S)
    assert len([line for line in log.lines if "waiting for step 3" in line]) == 1
    reports = [
        json.loads(line.split("report: ", 1)[1]) for line in capsys.readouterr().out.splitlines()
    ]
    assert [r["kind"] for r in reports] == ["stall"] and reports[0]["topics"] == [
        "/agent_2/cmd_vel"
    ]
    with pytest.raises(PeerTimeout, match=r"nothing for 5 s while waiting for step 3: /agent_2"):
        watched.look(start + 5.1)
    state["k"] = 1  # progress: the stall ends, reported with its duration
    assert not watched.look(start + 5.2) and not watched.stalled
    resumed = json.loads(capsys.readouterr().out.split("report: ", 1)[1])
    assert resumed["kind"] == "resumed" and resumed["seconds"] > 0


def test_start_up_waits_are_not_stalls() -> None:
    log = Log()
    watched = Progress(lambda: 0, None, lambda: "discovery", lambda: False, list, log)
    assert watched.look(watched._changed + 2 * RESCUE_AFTER_S)  # rescued all the same
    assert not watched.stalled and log.lines == []
