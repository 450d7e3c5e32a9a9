"""Node parameters carry exactly what each node may know, and round-trip bit for bit."""

import numpy as np
import pytest
import yaml

from binform_agent import parameters as agent_params
from binform_common.parameters import nest, parameters_file
from binform_sensor import parameters as sensor_params
from binform_sim import plant_parameters
from binform_sim.scenario import load_scenario
from conftest import PAPER, PAPER_RUNS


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
        again = agent_params.to_parameters(agent_params.from_parameters(_through_yaml(flat,
                                                                                   "a")))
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
    sensor = sensor_params.from_parameters(_through_yaml(
        sensor_params.to_parameters(s.sensor_config()), "s"))
    assert np.array_equal(sensor.z_star, s.z_star) and sensor.heads == (2, 3, 4, 4, 5, 5)
    plant = plant_parameters.from_parameters(_through_yaml(
        plant_parameters.to_parameters(s.plant_config()), "p"))
    assert np.array_equal(plant.x0, s.x0)
    assert np.array_equal(plant.disturbances[4].phi, s.disturbances[4].exosystem.phi)
    assert plant.models[0].a == 30.0 and plant.models[0].b == 10.0


def test_nest_builds_the_ros_parameters_tree():
    assert nest({"a.b": 1, "a.c": 2, "d": 3}) == {"a": {"b": 1, "c": 2}, "d": 3}
