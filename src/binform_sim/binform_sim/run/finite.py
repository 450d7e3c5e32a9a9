"""Whether a run's states stayed finite: the first sample of a trajectory that did not.

Validation refuses the scenarios whose numbers it can tell overflow
(binform_sim.scenario.horizon); a run that overflows anyway ends with this sample named (the
agent or edge, the step, the signal) instead of figures of infinities.
"""

from __future__ import annotations

from dataclasses import dataclass, fields

import numpy as np

from binform_sim.trajectory import Trajectory

# signals with a value at every sample: NaN there is an overflow (inf - inf, 0 * inf); in the
# others NaN also marks "none" (an estimate an agent does not have, a sample not sent)
ALWAYS = ("x", "xi", "z_error", "u", "v_r", "v_star", "w_v", "d")
EDGE_FIELDS = ("z_error", "signs")  # (K+1, M, p); the other 3-D signals are (K+1, N, .)
CAUSES = ("xi", "w_d", "x", "w_v", "v_star", "d")  # at equal steps the plant's states first


@dataclass(frozen=True)
class NonFinite:
    """The earliest sample of a run that is not a finite number."""

    field: str
    step: int
    t: float
    agent: int | None  # 1-based, for a signal per agent
    edge: int | None  # 1-based, for a signal per edge
    value: float

    def describe(self) -> str:
        whose = (
            f"agent {self.agent}'s "
            if self.agent is not None
            else (f"edge {self.edge}'s " if self.edge is not None else "")
        )
        return (
            f"{whose}{self.field} is {self.value} at step {self.step} (t = {self.t:g} s): "
            "the run's states overflowed"
        )


def first_non_finite(t: Trajectory) -> NonFinite | None:
    """The earliest non-finite sample of ``t`` (an infinity anywhere; a NaN in a signal of
    :data:`ALWAYS`), the plant's states first at equal steps; None if every one is finite."""
    found: NonFinite | None = None
    names = [f.name for f in fields(t) if f.name not in ("t", "sent")]
    for name in sorted(names, key=lambda n: CAUSES.index(n) if n in CAUSES else len(CAUSES)):
        a = np.asarray(getattr(t, name), dtype=np.float64)
        if a.ndim == 0 or a.shape[0] == 0 or a.size == 0:
            continue
        bad = ~np.isfinite(a) if name in ALWAYS else np.isinf(a)
        rows = bad.reshape(a.shape[0], -1).any(axis=1)
        if not rows.any():
            continue
        k = int(np.argmax(rows))
        if found is not None and k >= found.step:
            continue
        index = np.unravel_index(int(np.argmax(bad[k])), a.shape[1:]) if a.ndim > 1 else ()
        who = int(index[0]) + 1 if a.ndim == 3 else None  # (K+1, N or M, size)
        found = NonFinite(
            field=name,
            step=k,
            t=float(t.t[k]) if k < t.t.shape[0] else float("nan"),
            agent=who if name not in EDGE_FIELDS else None,
            edge=who if name in EDGE_FIELDS else None,
            value=float(a[(k, *index)]),
        )
    return found
