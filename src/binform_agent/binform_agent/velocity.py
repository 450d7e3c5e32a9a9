"""Reference velocity of one agent: the known exosystem (leader) or an internal model (follower).

Exosystem (eq. exosv):    w' = Phi w,                v* = Gamma^v w.
Internal model (eq. imv): eta' = Phi eta + G u~_i,   v^r_i = Gamma^v eta,  u~_i = u^_i
(eq. controlwd).

An agent that knows v* (the leader, or every agent in Prop. 1) runs its own copy of the
exosystem, :class:`~binform_common.exosystem.Exosystem`; a follower runs the internal model
:class:`~binform_common.exosystem.InternalModel` driven by its formation input u^_i.
"""

from __future__ import annotations

from binform_common.exosystem import Exosystem, InternalModel

VelocitySource = Exosystem | InternalModel


def is_follower(source: VelocitySource) -> bool:
    """A follower estimates v* with the internal model of eq. imv."""
    return isinstance(source, InternalModel)
