"""The centralized reference run: the whole closed loop in one process.

It is :mod:`binform_sim.run.engine`: the team's state as stacked arrays, advanced with the
kernels the distributed nodes call on their own agent (sensor law, agent controllers, plant
integrators; with a ``sensing:`` section the same edge models and the same holding of the
last value) in the order of the lockstep protocol, so a distributed run of the same scenario
reproduces it bit for bit (see binform_agent.controller for the discrete-time semantics).
"""

from __future__ import annotations

from collections.abc import Callable

from binform_sim.run.engine import run_engine
from binform_sim.run.summary import RunInfo
from binform_sim.scenario.model import Scenario
from binform_sim.trajectory import Trajectory


def run_reference(s: Scenario, progress: Callable[[int, int], None] | None = None) -> Trajectory:
    """Simulate K = duration / dt steps; ``progress(k, K)`` is called now and then."""
    return run_engine(s, progress)


def run_info(s: Scenario, wall: float) -> RunInfo:
    """metrics.json's ``run`` of a reference run of ``s`` that took ``wall`` s."""
    return RunInfo(
        kind="reference",
        scenario=s.name,
        dt=s.dt,
        duration=s.duration,
        steps=s.steps,
        wall_time_s=wall,
        steps_per_s=s.steps / wall if wall else None,
    )
