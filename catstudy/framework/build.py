"""Config -> physics objects. Plain dicts in, validated dataclasses out."""
from __future__ import annotations

import hashlib
import json
from typing import Any

import numpy as np

from ..catenary.parameters import catenary_from_dict
from ..catenary.smooth import SmoothStiffness
from ..catenary.statics import stiffness_table
from ..dynamics.contact import contact_model
from ..dynamics.pantograph import CatenaryDynamics, PantographParams
from ..dynamics.profile import StiffnessProfile
from ..dynamics.simulate import SimulationSettings, System
from ..errors import ParameterError

STIFFNESS_CODE = {"smooth": "SS", "nonsmooth": "NS", "constant": "CS"}
CONTACT_CODE = {"noncontact": "NC", "lagrange": "WC", "penalty": "PC"}
MODEL_CHOICES = {s + c: (sn, cn) for sn, s in STIFFNESS_CODE.items() for cn, c in CONTACT_CODE.items()}
PAPER_MODELS = ("SSNC", "SSWC", "NSNC", "NSWC")


def model_label(case: dict) -> str:
    """SSNC, NSWC, ... from the stiffness and contact choice."""
    return STIFFNESS_CODE.get(case["stiffness"]["name"], "XS") + CONTACT_CODE.get(case["contact"]["name"], "XC")


def apply_model(case: dict, label: str) -> dict:
    """The case with the stiffness and contact of model ``label`` (e.g. NSWC)."""
    if label not in MODEL_CHOICES:
        raise ParameterError("models", label, f"unknown model; choose from {sorted(MODEL_CHOICES)}")
    s, c = MODEL_CHOICES[label]
    out = json.loads(json.dumps(case))
    out["stiffness"]["name"], out["contact"]["name"] = s, c
    out["model"] = label
    return out


def catenary_params(case: dict):
    cat = {k: v for k, v in case["catenary"].items() if k not in ("provenance", "dynamics")}
    return catenary_from_dict(cat, name=cat.get("name", "catenary")).validate()


def pantograph_params(case: dict) -> PantographParams:
    p = {k: v for k, v in case["pantograph"].items() if k != "provenance"}
    return PantographParams(**p).validate()


def catenary_dynamics(case: dict) -> CatenaryDynamics:
    return CatenaryDynamics(**case["catenary"].get("dynamics", {})).validate()


def contact(case: dict):
    c = case["contact"]
    name = c["name"]
    params = {"stiffness": c.get("stiffness", 0.0), "damping": c.get("damping", 0.0)} if name == "penalty" else {}
    return contact_model(name, **params)


def needs_catenary(stiffness: dict) -> bool:
    if stiffness["name"] == "nonsmooth":
        return True
    if stiffness["name"] == "smooth":
        given = (stiffness.get("k_max") is not None and stiffness.get("k_min") is not None) or (
            stiffness.get("k0") is not None and stiffness.get("alpha") is not None)
        return not given
    return False


def profile_key(case: dict) -> str:
    """Hash of what the stiffness profile depends on."""
    st = case["stiffness"]
    deps = {"stiffness": st, "span": case["catenary"]["span"]}
    if needs_catenary(st):
        deps["catenary"] = {k: v for k, v in case["catenary"].items() if k not in ("provenance", "dynamics")}
    return digest(deps)


def nonsmooth_table(case: dict):
    st = case["stiffness"]
    points = st.get("points", 501)
    points = int(points) if isinstance(points, (int, float)) and float(points).is_integer() else list(points)
    return stiffness_table(catenary_params(case), load=float(st.get("load", 100.0)), points=points,
                           span_index=st.get("span_index"))


def stiffness_profile(case: dict, table=None) -> tuple[StiffnessProfile, Any]:
    """(profile seen by the pantograph, the nonsmooth table or None)."""
    st = case["stiffness"]
    span = float(case["catenary"]["span"])
    name = st["name"]
    if name == "constant":
        if st.get("k0") is None:
            raise ParameterError("stiffness.k0", None, "a constant stiffness needs k0 [N/m]")
        return StiffnessProfile.constant(float(st["k0"]), span), None
    if name not in ("smooth", "nonsmooth"):
        raise ParameterError("stiffness.name", name, "must be one of nonsmooth, smooth, constant")
    if needs_catenary(st):
        table = table if table is not None else nonsmooth_table(case)
    if name == "nonsmooth":
        return StiffnessProfile.from_samples(table.x, table.k, table.span, "nonsmooth"), table
    if st.get("k_max") is not None and st.get("k_min") is not None:
        smooth = SmoothStiffness.from_extremes(float(st["k_max"]), float(st["k_min"]), span)
    elif st.get("k0") is not None and st.get("alpha") is not None:
        smooth = SmoothStiffness(float(st["k0"]), float(st["alpha"]), span)
    else:
        smooth = SmoothStiffness.from_table(table)
    return StiffnessProfile.from_function(smooth, span, label="smooth"), table


def system(case: dict, profile: StiffnessProfile) -> System:
    return System(pantograph_params(case), profile, contact(case), catenary_dynamics(case)).validate()


def settings(case: dict, record: bool = False) -> SimulationSettings:
    sim = case["simulation"]
    return SimulationSettings(speed_kmh=float(case["speed_kmh"]), spans=sim["spans"],
                              transient_spans=sim["transient_spans"], dt=float(case["solver"]["dt"]),
                              record=record, lowpass_hz=sim.get("lowpass_hz")).validate()


def validate_case(case: dict) -> None:
    """Every value check that needs no computation (raises ParameterError)."""
    if needs_catenary(case["stiffness"]):
        catenary_params(case)
    else:
        s = float(case["catenary"]["span"])
        if not s > 0:
            raise ParameterError("catenary.span", s, "must be a positive number")
    pantograph_params(case)
    catenary_dynamics(case)
    contact(case)
    settings(case)
    if case["solver"]["name"] not in ("rk4", "reference"):
        raise ParameterError("solver.name", case["solver"]["name"], "must be rk4 or reference")
    st = case["stiffness"]
    if st["name"] not in STIFFNESS_CODE:
        raise ParameterError("stiffness.name", st["name"], f"must be one of {sorted(STIFFNESS_CODE)}")
    if needs_catenary(st):
        load = st.get("load", 100.0)
        if not (isinstance(load, (int, float)) and np.isfinite(load) and load != 0):
            raise ParameterError("stiffness.load", load, "must be a non-zero force [N]")


def digest(obj) -> str:
    return hashlib.sha256(json.dumps(obj, sort_keys=True, default=float).encode()).hexdigest()[:16]
