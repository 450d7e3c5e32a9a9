"""AgentConfig <-> the agent node's ROS parameters (flat dotted names).

The parameters hold exactly what agent i may know: its id, its edges with b_ik, its velocity
source (the exosystem for the leader, the internal model for a follower) and its own
disturbance-rejection strategy; never B, z*, positions or another agent's state.
"""

from __future__ import annotations

from binform_agent.controller import AgentConfig
from binform_agent.rejection import (
    VARIANTS,
    InternalModelRejection,
    NoRejection,
    ObserverRejection,
    Rejection,
)
from binform_agent.velocity import VelocitySource
from binform_common.exosystem import Exosystem, InternalModel
from binform_common.inputs import SignAlphabet
from binform_common.parameters import Flat, ParameterError, get_matrix, put_matrix
from binform_common.plant_model import PLANT_FAMILIES, PlantModel


def _put_model(out: Flat, prefix: str, model: InternalModel, initial: str) -> None:
    for name, value in (
        ("phi", model.phi),
        ("gamma", model.gamma),
        ("g", model.g),
        (initial, model.s0),
    ):
        put_matrix(out, f"{prefix}.{name}", value)


def _get_model(params: Flat, prefix: str, initial: str) -> InternalModel:
    return InternalModel(
        *(get_matrix(params, f"{prefix}.{name}") for name in ("phi", "gamma", "g", initial))
    )


def to_parameters(cfg: AgentConfig) -> Flat:
    out: Flat = {
        "agent": cfg.index,
        "dt": float(cfg.dt),
        "edges": list(cfg.edges),
        "incidence": [float(b) for b in cfg.incidence],
        "variant": cfg.variant,
    }
    v = cfg.velocity
    out["velocity.kind"] = "internal_model" if isinstance(v, InternalModel) else "known"
    if isinstance(v, InternalModel):
        _put_model(out, "velocity", v, "initial")
    else:
        for name, value in (("phi", v.phi), ("gamma", v.gamma), ("initial", v.w0)):
            put_matrix(out, f"velocity.{name}", value)
    if cfg.signs:  # only where the scenario has a sensing: section
        out["sign_zero"] = [a.zero for a in cfg.signs]
        out["sign_hold"] = [a.hold for a in cfg.signs]
    r = cfg.rejection
    if isinstance(r, (InternalModelRejection, ObserverRejection)):
        _put_model(out, "disturbance", r.model, "theta0")
    if isinstance(r, ObserverRejection):
        put_matrix(out, "observer.h", r.h)
        put_matrix(out, "observer.xi_hat0", r.xi_hat0)
        out.update(
            {
                "observer.plant_family": r.plant.family,
                "observer.plant_a": r.plant.a,
                "observer.plant_b": r.plant.b,
                "observer.plant_c": r.plant.c,
            }
        )
    return out


def _velocity(params: Flat) -> VelocitySource:
    kind = params["velocity.kind"]
    if kind == "internal_model":
        return _get_model(params, "velocity", "initial")
    if kind == "known":
        return Exosystem(
            *(get_matrix(params, f"velocity.{name}") for name in ("phi", "gamma", "initial"))
        )
    raise ParameterError(f"velocity.kind is {kind!r}; expected internal_model or known")


def _rejection(params: Flat) -> Rejection:
    variant = params["variant"]
    if variant not in VARIANTS:
        raise ParameterError(f"variant is {variant!r}; expected one of {', '.join(VARIANTS)}")
    if variant == "plain":
        return NoRejection()
    model = _get_model(params, "disturbance", "theta0")
    if variant == "internal_model":
        return InternalModelRejection(model)
    family = params["observer.plant_family"]
    if family not in PLANT_FAMILIES:
        raise ParameterError(
            f"observer.plant_family is {family!r}; expected one of {', '.join(PLANT_FAMILIES)}"
        )
    plant = PlantModel(
        family=family,
        a=float(params["observer.plant_a"]),
        b=float(params["observer.plant_b"]),
        c=float(params["observer.plant_c"]),
    )
    return ObserverRejection(
        model=model,
        h=get_matrix(params, "observer.h"),
        plant=plant,
        xi_hat0=get_matrix(params, "observer.xi_hat0"),
    )


def from_parameters(params: Flat) -> AgentConfig:
    """Inverse of :func:`to_parameters`; KeyError names a missing parameter,
    ParameterError a value out of its domain."""
    return AgentConfig(
        index=int(params["agent"]),
        dt=float(params["dt"]),
        edges=tuple(int(k) for k in params["edges"]),
        incidence=tuple(float(b) for b in params["incidence"]),
        velocity=_velocity(params),
        rejection=_rejection(params),
        signs=_signs(params),
    )


def _signs(params: Flat) -> tuple[SignAlphabet, ...]:
    if "sign_zero" not in params:
        return ()
    zero, hold = list(params["sign_zero"]), list(params["sign_hold"])
    if not len(zero) == len(hold) == len(params["edges"]):
        raise ParameterError(
            f"sign_zero and sign_hold have {len(zero)} and {len(hold)} entries; expected one "
            f"per edge ({len(params['edges'])})"
        )
    return tuple(SignAlphabet(zero=bool(z), hold=bool(h)) for z, h in zip(zero, hold))
