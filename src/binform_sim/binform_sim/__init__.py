"""binform_sim: the world and the harness, one room per step of a run's data flow:

scenario (YAML in, what each node knows) -> plant (the simulated agents) -> run (reference
run, or the distributed run's nodes) -> bag (recording, reading back) -> analysis (metrics,
claims, figures, report), with tools (live graph, replay) and the ``binform`` command line
on top. Imports point down only (tests/unit/test_architecture.py)."""

from typing import Any


def __getattr__(name: str) -> Any:
    """``binform_sim.open_run`` (binform_sim.analysis.export), imported when first used so
    that ``import binform_sim`` stays light for the command line."""
    if name == "open_run":
        from binform_sim.analysis.export import open_run  # noqa: PLC0415

        return open_run
    raise AttributeError(f"module 'binform_sim' has no attribute {name!r}")
