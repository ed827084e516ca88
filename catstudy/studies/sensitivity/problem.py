"""The sensitivity problem as plain data: parameters (config keys with a distribution and a
unit), method, sample size, seed and outputs; validated against the case config before
any work, and identified by a hash of what defines its sample set."""
from __future__ import annotations

import numbers
from dataclasses import dataclass
from importlib.metadata import version

import numpy as np

from ...errors import ParameterError
from ...framework import grid
from ...framework.names import RENAMED
from ...hashing import digest
from ...models import family_of, refuse_withheld

METHODS = ("sobol", "morris")
#: distribution -> the spec keys it takes, in SALib's bounds order
DISTS = {"unif": ("low", "high"), "logunif": ("low", "high"), "triang": ("low", "high", "peak"),
         "norm": ("mean", "sd"), "truncnorm": ("low", "high", "mean", "sd"), "lognorm": ("mean", "sd")}
SPEC_KEYS = {"low", "high", "relative", "dist", "mean", "sd", "peak", "unit"}
KEYS = {"method", "n", "seed", "parameters", "outputs", "speeds_kmh", "calc_second_order", "num_resamples",
        "conf_level", "num_levels", "design_rules", "page"}
#: derived outputs: name -> (numerator column, denominator column)
RATIOS = {"cv": ("f_std_N", "f_mean_N"), "cv_lp": ("f_std_lp_N", "f_mean_lp_N")}
@dataclass(frozen=True)
class Parameter:
    name: str  #: config key, e.g. pantograph.m1
    dist: str  #: a key of DISTS
    bounds: tuple  #: SALib bounds of the distribution (values in the parameter's unit)
    unit: str  #: SI unit, e.g. kg, N_per_m


@dataclass(frozen=True)
class Problem:
    parameters: tuple
    method: str
    n: int  #: Sobol: base sample N (N (2D + 2) runs per case with second order); Morris: trajectories
    seed: int
    outputs: tuple
    speeds_kmh: tuple  #: [km/h]
    calc_second_order: bool = True
    num_resamples: int = 200  #: bootstrap resamples of the confidence intervals
    conf_level: float = 0.95
    num_levels: int = 4  #: Morris grid levels

    @property
    def names(self) -> list[str]:
        return [p.name for p in self.parameters]

    def salib(self) -> dict:
        """SALib's problem dict."""
        return {"num_vars": len(self.parameters), "names": self.names,
                "bounds": [list(p.bounds) for p in self.parameters], "dists": [p.dist for p in self.parameters]}

    def definition(self) -> dict:
        """What defines the sample set (and so the analysis): hashed into :attr:`key`."""
        return {"parameters": [[p.name, p.dist, list(p.bounds)] for p in self.parameters], "method": self.method,
                "n": self.n, "seed": self.seed, "calc_second_order": self.calc_second_order,
                "num_levels": self.num_levels if self.method == "morris" else None,
                "salib_version": version("SALib")}

    @property
    def key(self) -> str:
        """16-hex hash of :meth:`definition`."""
        return digest(self.definition())


def _fail(key: str, value, reason: str):
    raise ParameterError(f"sensitivity.{key}", value, reason)


def _is_spec(d) -> bool:
    return isinstance(d, dict) and bool(d) and set(d) <= SPEC_KEYS


def flatten_parameters(params: dict, prefix: str = "") -> dict:
    """Nested or dotted parameter specs -> {config key: spec} (a spec is a dict of SPEC_KEYS)."""
    out = {}
    for k, v in params.items():
        key = f"{prefix}{k}"
        if _is_spec(v):
            out[key] = v
        elif isinstance(v, dict) and v:
            out.update(flatten_parameters(v, key + "."))
        else:
            _fail(f"parameters.{key}", v, f"needs a spec with keys from {sorted(SPEC_KEYS)}")
    return out


def base_value(case: dict, name: str):
    """The case config's value at ``name`` (``a.b.2`` reads element 2 of list a.b)."""
    node = case
    for part in name.split("."):
        if isinstance(node, dict) and part in node:
            node = node[part]
        elif isinstance(node, list) and part.isdigit() and int(part) < len(node):
            node = node[int(part)]
        else:
            _fail(f"parameters.{name}", None, "is not a parameter of the case config")
    if not isinstance(node, numbers.Real) or isinstance(node, bool):
        _fail(f"parameters.{name}", node, "is not a numeric parameter of the case config")
    return float(node)


def _number(key, v):
    if not isinstance(v, numbers.Real) or isinstance(v, bool) or v != v or abs(v) == float("inf"):
        _fail(key, v, "must be a finite number")
    return float(v)


def _unit(name: str) -> str:
    parts = [p for p in name.split(".") if not p.isdigit()]
    return grid.UNITS.get(".".join(parts[-2:])) or grid.UNITS.get(parts[-1], "")


def parameter(name: str, spec: dict, case: dict, method: str) -> Parameter:
    key = f"parameters.{name}"
    base = base_value(case, name)
    dist = spec.get("dist", "unif")
    if dist not in DISTS:
        _fail(f"{key}.dist", dist, f"choose one of {sorted(DISTS)}")
    if "relative" in spec:
        r = _number(f"{key}.relative", spec["relative"])
        if not 0 < r < 1:
            _fail(f"{key}.relative", r, "must be a fraction in (0, 1), e.g. 0.3 for +-30 %")
        if base == 0:
            _fail(f"{key}.relative", r, f"the base value of {name} is 0: a relative range of 0 is empty "
                                        "(give low and high)")
        if dist not in ("unif", "logunif"):
            _fail(f"{key}.relative", r, "a relative range sets uniform bounds (dist unif or logunif)")
        lo, hi = sorted((base * (1 - r), base * (1 + r)))
        spec = {**spec, "low": lo, "high": hi}
    missing = [k for k in DISTS[dist] if k not in spec]
    if missing:
        _fail(f"{key}.{missing[0]}", None, f"a {dist} distribution needs {', '.join(DISTS[dist])}")
    b = {k: _number(f"{key}.{k}", spec[k]) for k in DISTS[dist]}
    if "low" in b and not b["low"] < b["high"]:
        _fail(f"{key}.low", b["low"], f"must be below high={b['high']}")
    if dist == "logunif" and b["low"] <= 0:
        _fail(f"{key}.low", b["low"], "a log-uniform distribution needs low > 0")
    if "sd" in b and b["sd"] <= 0:
        _fail(f"{key}.sd", b["sd"], "must be positive")
    if "peak" in b and not 0 <= b["peak"] < 1:
        _fail(f"{key}.peak", b["peak"], "is the peak's fraction of the width, in [0, 1)")
    if method == "morris" and dist in ("norm", "lognorm"):
        _fail(f"{key}.dist", dist, "Morris samples the 0 and 1 quantiles: use a bounded distribution")
    return Parameter(name, dist, tuple(b[k] for k in DISTS[dist]), str(spec.get("unit") or _unit(name)))


def check_outputs(outputs, cfg: dict, case: dict) -> tuple:
    """The outputs, each a statistics column of the case's model (or a ratio in RATIOS)."""
    if isinstance(outputs, str):
        outputs = [outputs]
    if not outputs:
        _fail("outputs", outputs, "name at least one output column")
    family = family_of(case)
    columns = family.columns(case)
    known = columns | {k for k, cols in RATIOS.items() if set(cols) <= columns}
    for o in outputs:
        if o in known:
            continue
        if o in RENAMED:
            _fail("outputs", o, f"is now called {RENAMED[o]} (catstudy.framework.names.RENAMED)")
        filtered = {**case, "simulation": {**(case.get("simulation") or {}), "lowpass_hz": 20.0}}
        if o in family.columns(filtered) | set(RATIOS):
            _fail("outputs", o, "a 0-20 Hz output needs simulation.lowpass_hz (e.g. 20)")
        _fail("outputs", o, f"unknown output of the {family.name} model {case['model']}; choose from "
                            f"{', '.join(sorted(known))}")
    refuse_withheld(case, {f"sensitivity.outputs {o}": RATIOS.get(o, (o,)) for o in outputs})
    return tuple(outputs)


def _int(key, v, low):
    if not isinstance(v, numbers.Integral) or isinstance(v, bool) or v < low:
        _fail(key, v, f"must be an integer >= {low}")
    return int(v)


def problem_of(cfg: dict) -> Problem:
    """The validated problem of ``cfg['sensitivity']`` (raises ParameterError)."""
    s = cfg.get("sensitivity") or {}
    unknown = sorted(set(s) - KEYS)
    if unknown:
        _fail(unknown[0], s[unknown[0]], f"unknown key; sensitivity takes {', '.join(sorted(KEYS))}")
    method = s.get("method", "sobol")
    if method not in METHODS:
        _fail("method", method, f"choose one of {', '.join(METHODS)}")
    n = _int("n", s.get("n"), 2)
    if method == "sobol" and n & (n - 1):
        _fail("n", n, "Sobol sampling needs a power of 2 (its balance properties)")
    flat = flatten_parameters(s.get("parameters") or {})
    if not flat:
        _fail("parameters", s.get("parameters"), "name at least one parameter")
    if cfg.get("grid"):
        raise ParameterError("grid", cfg["grid"], "a sensitivity run builds its own grid from sensitivity.parameters")
    case = grid.base_case(cfg)
    params = tuple(parameter(k, v, case, method) for k, v in flat.items())
    speeds = s.get("speeds_kmh") or cfg.get("speeds_kmh") or []
    if not speeds:
        _fail("speeds_kmh", speeds, "needs at least one speed [km/h]")
    conf = _number("conf_level", s.get("conf_level", 0.95))
    if not 0 < conf < 1:
        _fail("conf_level", conf, "must be in (0, 1)")
    for key in ("design_rules", "page"):
        if not isinstance(s.get(key, False), bool):
            _fail(key, s[key], "must be true or false")
    levels = _int("num_levels", s.get("num_levels", 4), 2)
    if levels % 2:
        _fail("num_levels", levels, "Morris needs an even number of levels")
    return Problem(params, method, n, _int("seed", s.get("seed", 0), 0), check_outputs(s.get("outputs"), cfg, case),
                   tuple(float(_number("speeds_kmh", v)) for v in speeds),
                   bool(s.get("calc_second_order", True)), _int("num_resamples", s.get("num_resamples", 200), 1),
                   conf, levels)
