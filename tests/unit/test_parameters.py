"""Node parameters carry exactly what each node may know, and round-trip bit for bit."""

import re
from pathlib import Path

import numpy as np
import pytest
import yaml

from binform_agent import parameters as agent_params
from binform_common.parameters import nest, parameters_file
from binform_sensor import parameters as sensor_params
from binform_sim.plant import config as plant_parameters
from binform_sim.run.plan import RunOptions, node_parameters
from binform_sim.scenario import load_scenario
from support import PAPER, PAPER_RUNS, ROOT


def _through_yaml(flat: dict, name: str) -> dict:
    """What a node reads back from the ros__parameters file (re-flattened)."""
    doc = yaml.safe_load(yaml.safe_dump(parameters_file(name, flat)))[name]["ros__parameters"]
    out = {}

    def walk(prefix, node):
        for key, value in node.items():
            if isinstance(value, dict):
                walk(f"{prefix}{key}.", value)
            else:
                out[f"{prefix}{key}"] = value

    walk("", doc)
    return out


@pytest.mark.parametrize("name", PAPER_RUNS)
def test_agent_parameters_round_trip_exactly(name):
    s = load_scenario(PAPER / f"{name}.yaml")
    for i in range(1, s.n + 1):
        flat = agent_params.to_parameters(s.agent_config(i))
        again = agent_params.to_parameters(agent_params.from_parameters(_through_yaml(flat, "a")))
        assert again == flat


def test_agent_parameters_hold_nothing_about_others():
    s = load_scenario(PAPER / "a_leader_only.yaml")
    flat = agent_params.to_parameters(s.agent_config(3))
    assert flat["edges"] == [2, 4, 5] and flat["incidence"] == [1.0, -1.0, -1.0]
    text = yaml.safe_dump(flat)
    assert "z_star" not in text and "x0" not in text and "heads" not in text
    assert flat["velocity.kind"] == "internal_model"
    assert agent_params.to_parameters(s.agent_config(1))["velocity.kind"] == "known"


def test_sensor_and_plant_parameters_round_trip_exactly():
    s = load_scenario(PAPER / "d_sec5_observer.yaml")
    sensor = sensor_params.from_parameters(
        _through_yaml(sensor_params.to_parameters(s.sensor_config()), "s")
    )
    assert np.array_equal(sensor.z_star, s.z_star) and sensor.heads == (2, 3, 4, 4, 5, 5)
    plant = plant_parameters.from_parameters(
        _through_yaml(plant_parameters.to_parameters(s.plant_config()), "p")
    )
    assert np.array_equal(plant.x0, s.x0)
    assert np.array_equal(plant.disturbances[4].phi, s.disturbances[4].exosystem.phi)
    assert plant.models[0].a == 30.0 and plant.models[0].b == 10.0


def test_nest_builds_the_ros_parameters_tree():
    assert nest({"a.b": 1, "a.c": 2, "d": 3}) == {"a": {"b": 1, "c": 2}, "d": 3}


PLANT_KNOWS = re.compile(
    r"(dt|steps|agents|x0(_shape)?|xi0(_shape)?|peers|max_lead|pace|timeout_s|"
    r"startup_timeout_s|recorded|use_sim_time|agent_\d+\.(family|a|b|c|"
    r"disturbance\.(phi|gamma|w0)(_shape)?))"
)


@pytest.mark.parametrize("name", PAPER_RUNS)
def test_plant_parameters_are_dynamics_initial_state_and_disturbances_only(name, tmp_path):
    """The plant sim integrates the agents: it never sees the graph, z* or a controller."""
    path = PAPER / f"{name}.yaml"
    nodes = node_parameters(load_scenario(path), RunOptions(out=tmp_path), path.read_text())
    unknown = [key for key in nodes["plant_sim"] if not PLANT_KNOWS.fullmatch(key)]
    assert not unknown, f"plant_sim must not know {unknown}"
    z_star_keys = {
        node
        for node, params in nodes.items()
        if any("z_star" in key or key == "scenario_yaml" for key in params)
    }
    assert z_star_keys == {"coarse_sensor", "recorder"}  # the recorder writes it into the bag


@pytest.mark.parametrize(
    ("node", "package"),
    [
        ("agent_2", "binform_agent"),
        ("coarse_sensor", "binform_sensor"),
        ("plant_sim", "binform_sim"),
        ("recorder", "binform_sim"),
    ],
)
def test_example_parameter_files_are_what_binform_run_writes(node, package):
    """src/*/config/*.example.yaml: the files `binform run` writes for paper run A."""
    path = PAPER / "a_leader_only.yaml"
    nodes = node_parameters(
        load_scenario(path), RunOptions(out=Path("runs/a_leader_only")), path.read_text()
    )
    example = ROOT / "src" / package / "config" / f"{node}.example.yaml"
    written = yaml.safe_load(yaml.safe_dump(parameters_file(node, nodes[node])))
    assert yaml.safe_load(example.read_text()) == written
