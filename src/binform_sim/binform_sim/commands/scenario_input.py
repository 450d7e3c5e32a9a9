"""Loading a scenario the way every command does: exit 2 with every problem listed."""

from __future__ import annotations

import sys

from binform_common.exit_codes import EXIT_INVALID
from binform_sim.scenario import Scenario, ScenarioError, load_scenario


def load_or_exit(path: str) -> Scenario:
    """Load a scenario or exit 2 with every problem listed on stderr."""
    try:
        return load_scenario(path)
    except ScenarioError as exc:
        print(f"error: {exc}", file=sys.stderr)
        raise SystemExit(EXIT_INVALID) from None


def describe(s: Scenario) -> str:
    """One line: what the scenario runs."""
    leader = f"leader {s.leader}" if s.known_to == "leader" else "all agents"
    return (
        f"{s.name}: N={s.n} agents in R^{s.p}, M={s.m} edges, v* known to {leader}, "
        f"controller {s.variant}, dt={s.dt:g} s, T={s.duration:g} s ({s.steps} steps)"
        + (_sensing(s) if s.sensing is not None else "")
    )


def _sensing(s: Scenario) -> str:
    """ ", sensing: ..." naming the edges of each model (a scenario with a sensing: section)."""
    assert s.sensing is not None
    groups: dict[str, list[int]] = {}
    for k, model in enumerate(s.sensing.edges, start=1):
        groups.setdefault(model.describe(), []).append(k)
    parts = [
        f"edge{'s' if len(ks) > 1 else ''} {','.join(map(str, ks))}: {d}"
        for d, ks in groups.items()
    ]
    return f", sensing (seed {s.sensing.seed}): " + "; ".join(parts)


def seconds(value: float | None) -> str:
    return "never" if value is None else f"{value:.3f} s"
