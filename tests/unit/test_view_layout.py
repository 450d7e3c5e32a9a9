"""config/foxglove/binform_layout.json: a Foxglove layout (3D panel; plots of the formation
error, sign and u of edge 1 as in the paper's Fig. 2) whose every topic and field exists,
live (the view's channels) and, for the recorded topics, in a bag."""

from __future__ import annotations

import json
import re
from pathlib import Path
from typing import Any

import pytest

from binform_sim.run.plan import bag_topics, step_topics
from binform_sim.scenario import load_scenario
from binform_sim.view.config import ERROR_SCHEMA, ERROR_TOPIC, SCENE_TOPIC

ROOT = Path(__file__).resolve().parents[2]
LAYOUT = ROOT / "config" / "foxglove" / "binform_layout.json"
PAPER = ROOT / "config" / "paper"


@pytest.fixture(scope="module")
def layout() -> dict[str, Any]:
    return json.loads(LAYOUT.read_text())


def leaves(node: Any) -> list[str]:
    if isinstance(node, str):
        return [node]
    return leaves(node["first"]) + leaves(node["second"])


def plot_paths(layout: dict[str, Any]) -> list[str]:
    return [
        p["value"]
        for key, cfg in layout["configById"].items()
        if key.startswith("Plot!")
        for p in cfg["paths"]
    ]


def split(path: str) -> tuple[str, list[str | int]]:
    """'/edge_1/sign.vector.x' -> ('/edge_1/sign', ['vector', 'x']); [k] is an index."""
    topic, _, fields = path.partition(".")
    parts: list[str | int] = []
    for name, index in re.findall(r"([A-Za-z_]\w*)|\[(\d+)\]", fields):
        parts.append(name if name else int(index))
    return topic, parts


def test_the_layout_arranges_exactly_its_panels(layout: dict[str, Any]) -> None:
    assert sorted(leaves(layout["layout"])) == sorted(layout["configById"])
    kinds = sorted(key.split("!")[0] for key in layout["configById"])
    assert kinds == ["3D", "Plot", "Plot", "Plot"]


def test_the_panels_show_the_scene_the_error_and_edge_1_as_in_fig_2(
    layout: dict[str, Any],
) -> None:
    (three_d,) = [c for k, c in layout["configById"].items() if k.startswith("3D!")]
    assert three_d["topics"][SCENE_TOPIC]["visible"] and three_d["followTf"] == "world"
    topics = {split(p)[0] for p in plot_paths(layout)}
    assert topics == {ERROR_TOPIC, "/edge_1/sign", "/agent_1/force"}


@pytest.mark.parametrize("run", ["a_leader_only", "d_sec5_observer"])
def test_every_topic_exists_live_and_every_recorded_one_in_the_bag(
    layout: dict[str, Any], run: str
) -> None:
    s = load_scenario(PAPER / f"{run}.yaml")
    live = {t for t, _ in step_topics(s)} | {SCENE_TOPIC, ERROR_TOPIC}
    recorded = {t for t, _ in bag_topics(s)}
    (three_d,) = [c for k, c in layout["configById"].items() if k.startswith("3D!")]
    used = set(three_d["topics"]) | {split(p)[0] for p in plot_paths(layout)}
    assert used <= live
    assert used - {SCENE_TOPIC, ERROR_TOPIC} <= recorded


def test_the_error_plot_fields_are_in_the_error_schema(layout: dict[str, Any]) -> None:
    for path in plot_paths(layout):
        topic, fields = split(path)
        if topic != ERROR_TOPIC:
            continue
        node: dict[str, Any] = ERROR_SCHEMA
        for part in fields:
            node = node["items"] if isinstance(part, int) else node["properties"][part]
        assert node["type"] == "number", path


def test_the_recorded_plot_fields_are_fields_of_the_message_types(
    layout: dict[str, Any],
) -> None:
    rosbags = pytest.importorskip("rosbags.typesys")
    store = rosbags.get_typestore(rosbags.Stores.ROS2_JAZZY)
    types = dict(step_topics(load_scenario(PAPER / "a_leader_only.yaml")))
    for path in plot_paths(layout):
        topic, fields = split(path)
        if topic == ERROR_TOPIC:
            continue
        msgtype = types[topic]
        for part in fields:
            assert isinstance(part, str)
            (kind, detail) = dict(store.fielddefs[msgtype][1])[part]
            msgtype = detail if kind.name == "NAME" else detail[0]
        assert msgtype == "float64", path
