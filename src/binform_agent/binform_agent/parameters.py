"""AgentConfig <-> the agent node's ROS parameters (flat dotted names).

The parameters hold exactly what agent i may know: its id, its edges with b_ik, its velocity
source (the exosystem for the leader, the internal model for a follower) and its own
disturbance model; never B, z*, positions or another agent's state.
"""

from __future__ import annotations

from binform_agent.controller import AgentConfig
from binform_agent.disturbance_model import DisturbanceModel, ObserverModel
from binform_agent.plant_model import PlantModel
from binform_agent.velocity_model import InternalModelVelocity, KnownVelocity
from binform_common.parameters import Flat, get_matrix, put_matrix


def to_parameters(cfg: AgentConfig) -> Flat:
    out: Flat = {"agent": cfg.index, "dt": float(cfg.dt), "edges": list(cfg.edges),
                 "incidence": [float(b) for b in cfg.incidence], "variant": cfg.variant}
    v = cfg.velocity
    out["velocity.kind"] = "internal_model" if isinstance(v, InternalModelVelocity) else "known"
    put_matrix(out, "velocity.phi", v.phi)
    put_matrix(out, "velocity.gamma", v.gamma)
    if isinstance(v, InternalModelVelocity):
        put_matrix(out, "velocity.g", v.g)
        put_matrix(out, "velocity.initial", v.eta0)
    else:
        put_matrix(out, "velocity.initial", v.w0)
    model = cfg.observer.disturbance if cfg.observer is not None else cfg.disturbance
    if model is not None:
        for name in ("phi", "gamma", "g", "theta0"):
            put_matrix(out, f"disturbance.{name}", getattr(model, name))
    if cfg.observer is not None:
        o = cfg.observer
        put_matrix(out, "observer.h", o.h)
        put_matrix(out, "observer.xi_hat0", o.xi_hat0)
        out.update({"observer.plant_family": o.plant.family, "observer.plant_a": o.plant.a,
                    "observer.plant_b": o.plant.b, "observer.plant_c": o.plant.c})
    return out


def from_parameters(params: Flat) -> AgentConfig:
    """Inverse of :func:`to_parameters`; KeyError names a missing parameter."""
    phi, gamma = get_matrix(params, "velocity.phi"), get_matrix(params, "velocity.gamma")
    initial = get_matrix(params, "velocity.initial")
    velocity: KnownVelocity | InternalModelVelocity
    if params["velocity.kind"] == "internal_model":
        velocity = InternalModelVelocity(phi=phi, gamma=gamma,
                                         g=get_matrix(params, "velocity.g"), eta0=initial)
    else:
        velocity = KnownVelocity(phi=phi, gamma=gamma, w0=initial)
    model = observer = None
    if "disturbance.phi" in params:
        model = DisturbanceModel(**{name: get_matrix(params, f"disturbance.{name}")
                                    for name in ("phi", "gamma", "g", "theta0")})
    if "observer.h" in params:
        assert model is not None, "observer parameters need disturbance.* parameters"
        plant = PlantModel(family=params["observer.plant_family"],
                           a=float(params["observer.plant_a"]),
                           b=float(params["observer.plant_b"]),
                           c=float(params["observer.plant_c"]))
        observer = ObserverModel(disturbance=model, h=get_matrix(params, "observer.h"),
                                 plant=plant, xi_hat0=get_matrix(params, "observer.xi_hat0"))
    variant = params["variant"]
    return AgentConfig(index=int(params["agent"]), dt=float(params["dt"]),
                       edges=tuple(int(k) for k in params["edges"]),
                       incidence=tuple(float(b) for b in params["incidence"]),
                       velocity=velocity, variant=variant,
                       disturbance=model,
                       observer=observer)
