"""AgentConfig <-> the agent node's ROS parameters (flat dotted names).

The parameters hold exactly what agent i may know: its id, its edges with b_ik, its velocity
source (the exosystem for the leader, the internal model for a follower) and its own
disturbance-rejection strategy; never B, z*, positions or another agent's state. Written
and read by the one codec of every node (:mod:`binform_common.codec`).
"""

from __future__ import annotations

from binform_agent.controller import AgentConfig
from binform_agent.rejection import InternalModelRejection, NoRejection, ObserverRejection
from binform_common.codec import BOOL, FLOAT, INT, Columns, List, Matrix, Record, Tagged, choice
from binform_common.exosystem import Exosystem, InternalModel
from binform_common.inputs import SignAlphabet
from binform_common.plant_model import PLANT_FAMILIES, PlantModel


def _model(initial: str) -> Record[InternalModel]:
    """(Phi, Gamma, G) and the initial state, named ``initial``."""
    matrices = {name: (name, Matrix()) for name in ("phi", "gamma", "g")}
    return Record(InternalModel, {**matrices, "s0": (initial, Matrix())})


_OBSERVER_PLANT = Record(
    PlantModel,
    {
        "family": ("plant_family", choice(PLANT_FAMILIES)),
        **{name: (f"plant_{name}", FLOAT) for name in ("a", "b", "c")},
    },
)
_REJECTION = Tagged(
    "variant",
    {
        "plain": (NoRejection, Record(NoRejection, {})),
        "internal_model": (
            InternalModelRejection,
            Record(InternalModelRejection, {"model": ("disturbance", _model("theta0"))}),
        ),
        "observer": (
            ObserverRejection,
            Record(
                ObserverRejection,
                {
                    "model": ("disturbance", _model("theta0")),
                    "h": ("observer.h", Matrix()),
                    "plant": ("observer", _OBSERVER_PLANT),
                    "xi_hat0": ("observer.xi_hat0", Matrix()),
                },
            ),
        ),
    },
)
_VELOCITY = Tagged(
    "kind",
    {
        "internal_model": (InternalModel, _model("initial")),
        "known": (
            Exosystem,
            Record(
                Exosystem,
                {
                    "phi": ("phi", Matrix()),
                    "gamma": ("gamma", Matrix()),
                    "w0": ("initial", Matrix()),
                },
            ),
        ),
    },
)


def _per_edge(cfg: AgentConfig) -> str | None:
    m = len(cfg.edges)
    if len(cfg.incidence) != m:
        return f"incidence has {len(cfg.incidence)} entries; expected one per edge ({m})"
    if cfg.signs and len(cfg.signs) != m:
        return f"sign_zero and sign_hold have {len(cfg.signs)} entries; expected one per edge ({m})"
    return None


CODEC = Record(
    AgentConfig,
    {
        "index": ("agent", INT),
        "dt": ("dt", FLOAT),
        "edges": ("edges", List(INT)),
        "incidence": ("incidence", List(FLOAT)),
        "velocity": ("velocity", _VELOCITY),
        "rejection": ("", _REJECTION),
        "signs": (
            "",  # only where the scenario has a sensing: section
            Columns(SignAlphabet, {"zero": ("sign_zero", BOOL), "hold": ("sign_hold", BOOL)}, True),
        ),
    },
    check=_per_edge,
)


# AgentConfig -> flat parameters, and back (ParameterError names a missing parameter or a value
# out of its domain)
to_parameters = CODEC.to_parameters
from_parameters = CODEC.from_parameters
