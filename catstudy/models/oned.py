"""The paper's 1-dof models as a model family: a stiffness profile k(x) (nonsmooth from the
catenary equations, the smooth Eq. 10 fit, or a constant), the 2-dof pantograph and a
contact model, integrated by the compiled RK4 kernel or the adaptive reference.

Config dicts in, validated dataclasses out; the stiffness tables are the data the cases of
a sweep share (each catenary's table computed once, in the submitting process).
"""
from __future__ import annotations

import dataclasses
import functools
import math
import operator
from typing import Any

import numpy as np

from ..catenary.parameters import catenary_from_dict
from ..catenary.smooth import SmoothStiffness
from ..catenary.statics import stiffness_table
from ..dynamics import contact as contact_models
from ..dynamics.aero import aero_from_dict, aero_keys
from ..dynamics.pantograph import CatenaryDynamics, PantographParams
from ..dynamics.profile import StiffnessProfile
from ..dynamics.simulate import SimulationSettings, System, rk4_dt_limit, step_counts
from ..errors import ParameterError
from ..hashing import digest
from ..validation import check_keys, given_entries
from .base import CaseRun, ModelFamily, grid_memo

STIFFNESS_CODE = {"smooth": "SS", "nonsmooth": "NS", "constant": "CS"}
V_C_LIMIT = 0.7  # EN 50119: V <= 0.7 c


AERO_KEYS = frozenset(aero_keys())


def once(memo: dict | None, key: tuple, sections: tuple, build):
    """``build()``, once per grid for what depends on the config ``sections`` (objects) and
    ``key`` alone. ``memo``: the family's dict for one pass over a grid's cases, which share
    their unchanged sections (:mod:`catstudy.models.base`), or a run's :class:`Taken` view of
    it; None builds every time. The sections are kept with the result, so an entry is found
    only for those very objects; a build that raises keeps nothing (every case it concerns is
    refused on its own)."""
    if memo is None:
        return build()
    k = (*key, *map(id, sections))
    hit = memo.get(k)
    if hit is not None and all(map(operator.is_, hit[0], sections)):
        return hit[1]
    value = build()
    memo[k] = (sections, value)
    return value


def catenary_params(case: dict, memo: dict | None = None):
    def build():
        cat = {k: v for k, v in case["catenary"].items() if k not in ("provenance", "dynamics")}
        return catenary_from_dict(cat, name=cat.get("name", "catenary")).validate()

    return once(memo, ("catenary",), (case["catenary"],), build)


@functools.cache
def _fields(cls) -> frozenset:
    return frozenset(f.name for f in dataclasses.fields(cls))


@functools.cache
def _pantograph_keys() -> frozenset:
    return _fields(PantographParams) | AERO_KEYS


def pantograph_params(case: dict, memo: dict | None = None) -> PantographParams:
    """The 2-dof pantograph at the case's speed: the aerodynamic uplift a V^2 + b V + c of the
    head and of the frame adds to F1 and F2 (``memo``: see :func:`once`)."""
    return once(memo, _pantograph_key(case), (case["pantograph"],), lambda: _pantograph(case))


def _pantograph_key(case: dict) -> tuple:
    return ("pantograph", case.get("speed_kmh", 0.0))


class Taken:
    """A run's view of the memo of its grid's checks: it finds what they built and adds
    nothing (a long study runs cases that were never checked in a pass), and it takes the
    case's pantograph out (a grid's pantographs are mostly one per case, each used once)."""

    def __init__(self, memo: dict):
        self.memo = memo

    def get(self, key):
        return self.memo.get(key)

    def __setitem__(self, key, value):
        pass

    def forget_pantograph(self, case: dict) -> None:
        self.memo.pop((*_pantograph_key(case), id(case["pantograph"])), None)


def _pantograph(case: dict) -> PantographParams:
    p = {k: v for k, v in case["pantograph"].items() if k != "provenance" and v is not None}
    aero = aero_from_dict(p)
    for k in AERO_KEYS.intersection(p):
        del p[k]
    if "masses" in p:
        raise ParameterError("pantograph.masses", p["masses"], "the 1-dof stiffness models take the 2-dof "
                             "pantograph (m1 c1 k1 m2 c2 k2 F2); a mass chain needs model=FE")
    check_keys("pantograph", p, _pantograph_keys())
    V = float(case.get("speed_kmh", 0.0))
    p["F1"] = float(p.get("F1", 0.0)) + aero["head"].force(V)
    p["F2"] = float(p["F2"]) + aero["frame"].force(V) if "F2" in p else None
    return PantographParams(**p).validate()


def catenary_dynamics(case: dict, memo: dict | None = None) -> CatenaryDynamics:
    def build():
        d = case["catenary"].get("dynamics", {})
        check_keys("catenary.dynamics", d, _fields(CatenaryDynamics))
        return CatenaryDynamics(**d).validate()

    return once(memo, ("catenary.dynamics",), (case["catenary"],), build)


def contact(case: dict, memo: dict | None = None):
    """The contact model object; only the parameters its class declares are passed."""
    def build():
        c = case["contact"]
        name = c["name"]
        if name not in contact_models.MODELS:
            raise ParameterError("contact.name", name,
                                 f"unknown contact model; choose one of {sorted(contact_models.MODELS)}")
        declared = _fields(contact_models.MODELS[name]) - {"name", "code", "unilateral"}
        return contact_models.contact_model(name, **{k: v for k, v in c.items() if k in declared})

    return once(memo, ("contact",), (case["contact"],), build)


def needs_catenary(stiffness: dict) -> bool:
    if stiffness["name"] == "nonsmooth":
        return True
    if stiffness["name"] == "smooth":
        given = (stiffness.get("k_max") is not None and stiffness.get("k_min") is not None) or (
            stiffness.get("k0") is not None and stiffness.get("alpha") is not None)
        return not given
    return False


def _statics_catenary(case: dict) -> dict:
    """The catenary data the nested-Newton statics read (FE-only data left out)."""
    return {k: v for k, v in case["catenary"].items() if k not in ("provenance", "dynamics", "damping")}


def table_key(case: dict) -> str:
    st = {k: v for k, v in case["stiffness"].items() if k in ("load", "points", "span_index")}
    return digest({"catenary": _statics_catenary(case), "stiffness": st})


def profile_key(case: dict) -> str:
    """Hash of what the stiffness profile depends on."""
    st = case["stiffness"]
    deps = {"stiffness": st, "span": case["catenary"]["span"]}
    if needs_catenary(st):
        deps["catenary"] = _statics_catenary(case)
    return digest(deps)


def table_name(case: dict) -> str:
    """The name of the case's nonsmooth table in a cache."""
    return f"stiffness_table_{table_key(case)}"


def nonsmooth_table(case: dict):
    """The nonsmooth stiffness table of the case's catenary (the nested Newton of Table 1)."""
    st = case["stiffness"]
    points = st.get("points", 501)
    points = int(points) if isinstance(points, (int, float)) and float(points).is_integer() else list(points)
    return stiffness_table(catenary_params(case), load=float(st.get("load", 100.0)), points=points,
                           span_index=st.get("span_index"))


def cached_nonsmooth_table(case: dict, cache):
    """:func:`nonsmooth_table` read from ``cache`` (a store's, :func:`catstudy.framework.sweep.context_for`;
    None: computed), or computed and kept there for the sweeps on that catenary."""
    stored = cache.get(table_name(case)) if cache is not None else None
    if stored is not None:
        return _table_of(stored)
    table = nonsmooth_table(case)
    if cache is not None:
        cache.put(table_name(case), _arrays_of(table))
    return table


def _arrays_of(table) -> dict:
    return {"x": table.x, "k": table.k, "span": np.array(table.span), "load": np.array(table.load),
            "newton_iterations": table.newton_iterations, "n_slack": table.n_slack}


def _table_of(arrays: dict):
    from ..catenary.statics import StiffnessTable

    return StiffnessTable(np.asarray(arrays["x"]), np.asarray(arrays["k"]), float(arrays["span"]),
                          float(arrays["load"]), np.asarray(arrays["newton_iterations"]), np.asarray(arrays["n_slack"]))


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


def system(case: dict, profile: StiffnessProfile, memo: dict | None = None) -> System:
    """The case's System (``memo``: see :func:`once`)."""
    return System(pantograph_params(case, memo), profile, contact(case, memo), catenary_dynamics(case, memo)).validate()


def settings(case: dict, record: bool = False, memo: dict | None = None) -> SimulationSettings:
    def build():
        sim = case["simulation"]
        return SimulationSettings(speed_kmh=float(case["speed_kmh"]), spans=sim["spans"],
                                  transient_spans=sim["transient_spans"], dt=float(case["solver"]["dt"]),
                                  record=record, lowpass_hz=sim.get("lowpass_hz")).validate()

    return once(memo, ("settings", case["speed_kmh"], record), (case["simulation"], case["solver"]), build)


def validate_case(case: dict, memo: dict | None = None) -> None:
    """Every value check of a 1-dof case that needs no computation (raises ParameterError);
    ``memo``: see :func:`once`."""
    st = case["stiffness"]
    if st["name"] not in STIFFNESS_CODE:
        raise ParameterError("stiffness.name", st["name"], f"must be one of {sorted(STIFFNESS_CODE)}")
    if needs_catenary(st):
        catenary_params(case, memo)
    else:
        s = case["catenary"]["span"]
        if not (isinstance(s, (int, float)) and s > 0):
            raise ParameterError("catenary.span", s, "must be a positive number")
    pantograph_params(case, memo)
    catenary_dynamics(case, memo)
    contact(case, memo)
    settings(case, memo=memo)
    if needs_catenary(st):
        load = st.get("load", 100.0)
        if not (isinstance(load, (int, float)) and np.isfinite(load) and load != 0):
            raise ParameterError("stiffness.load", load, "must be a non-zero force [N]")


def check_runnable(case: dict, profile: StiffnessProfile, memo: dict | None = None) -> None:
    """The checks that need the stiffness profile (RK4 stability of the case's dt), made for
    every case of a grid before the first one runs (``memo``: see :func:`once`)."""
    if case["solver"]["name"] != "rk4":
        return
    dt_max = rk4_dt_limit(system(case, profile, memo))
    dt = float(case["solver"]["dt"])
    if dt > dt_max:
        raise ParameterError("solver.dt", dt, f"exceeds the RK4 stability limit {dt_max:.3e} s of the case "
                                              f"{case['model']} at {case['speed_kmh']:g} km/h")


def wave_speed_kmh(case: dict) -> float:
    """Contact-wire wave speed c = sqrt(T / rho) [km/h]."""
    cw = case["catenary"]["contact_wire"]
    return 3.6 * math.sqrt(float(cw["tension"]) / float(cw["linear_mass"]))


def wave_speed_columns(case: dict) -> dict:
    c = wave_speed_kmh(case)
    return {"wave_speed_kmh": c, "speed_ratio_V_c": float(case["speed_kmh"]) / c}


FE_ONLY = {"stitch_wire": "catenary.stitch_wire", "height_errors": "catenary.contact_wire.height_errors",
           "height_profile": "catenary.contact_wire.height_profile", "overlap": "catenary.overlap"}


def no_fe_only_keys(case: dict) -> None:
    """A stitch wire or an irregular wire would be silently ignored by a stiffness profile:
    refused instead (they need model=FE)."""
    cat = case["catenary"]
    given = {"stitch_wire": (cat.get("stitch_wire") or {}).get("length"),
             "height_errors": (cat.get("contact_wire") or {}).get("height_errors"),
             "height_profile": given_entries((cat.get("contact_wire") or {}).get("height_profile")),
             "overlap": (cat.get("overlap") or {}).get("n_spans")}
    for name, value in given.items():
        if value not in (None, 0, 0.0):
            raise ParameterError(FE_ONLY[name], value, f"needs model=FE: the 1-dof model {case['model']} takes the "
                                 "catenary as a stiffness profile of a regular line")


def one_pantograph(case: dict) -> None:
    """A 1-dof stiffness model has no waves: several pantographs on it would not interact,
    so a case that asks for them is refused rather than run as one."""
    positions = list((case.get("simulation") or {}).get("pantograph_positions_m") or [0.0])
    n_listed = len(case.get("pantographs") or [])
    for key, value, n in (("simulation.pantograph_positions_m", positions, len(positions)),
                          ("pantographs", n_listed, n_listed)):
        if n > 1:
            raise ParameterError(key, value, f"several pantographs need model=FE: the 1-dof model {case['model']} has no "
                                             "waves, so its pantographs would not interact (run each one alone)")


def stiffness_tables(context) -> dict:
    """The nonsmooth tables (by table key) that :meth:`OneDofFamily.prepare_shared` last
    computed in ``context``."""
    return context.memo.get("stiffness_tables", {})


def profile_arrays(profile: StiffnessProfile) -> tuple:
    """The profile as plain arrays (what is shipped to workers)."""
    return (profile.x, profile.k, profile.period, profile.label)


def profile_from_arrays(entry) -> StiffnessProfile:
    x, k, period, label = entry
    return StiffnessProfile(np.asarray(x), np.asarray(k), period, label)


def _run_rk4(system_, settings_, case):
    from ..dynamics.simulate import simulate

    return simulate(system_, settings_)


def _run_reference(system_, settings_, case):
    from ..dynamics.reference import simulate_reference

    return simulate_reference(system_, settings_, rtol=case["solver"]["rtol"], atol=case["solver"]["atol"])


class OneDofFamily(ModelFamily):
    """The paper's 1-dof stiffness models (SSNC, SSWC, NSNC, NSWC, ... and NSPC with penalty)."""

    name = "1dof"
    sweep_figures = False
    releases_gil = True  # the compiled RK4 kernel is nogil
    stiffness_codes = STIFFNESS_CODE
    contacts = tuple(sorted(contact_models.MODELS))
    solvers = ("rk4", "reference")
    runners = {"rk4": _run_rk4, "reference": _run_reference}

    def _overridden(self, name: str) -> bool:
        """A subclass's own plain ``name`` (validate, shared_key, check), which the grid forms then call."""
        return getattr(type(self), name) is not getattr(OneDofFamily, name)

    def validate(self, case):
        self._validate(case, None)

    def validate_in_grid(self, case, memo):
        if self._overridden("validate"):
            return self.validate(case)
        self._validate(case, memo)

    def _validate(self, case, memo):
        if case["solver"]["name"] == "newmark":
            raise ParameterError("solver.name", "newmark", "Newmark integrates the FE model (model=FE) only")
        super().validate(case)
        validate_case(case, memo)
        one_pantograph(case)
        no_fe_only_keys(case)

    def shared_key(self, case):
        return profile_key(case)

    def shared_key_in_grid(self, case, memo):
        if self._overridden("shared_key"):
            return self.shared_key(case)
        return once(memo, ("profile_key",), (case["stiffness"], case["catenary"]), lambda: profile_key(case))

    def prepare_shared(self, cases, context):
        """Stiffness profiles as plain arrays; each catenary's nonsmooth table computed once
        (and shared by its smooth fit)."""
        tables, profiles, memo = {}, {}, {}
        for c in cases:
            key = self.shared_key_in_grid(c, memo)
            if key in profiles:
                continue
            table = None
            if needs_catenary(c["stiffness"]):
                tkey = table_key(c)
                if tkey not in tables:
                    tables[tkey] = self._table(c, context)
                table = tables[tkey]
            profiles[key] = profile_arrays(stiffness_profile(c, table)[0])
        context.memo["stiffness_tables"] = tables
        return profiles

    @staticmethod
    def _table(case, context):
        """The case's table from the cache (read only), else computed and kept for warm_up to save."""
        stored = context.cache.get(table_name(case)) if context.cache is not None else None
        if stored is not None:
            return _table_of(stored)
        table = nonsmooth_table(case)
        context.memo.setdefault("tables_to_save", {})[table_name(case)] = _arrays_of(table)
        return table

    def check(self, case, shared):
        check_runnable(case, profile_from_arrays(shared))

    def check_in_grid(self, case, shared, memo):
        if self._overridden("check"):
            return self.check(case, shared)
        check_runnable(case, once(memo, ("profile",), (shared,), lambda: profile_from_arrays(shared)), memo)

    def warnings(self, cases):
        fast = [c for c in cases if c["speed_kmh"] > V_C_LIMIT * wave_speed_kmh(c)]
        if not fast:
            return []
        c = wave_speed_kmh(fast[0])
        return [f"{len(fast)} case(s) of a 1-dof stiffness model run above 0.7 c (contact-wire wave speed "
                f"c = {c:.0f} km/h, 0.7 c = {0.7 * c:.0f} km/h): a massless spring has no waves and cannot "
                "represent that regime"]

    def label_columns(self, case):
        model = contact_models.MODELS[case["contact"]["name"]]  # a class constant: no model to build per row
        return {**super().label_columns(case), "contact_unilateral": bool(getattr(model, "unilateral", True))}

    def warm_up(self, cases, context):
        """Save the tables prepare_shared computed; one tiny run per contact model of
        ``cases`` loads its kernel specialisation."""
        from ..dynamics.simulate import simulate

        for name, arrays in context.memo.pop("tables_to_save", {}).items():
            if context.cache is not None:
                context.cache.put(name, arrays)
        done, memo = set(), grid_memo(context, self)
        for c in cases:
            model = contact(c, memo)
            key = (model.name, catenary_dynamics(c, memo).kind)
            if key in done or c["solver"]["name"] != "rk4":
                continue
            done.add(key)
            s = System(PantographParams(6.5, 120, 39000, 8.5, 30, 0, 54), StiffnessProfile.constant(3000.0, 50.0),
                       model, catenary_dynamics(c, memo))
            simulate(s, SimulationSettings(400.0, spans=1, transient_spans=0, dt=1e-4))

    def cost(self, case):
        return step_counts(settings(case), float(case["catenary"]["span"]))[0]

    def run(self, case, shared, context, record=False):
        key = ("profile", id(shared))  # one StiffnessProfile per shared table and process run
        profile = context.memo.get(key)
        if profile is None or profile[0] is not shared:
            if len(context.memo) > 64:
                context.memo.clear()
            profile = context.memo[key] = (shared, profile_from_arrays(shared))
        taken = Taken(grid_memo(context, self))  # what the checks built, in this process
        system_ = system(case, profile[1], taken)
        taken.forget_pantograph(case)
        res = self.runners[case["solver"]["name"]](system_, settings(case, record, taken), case)
        stats = {**res.stats, **wave_speed_columns(case)}
        return CaseRun([stats], int(res.steps), res.timeseries() if record else None, res)

    def draw(self, run, case, out_dir):
        from pathlib import Path

        from ..plotting import force_history

        _, i0 = step_counts(settings(case), float(case["catenary"]["span"]))
        r = run.result
        return force_history(r.t[i0:], r.force[i0:], Path(out_dir) / "force.png",
                             f"{case['model']} at {case['speed_kmh']:g} km/h: contact force (steady window)")

    def describe(self, case, row):
        return super().describe(case, row) + f" losses={row['n_losses']} loss_fraction={row['loss_fraction']:.4f}"

    def columns(self, case):
        from ..dynamics.simulate import window_statistics

        base = set(window_statistics(np.ones(2), np.ones(2))) | {"wave_speed_kmh", "speed_ratio_V_c"}
        if not (case.get("simulation") or {}).get("lowpass_hz"):
            return base
        return base | {k[:-2] + "_lp_N" for k in base if k.startswith("f_") and k.endswith("_N")}
