"""A run as arrays: every sample k = 0..K of every signal, whichever way it was made.

The reference run (:mod:`binform_sim.run.reference`) computes one, the bag reader
(:mod:`binform_sim.bag.reader`) reads one back from a recording, and the analysis
(:mod:`binform_sim.analysis`) consumes one; it depends on nothing but numpy and the scenario.
"""

from __future__ import annotations

from dataclasses import dataclass, fields
from pathlib import Path

import numpy as np

from binform_common import files
from binform_common.discretize import Array
from binform_sim.scenario.model import Scenario


@dataclass
class Trajectory:
    """Samples k = 0..K of a run. Shapes: (K+1, N, p) per agent, (K+1, M, p) per edge;
    internal-model states are NaN where an agent has none. ``signs`` are the values the
    agents used (with a sensing model: the last value received where a step delivered
    nothing); ``sent`` (K+1, M) is 1 where edge k's step delivered a sample, 0 where it
    carried the hold marker (the communication cost counts the ones)."""

    t: Array
    x: Array
    xi: Array
    z_error: Array
    signs: Array
    u: Array
    u_hat: Array
    v_r: Array
    v_star: Array
    d: Array
    d_hat: Array
    eta: Array
    w_v: Array
    theta: Array
    w_d: Array
    xi_hat: Array
    sent: Array

    def save(self, path: Path) -> None:
        """Every signal into ``path`` (.npz), whole or not at all."""
        with files.replaced(path) as temporary:
            arrays = {f.name: getattr(self, f.name) for f in fields(self)}
            np.savez_compressed(temporary, **arrays)

    @classmethod
    def blank(cls, s: Scenario, samples: int) -> Trajectory:
        """All signals of ``samples`` samples of scenario ``s``, every value NaN."""
        n, p, m = s.n, s.p, s.m
        q = s.velocity.size
        r = max((d.exosystem.size for d in s.disturbances if d), default=0)

        def nan(*shape: int) -> Array:
            return np.full((samples, *shape), np.nan)

        return cls(
            t=nan(),
            x=nan(n, p),
            xi=nan(n, p),
            z_error=nan(m, p),
            signs=nan(m, p),
            u=nan(n, p),
            u_hat=nan(n, p),
            v_r=nan(n, p),
            v_star=nan(p),
            d=nan(n, p),
            d_hat=nan(n, p),
            eta=nan(n, q),
            w_v=nan(q),
            theta=nan(n, r),
            w_d=nan(n, r),
            xi_hat=nan(n, p),
            sent=nan(m),
        )

    @classmethod
    def load(cls, path: Path) -> Trajectory:
        with np.load(path) as data:
            found = {f.name: data[f.name] for f in fields(cls) if f.name in data}
        if "sent" not in found:  # saved before sensing models: every step delivered a sample
            found["sent"] = np.ones(found["signs"].shape[:2])
        return cls(**found)


def held_over(received: Array) -> tuple[Array, Array]:
    """(sent, held) from the recorded edge signs (samples, M, p): ``sent`` 1 where a step
    delivered a sample, 0 where it carried the hold marker (NaN); ``held`` the values the
    agents used, the last sample received in place of each marker (what
    binform_common.inputs.held_signs does step by step)."""
    real = ~np.isnan(received[:, :, 0])
    index = np.where(real, np.arange(real.shape[0])[:, None], 0)
    np.maximum.accumulate(index, axis=0, out=index)  # the last real sample at or before k
    held = np.take_along_axis(received, index[:, :, None], axis=0)
    return real.astype(np.float64), held
