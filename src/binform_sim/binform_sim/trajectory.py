"""A run as arrays: every sample k = 0..K of every signal, whichever way it was made.

The reference run (:mod:`binform_sim.run.reference`) computes one, the bag reader
(:mod:`binform_sim.bag.reader`) reads one back from a recording, and the analysis
(:mod:`binform_sim.analysis`) consumes one; it depends on nothing but numpy and the scenario.
"""

from __future__ import annotations

from dataclasses import dataclass, fields
from pathlib import Path

import numpy as np

from binform_common.discretize import Array
from binform_sim.scenario.model import Scenario


@dataclass
class Trajectory:
    """Samples k = 0..K of a run. Shapes: (K+1, N, p) per agent, (K+1, M, p) per edge;
    internal-model states are NaN where an agent has none."""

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

    def save(self, path: Path) -> None:
        np.savez_compressed(path, **{f.name: getattr(self, f.name) for f in fields(self)})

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
        )

    @classmethod
    def load(cls, path: Path) -> Trajectory:
        with np.load(path) as data:
            return cls(**{f.name: data[f.name] for f in fields(cls)})
