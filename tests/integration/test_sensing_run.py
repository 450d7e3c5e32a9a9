"""Sensing models in a distributed lockstep run: real sensor and agent nodes over Fast DDS (in
one container), a real bag, against the reference run that applies the same models.

One run of paper run A with a different model on every edge (config/sensing/mixed.yaml:
noise + hysteresis, random band + dropout, dead zone + fixed delay, adversarial band +
event-triggered sending, random delay + dropout, noise + event-triggered sending) equals the
reference run bit for bit, its bag carries the hold marker exactly where the reference
delivered nothing, and the sensor's per-edge counts match the bag's.
"""

from __future__ import annotations

import math
import re
from pathlib import Path

import numpy as np
import pytest
import yaml
from rosbags.typesys import Stores, get_typestore

from binform_sim.analysis.metrics import messages_per_second
from binform_sim.bag.reader import read_trajectory
from binform_sim.run.reference import run_reference
from binform_sim.run.summary import read_summary
from binform_sim.scenario import load_scenario
from support import ROOT, bag_messages, binform, processes_of

pytestmark = pytest.mark.integration
TYPESTORE = get_typestore(Stores.ROS2_JAZZY)


def test_a_run_with_every_model_equals_the_reference_bit_for_bit(tmp_path: Path, ros_domain):
    doc = yaml.safe_load((ROOT / "config" / "sensing" / "mixed.yaml").read_text())
    doc["time"]["duration"] = 0.8
    scenario_file = tmp_path / "mixed.yaml"
    scenario_file.write_text(yaml.safe_dump(doc, sort_keys=False))
    out = tmp_path / "run"
    binform(
        "run", str(scenario_file), "--out", str(out), "--domain-id", str(ros_domain), "--quiet",
        "--placement", "single", "--no-analysis",
    )  # fmt: skip
    scenario = load_scenario(scenario_file)
    steps = scenario.steps + 1

    _, distributed = read_trajectory(out / "bag")
    reference = run_reference(scenario)
    for field in ("x", "xi", "u", "v_r", "signs", "sent"):
        a, b = getattr(distributed, field), getattr(reference, field)
        assert a.shape == b.shape and np.array_equal(a, b), field
    # every model did something in this run
    assert np.all(reference.sent[:, 0] == 1)  # hysteresis: a sample every step
    for edge in (2, 4, 5, 6):  # dropout, event-triggered, random delay: hold markers
        assert 0 < reference.sent[:, edge - 1].sum() < steps, edge

    # the bag, read with rosbags: every step of every edge has a message; the markers are
    # NaN on every axis in use, the samples +-1 (or 0 from the dead zone of edge 3)
    messages = bag_messages(out / "bag")
    for edge in range(1, scenario.m + 1):
        values = [
            TYPESTORE.deserialize_cdr(data, "geometry_msgs/msg/Vector3Stamped").vector
            for _, data in messages[f"/edge_{edge}/sign"]
        ]
        assert len(values) == steps
        marker = [math.isnan(v.x) and math.isnan(v.y) for v in values]
        assert marker == [s == 0 for s in reference.sent[:, edge - 1]]
        allowed = {-1.0, 0.0, 1.0} if edge == 3 else {-1.0, 1.0}
        assert {c for v, m in zip(values, marker) if not m for c in (v.x, v.y)} <= allowed

    # the coarse sensor's log (its container's): samples sent and delivered per edge, the
    # bag's count delivered
    placement = read_summary(out).placement
    process = next(name for name, hosted in placement.items() if "coarse_sensor" in hosted)
    log = (out / "logs" / f"{process}.log").read_text()  # the container that hosts it
    counts = dict(
        (int(k), (int(s), int(d))) for k, s, d in re.findall(r"edge_(\d+) (\d+)/(\d+)", log)
    )
    assert sorted(counts) == list(range(1, scenario.m + 1))
    for edge, (sent, delivered) in counts.items():
        assert delivered == int(reference.sent[:, edge - 1].sum())
        assert sent >= delivered - 1  # step 0 delivers even when its sample was lost
    rate = messages_per_second(distributed)
    assert np.array_equal(rate, messages_per_second(reference))
    assert rate[0] == 1000.0 and np.all(rate[[1, 3, 4, 5]] < 1000.0)
    assert processes_of(out) == []
