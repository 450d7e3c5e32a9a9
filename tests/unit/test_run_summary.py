"""run.json's types (binform_sim.run.summary): what is written is read back the same, with
the documented keys, and a file that is not a run record is refused by name."""

from __future__ import annotations

import dataclasses
import json
import re
import subprocess
import sys
from pathlib import Path

import pytest

from binform_sim.run.node_process import NodeProcess, teardown_hung
from binform_sim.run.summary import RunInfo, RunSummary, read_summary, save_summary
from support import ROOT


def a_summary(**changes: object) -> RunSummary:
    """A summary as the launcher fills it for a lockstep run of two processes."""
    summary = RunSummary(
        kind="distributed",
        scenario="a_leader_only",
        dt=0.001,
        duration=3.0,
        steps=3000,
        changes=["time.duration=3"],
        domain_id=17,
        placement={"container_1": ["agent_1", "plant_sim"], "recorder": ["recorder"]},
        exit_codes={"container_1": 0, "recorder": 0},
        external=[],
        added_nodes_exit_codes={"monitor": None},
        interrupted=False,
        failed=[],
        killed_after_stop=[],
        wall_time_s=5.5,
        startup_s=1.2,
        plant_wall_s=4.0,
        steps_done=3001,
        steps_per_s=750.0,
        cpu_s={"container_1": 3.9, "recorder": 1.1},
        peak_rss_mb={"container_1": 90.0, "recorder": 70.0},
        removed_shm_segments=0,
        stalls_s={"container_1": [1.5]},
        not_running_s={},
        stalls_waited_on=["recorder"],
        unwritten_logs=[],
    )
    return dataclasses.replace(summary, **changes)  # type: ignore[arg-type]


def test_a_summary_is_read_back_as_written(tmp_path: Path) -> None:
    summary = a_summary(steps_done_from="bag", bag_recovered=True, analysis_s=0.7)
    assert save_summary(tmp_path, summary)
    assert read_summary(tmp_path) == summary
    written = json.loads((tmp_path / "run.json").read_text())
    assert written["set"] == ["time.duration=3"] and "changes" not in written
    assert list(written)[:5] == ["kind", "scenario", "dt", "duration", "steps"]


def test_keys_only_some_runs_have_are_left_out_until_set(tmp_path: Path) -> None:
    written = a_summary().to_json()
    assert not {"pace", "departed", "view", "rates", "realtime", "analysis_s"} & set(written)
    assert written["steps_per_s"] == 750.0 and written["startup_s"] == 1.2
    realtime = a_summary(mode="realtime", steps_per_s=None, departed=["agent_3"]).to_json()
    assert realtime["steps_per_s"] is None and realtime["departed"] == ["agent_3"]


def test_every_key_is_documented() -> None:
    """docs/reference/run-files.md's run.json table names every key the type writes."""
    text = (ROOT / "docs" / "reference" / "run-files.md").read_text()
    table = text.split("## run.json\n", 1)[1].split("\n## ", 1)[0]
    documented = {
        key
        for line in table.splitlines()
        if line.startswith("| `")
        for key in re.findall(r"`([^`]+)`", line.split(" | ")[0])
    }
    keys = a_summary(
        pace=1.0,
        departed=[],
        bag_recovered=True,
        view={},
        mode="realtime",
        rates={},
        achieved_real_time_factor=1.0,
        realtime={},
        analysis_s=1.0,
    ).to_json()
    assert set(keys) - documented == set()


def test_a_reference_run_is_a_run_info_and_later_keys_are_left_out() -> None:
    info = RunInfo.from_json(
        {"kind": "reference", "scenario": "a", "dt": 0.001, "duration": 1.0, "steps": 1000,
         "wall_time_s": 0.2, "steps_per_s": 5000.0, "from_a_later_binform": 1}
    )  # fmt: skip
    assert type(info) is RunInfo and info.changes == [] and info.steps_per_s == 5000.0


@pytest.mark.parametrize(
    ("text", "said"),
    [
        ("{", "is not a run record"),
        ("[1, 2]", "not a JSON object"),
        ('{"kind": "distributed", "scenario": "a"}', "no 'dt'"),
        ('{"kind": "reference", "scenario": "a", "dt": 1, "duration": 1, "steps": 1, '
         '"wall_time_s": 1, "steps_per_s": 1}', "not a binform run's"),
    ],
)  # fmt: skip
def test_a_file_that_is_no_run_summary_is_refused_by_name(
    tmp_path: Path, text: str, said: str
) -> None:
    (tmp_path / "run.json").write_text(text)
    with pytest.raises(ValueError, match=re.escape(said)) as error:
        read_summary(tmp_path)
    assert str(tmp_path) in str(error.value)


@pytest.mark.parametrize(
    ("decided", "closed", "expected"),
    [
        (0, False, 0),  # decided 0, then the teardown's watchdog: exit 1 -> 0
        (130, False, 130),  # stopped by Ctrl-C, then the watchdog
        (0, True, 1),  # the teardown returned: a later exit 1 is its own
        (None, False, 1),  # died before deciding (a crash, an uncaught error)
        (1, False, 1),  # decided to fail
    ],
)
def test_a_teardown_that_hung_keeps_the_exit_code_decided_before_it(
    tmp_path: Path, decided: int | None, closed: bool, expected: int
) -> None:
    """binform_common.ros.host reports "closing" with the decided code before rclpy's
    teardown and "resources" after it; a watchdog exit (1) between them is not a failure."""
    process = subprocess.Popen([sys.executable, "-c", "import os; os._exit(1)"])
    process.wait()
    node = NodeProcess("agent_3", ["agent_3"], [], tmp_path / "agent_3.log", process=process)
    node.decided, node.closed = decided, closed
    assert node.exit_code() == expected
    assert node.teardown_hung() == (expected != 1)
    assert not teardown_hung(0, 0, False) and not teardown_hung(None, 0, False)


def test_a_failure_is_not_pushed_out_of_the_last_lines_by_reports(tmp_path: Path) -> None:
    """A container's nodes go on reporting progress after one of them failed: the lines
    shown for it (Launcher.tail) are its failure, not ``report: {...}`` lines."""
    from binform_common.reports import report_line

    node = NodeProcess("container_1", ["agent_1", "plant_sim"], [], tmp_path / "c.log")
    said = ["Traceback (most recent call last):", "  File x", "ValueError: a bad value"]
    for line in ["[INFO] matched after 0.4 s", *said]:
        assert node.take(line + "\n") is None
    for done in range(40):
        assert node.take(report_line("progress", done=done, total=100) + "\n") == {
            "kind": "progress",
            "done": done,
            "total": 100,
        }
    node.take("error: plant_sim: stopped\n")
    assert node.tail() == ["error: plant_sim: stopped", "[INFO] matched after 0.4 s", *said]
    assert not any(line.startswith("report: ") for line in node.lines)
