"""Nodes added to a run (LaunchDescription.add_node): which ones the plant sim's first step
waits for on the ROS graph (its parameter ``observers``)."""

from __future__ import annotations

import sys
from pathlib import Path

import pytest

from binform_sim.run.description import DescriptionError, LaunchDescription
from binform_sim.run.plan import PLANT
from support import ROOT

RUN_A = ROOT / "config" / "paper" / "a_leader_only.yaml"


def test_step_0_waits_for_every_added_node_but_those_not_awaited(tmp_path: Path) -> None:
    run = LaunchDescription.from_scenario(RUN_A, tmp_path / "out")
    assert "observers" not in run.nodes[PLANT].parameters  # none added: no empty list
    run.add_node("monitor", [sys.executable, "monitor.py"])
    run.add_node("bridge", ["socat", "-"], awaited=False)  # no ROS node of that name
    run.add_node("logger", [sys.executable, "logger.py"], {"period_s": 1.0})
    assert run.nodes[PLANT].parameters["observers"] == ["monitor", "logger"]
    assert not run.nodes["monitor"].in_loop and run.nodes["logger"].parameters == {"period_s": 1.0}


def test_an_added_node_needs_a_name_of_its_own_and_a_command(tmp_path: Path) -> None:
    run = LaunchDescription.from_scenario(RUN_A, tmp_path / "out")
    with pytest.raises(DescriptionError, match="already has a node 'agent_1'"):
        run.add_node("agent_1", [sys.executable, "monitor.py"])
    with pytest.raises(DescriptionError, match="give the command"):
        run.add_node("monitor", [])
    assert "observers" not in run.nodes[PLANT].parameters
