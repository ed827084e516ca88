"""Acceptance criteria for current collection (TSI Energy / EN 50367) applied to the
statistics of one run or of a stored sweep. Pure functions, numpy only.

Criteria (one ``passes_<name>`` each; the config group is ``assessment``), as TSI Energy
(Reg. (EU) 1301/2014, consolidated 28.09.2023) 4.2.11-4.2.12 states them:

- ``mean_force``: Fm_min(v) <= f_mean_lp_N <= Fm_max(v), Fm(v) = a v^2 + b [N], v [km/h]; the
  curves apply up to 360 km/h (TSI 4.2.11): beyond, the criterion is not assessed (None) and
  :func:`describe` says so;
- ``sigma``:      f_std_lp_N <= sigma_max_ratio * f_mean_lp_N (sigma_max = 0.3 Fm);
- ``stat_min``:   f_mean_lp_N - 3 f_std_lp_N > statistical_min_N (strict);
- ``loss``:       100 * loss_fraction <= the NQ limit of the speed band: v >= 250 km/h,
  160 < v < 250 km/h (AC and DC differ), v <= 160 km/h (contact loss of the model stands in
  for the measured percentage of arcing NQ);
- ``uplift``:     s0_mm <= steady-arm uplift space / factor (space 2 S0 -> S0 <= space/2), S0 by its
  definition (TSI 4.2.12 note 2): the uplift at a steady arm with at least two pantographs at
  the upper limit of Fm at the OCL design speed. It is the run that ``catstudy assess`` makes
  (``s0_run``: pantographs, design speed, spacing, by default the TSI 4.2.13 design spacing of
  :func:`design_spacing_m`); a row without ``s0_mm`` leaves the criterion unassessed, never
  judged on the uplift of whatever run is at hand;
- ``fmax``:       f_max_lp_N <= fmax_rigid_limit_N (350 N: at rigid components such as section
  insulators the contact force can reach up to 350 N, TSI 4.2.12 note 3; a ceiling);
- ``wave_speed``: speed_ratio_V_c <= speed_ratio_max (EN 50119: V <= 0.7 c).

Also reported, not a criterion (the TSI says "usually"): ``fmax_within_statistical`` =
f_max_lp_N <= Fm + 3 sigma (``f_stat_max_lp_N``).

Each criterion is True, False or None. None means "not assessed": an input statistic is
missing or NaN, the config leaves the limit null, or the speed lies outside the band's range.
``passes`` is the three-valued AND: False if any criterion is False, else None if any is
None, else True. The numbers behind every verdict are returned with it (NUMBERS, each
criterion's margin among them: how far inside its limit the value lies, negative outside) and
:func:`describe` turns them into one line per criterion, e.g. ``passes_sigma: σ 57.7 N >
0.3 Fm = 49.0 N``; :func:`criterion_rows` into value, limit and margin per criterion. A limit
whose ``sources:`` entry says ``verified: false`` is named with its verdict ("Fm band not
verified", :attr:`Criteria.unverified`); a criterion not assessed names the key or the statistic
that would let it be.

The values and their sources live in ``conf/assessment/<system>.yaml`` (``sources:``); the
EN 50367 Fm curves are still marked unverified there, see ``experiments/assessment_sources.md``.
"""
from __future__ import annotations

import math
from dataclasses import dataclass, fields
from typing import Mapping, Optional

import numpy as np

from .errors import ParameterError

CRITERIA = ("mean_force", "sigma", "stat_min", "loss", "uplift", "fmax", "wave_speed")
#: the numbers behind the verdicts (value and limit of each criterion), floats, NaN: not known
#: (a statistic keeps its own name: f_mean_lp_N is Fm, f_std_lp_N sigma, f_stat_min_lp_N Fm - 3 sigma,
#: f_max_lp_N Fmax, f_stat_max_lp_N Fm + 3 sigma, speed_ratio_V_c V/c; no copy under a second name)
NUMBERS = ("speed_kmh", "f_mean_lp_N", "fm_target_min_N", "fm_target_max_N", "fm_speed_max_kmh",
           "f_std_lp_N", "sigma_limit_N", "sigma_ratio", "sigma_max_ratio",
           "f_stat_min_lp_N", "stat_min_limit_N", "loss_percent", "loss_limit_percent",
           "s0_mm", "uplift_limit_mm", "f_max_lp_N", "fmax_rigid_limit_N", "f_stat_max_lp_N",
           "speed_ratio_V_c", "speed_ratio_max", *("fm_margin_N", "sigma_ratio_margin", "stat_min_margin_N",
                                                 "loss_margin_percent", "uplift_margin_mm", "fmax_margin_N",
                                                 "speed_ratio_margin"))
#: the margin of each criterion (limit minus value, the distance inside the band for mean_force):
#: >= 0 where it passes (> 0 for the strict stat_min), < 0 where it fails
MARGINS = dict(zip(CRITERIA, ("fm_margin_N", "sigma_ratio_margin", "stat_min_margin_N", "loss_margin_percent",
                              "uplift_margin_mm", "fmax_margin_N", "speed_ratio_margin")))
#: what each criterion's limit is called when it is flagged "not verified"
LIMIT_NAMES = {"mean_force": "Fm band", "sigma": "σ limit", "stat_min": "Fm − 3σ limit", "loss": "NQ limit",
               "uplift": "steady-arm uplift space", "fmax": "Fmax limit", "wave_speed": "V/c limit"}
#: the criterion each ``sources:`` entry of an assessment config stands behind (system: none)
SOURCE_CRITERIA = {"system": None, "mean_force": "mean_force", "mean_force_speed_range": "mean_force",
                   "sigma_max_ratio": "sigma", "statistical_min_N": "stat_min", "loss": "loss",
                   "steady_arm_uplift": "uplift", "s0_run": "uplift", "fmax_rigid_limit_N": "fmax",
                   "speed_ratio_max": "wave_speed"}
_META = {"name", "system", "voltage_V", "frequency_Hz", "sources", "note"}
_SECTIONS = {
    "mean_force": ("speed_min_kmh", "speed_max_kmh", "lower_a_N_per_kmh2", "lower_b_N",
                   "upper_a_N_per_kmh2", "upper_b_N"),
    "loss": ("low_speed_kmh", "high_speed_kmh", "max_percent_low", "max_percent_mid", "max_percent_high"),
    "steady_arm_uplift": ("space_mm", "factor"),
    "s0_run": ("pantographs", "spacing_m"),
}
_SCALARS = ("sigma_max_ratio", "statistical_min_N", "speed_ratio_max", "fmax_rigid_limit_N")
_NQ_BANDS = "three NQ speed bands, TSI Table 4.2.12"
_REPLACED = {"loss.speed_threshold_kmh": ("assessment.loss.low_speed_kmh", _NQ_BANDS),
             "loss.max_percent_above": ("assessment.loss.max_percent_mid and assessment.loss.max_percent_high", _NQ_BANDS),
             "loss.max_percent_at_or_below": ("assessment.loss.max_percent_low", _NQ_BANDS),
             "s0_run.design_speed_kmh": ("catenary.design_speed_kmh", "the design speed is the line's")}


@dataclass(frozen=True)
class Criteria:
    """One system's acceptance limits. Forces [N], speeds [km/h], lengths [mm]. A None limit
    leaves its criterion unassessed (None)."""

    name: str
    system: str  # "AC" or "DC"
    voltage_V: Optional[float] = None
    fm_speed_min_kmh: float = 0.0
    fm_speed_max_kmh: float = math.inf
    fm_lower_a_N_per_kmh2: Optional[float] = None
    fm_lower_b_N: Optional[float] = None
    fm_upper_a_N_per_kmh2: Optional[float] = None
    fm_upper_b_N: Optional[float] = None
    sigma_max_ratio: Optional[float] = 0.3
    statistical_min_N: Optional[float] = 0.0
    loss_low_speed_kmh: float = 160.0  #: v <= this: max_percent_low
    loss_high_speed_kmh: float = 250.0  #: v >= this: max_percent_high; in between: max_percent_mid
    loss_max_percent_low: Optional[float] = None
    loss_max_percent_mid: Optional[float] = None
    loss_max_percent_high: Optional[float] = None
    uplift_space_mm: Optional[float] = None
    uplift_factor: float = 2.0
    s0_pantographs: float = 2.0  #: pantographs of the S0 run (at least two, TSI 4.2.12 note 2)
    s0_spacing_m: Optional[float] = None  #: head spacing of the S0 run (None: design_spacing_m(design speed))
    speed_ratio_max: Optional[float] = 0.7
    fmax_rigid_limit_N: Optional[float] = 350.0
    unverified: tuple = ()  #: the criteria whose limit a ``sources:`` entry marks ``verified: false``

    def __post_init__(self):
        self.validate()

    def validate(self) -> None:
        """Raise ParameterError("assessment.<key>", value, reason) on the first bad value."""
        if self.system not in ("AC", "DC"):
            raise ParameterError("assessment.system", self.system, "must be 'AC' or 'DC'")
        if self.voltage_V is not None:
            _finite("assessment.voltage_V", self.voltage_V, positive=True)
        _finite("assessment.mean_force.speed_min_kmh", self.fm_speed_min_kmh, nonneg=True)
        lo, hi = self.fm_speed_min_kmh, self.fm_speed_max_kmh
        if not (isinstance(hi, (int, float)) and hi > lo):
            raise ParameterError("assessment.mean_force.speed_max_kmh", hi,
                                 f"must be a speed [km/h] above speed_min_kmh={lo}")
        band = (self.fm_lower_a_N_per_kmh2, self.fm_lower_b_N,
                self.fm_upper_a_N_per_kmh2, self.fm_upper_b_N)
        names = ("lower_a_N_per_kmh2", "lower_b_N", "upper_a_N_per_kmh2", "upper_b_N")
        if any(v is None for v in band) and not all(v is None for v in band):
            k = names[[v is None for v in band].index(True)]
            raise ParameterError(f"assessment.mean_force.{k}", None,
                                 "the band needs all four coefficients or none")
        if band[0] is not None:
            for k, v in zip(names, band):
                _finite(f"assessment.mean_force.{k}", v)
            for v in (lo, min(hi, 1e4)):  # the gap (da v^2 + db) is monotone in v^2: ends suffice
                if self.fm_band(v)[0] > self.fm_band(v)[1]:
                    raise ParameterError("assessment.mean_force.upper_b_N", self.fm_upper_b_N,
                                         f"upper curve lies below the lower one at {v} km/h")
        if self.sigma_max_ratio is not None:
            _finite("assessment.sigma_max_ratio", self.sigma_max_ratio, positive=True)
            if self.sigma_max_ratio > 1.0:
                raise ParameterError("assessment.sigma_max_ratio", self.sigma_max_ratio,
                                     "must lie in (0, 1]")
        if self.statistical_min_N is not None:
            _finite("assessment.statistical_min_N", self.statistical_min_N)
        _finite("assessment.loss.low_speed_kmh", self.loss_low_speed_kmh, nonneg=True)
        _finite("assessment.loss.high_speed_kmh", self.loss_high_speed_kmh, nonneg=True)
        if not self.loss_high_speed_kmh > self.loss_low_speed_kmh:
            raise ParameterError("assessment.loss.high_speed_kmh", self.loss_high_speed_kmh,
                                 f"must exceed loss.low_speed_kmh={self.loss_low_speed_kmh} km/h")
        for key in ("max_percent_low", "max_percent_mid", "max_percent_high"):
            v = getattr(self, f"loss_{key}")
            if v is not None:
                _finite(f"assessment.loss.{key}", v, nonneg=True)
                if v > 100.0:
                    raise ParameterError(f"assessment.loss.{key}", v, "a percentage: 0..100")
        if self.uplift_space_mm is not None:
            _finite("assessment.steady_arm_uplift.space_mm", self.uplift_space_mm, positive=True)
        _finite("assessment.steady_arm_uplift.factor", self.uplift_factor, positive=True)
        n = self.s0_pantographs
        if not (isinstance(n, (int, float)) and not isinstance(n, bool) and float(n).is_integer() and n >= 2):
            raise ParameterError("assessment.s0_run.pantographs", n, "must be an integer >= 2 (TSI 4.2.12 note 2: at "
                                 "least two pantographs operating simultaneously)")
        if self.s0_spacing_m is not None:
            _finite("assessment.s0_run.spacing_m", self.s0_spacing_m, positive=True)
        if not set(self.unverified) <= set(CRITERIA):
            raise ParameterError("assessment.sources", list(self.unverified), f"names criteria outside {list(CRITERIA)}")
        if self.uplift_factor < 1.0:
            raise ParameterError("assessment.steady_arm_uplift.factor", self.uplift_factor,
                                 "must be >= 1 (space = factor * S0)")
        if self.speed_ratio_max is not None:
            _finite("assessment.speed_ratio_max", self.speed_ratio_max, positive=True)
            if self.speed_ratio_max > 1.0:
                raise ParameterError("assessment.speed_ratio_max", self.speed_ratio_max,
                                     "must lie in (0, 1]")
        if self.fmax_rigid_limit_N is not None:
            _finite("assessment.fmax_rigid_limit_N", self.fmax_rigid_limit_N, positive=True)

    def has_band(self) -> bool:
        return self.fm_lower_a_N_per_kmh2 is not None

    def fm_band(self, speed_kmh):
        """(Fm_min, Fm_max) [N] at speed [km/h]; NaN outside the valid speed range or if the
        config gives no band."""
        v = np.asarray(speed_kmh, dtype=float)
        if not self.has_band():
            nan = np.full(v.shape, np.nan)
            return nan, nan.copy()
        inside = (v >= self.fm_speed_min_kmh) & (v <= self.fm_speed_max_kmh)
        lo = np.where(inside, self.fm_lower_a_N_per_kmh2 * v**2 + self.fm_lower_b_N, np.nan)
        hi = np.where(inside, self.fm_upper_a_N_per_kmh2 * v**2 + self.fm_upper_b_N, np.nan)
        return lo, hi

    def fm_target(self, speed_kmh, which: str = "upper"):
        """A target mean force [N] at speed [km/h]: the ``upper`` curve (the S0 run: pantographs
        at the upper limit of Fm), the ``lower`` one or their ``mid``dle; NaN outside the range."""
        lo, hi = self.fm_band(speed_kmh)
        if which not in ("upper", "lower", "mid"):
            raise ParameterError("assessment.target", which, "must be upper, lower or mid")
        return hi if which == "upper" else lo if which == "lower" else 0.5 * (lo + hi)

    def loss_limit_percent(self, speed_kmh):
        """Admissible contact-loss percentage [%] at speed [km/h] (TSI Table 4.2.12 NQ: v >=
        high_speed_kmh, low_speed_kmh < v < high_speed_kmh, v <= low_speed_kmh); NaN where the
        config has none."""
        v = np.asarray(speed_kmh, dtype=float)
        nan = lambda x: np.nan if x is None else x  # noqa: E731
        low, mid, high = (nan(self.loss_max_percent_low), nan(self.loss_max_percent_mid),
                          nan(self.loss_max_percent_high))
        band = np.where(v >= self.loss_high_speed_kmh, high, np.where(v > self.loss_low_speed_kmh, mid, low))
        return np.where(np.isnan(v), np.nan, band)

    @property
    def uplift_limit_mm(self) -> float:
        """Largest admissible steady-arm uplift S0 [mm] = space / factor; NaN if no space given."""
        return math.nan if self.uplift_space_mm is None else self.uplift_space_mm / self.uplift_factor


def design_spacing_m(speed_kmh: float) -> float:
    """The design spacing of two pantographs [m] at a design speed [km/h] (TSI 4.2.13 refers to
    EN 50367; the table as a national rulebook restates it, Bane NOR TRV:00597, column B:
    v >= 250 km/h 200 m, 120 < v < 250 km/h 85 m, 80 < v <= 120 km/h 15 m, v <= 80 km/h 8 m;
    not read in EN 50367 itself)."""
    v = float(speed_kmh)
    return 200.0 if v >= 250.0 else 85.0 if v > 120.0 else 15.0 if v > 80.0 else 8.0


def _finite(key, value, positive=False, nonneg=False):
    ok = isinstance(value, (int, float)) and not isinstance(value, bool) and math.isfinite(value)
    if ok and positive:
        ok = value > 0
    if ok and nonneg:
        ok = value >= 0
    if not ok:
        what = "a positive" if positive else "a non-negative" if nonneg else "a finite"
        raise ParameterError(key, value, f"must be {what} number")


def criteria_from_dict(d: Mapping) -> Criteria:
    """Criteria from an ``assessment`` config mapping (the layout of conf/assessment/*.yaml).
    Unknown keys raise ParameterError; ``note`` is documentation only, ``sources`` too but for
    its ``verified`` flags (:attr:`Criteria.unverified`)."""
    if not isinstance(d, Mapping):
        raise ParameterError("assessment", d, "must be a mapping")
    for key in d:
        if key not in _META and key not in _SECTIONS and key not in _SCALARS:
            raise ParameterError(f"assessment.{key}", d[key], "unknown key")
    for old, (new, why) in _REPLACED.items():
        section, key = old.split(".")
        if isinstance(d.get(section), Mapping) and key in d[section]:
            raise ParameterError(f"assessment.{old}", d[section][key], f"replaced by {new} ({why})")
    kw = {"name": str(d.get("name", "unnamed")), "system": d.get("system"),
          "unverified": _unverified(d.get("sources"))}
    if d.get("voltage_V") is not None:
        kw["voltage_V"] = _number(d["voltage_V"])
    prefix = {"mean_force": "fm_", "loss": "loss_", "steady_arm_uplift": "uplift_", "s0_run": "s0_"}
    for section, keys in _SECTIONS.items():
        sub = d.get(section) or {}
        if not isinstance(sub, Mapping):
            raise ParameterError(f"assessment.{section}", sub, "must be a mapping")
        for key in sub:
            if key not in keys and key not in ("source", "note"):
                raise ParameterError(f"assessment.{section}.{key}", sub[key], "unknown key")
        for key in keys:
            if key in sub:
                kw[prefix[section] + key] = _number(sub[key])
    for key in _SCALARS:
        if key in d:
            kw[key] = _number(d[key])
    names = {f.name for f in fields(Criteria)}
    return Criteria(**{k: v for k, v in kw.items() if k in names})


def _unverified(sources) -> tuple:
    """The criteria (in CRITERIA order) whose limit an entry of ``sources`` marks ``verified: false``."""
    if sources is None:
        return ()
    if not isinstance(sources, Mapping):
        raise ParameterError("assessment.sources", sources, "must be a mapping: entry -> {source, verified}")
    flagged = set()
    for key, entry in sources.items():
        verified = entry.get("verified", True) if isinstance(entry, Mapping) else None
        if not isinstance(verified, bool):
            raise ParameterError(f"assessment.sources.{key}.verified", verified, "must be true or false")
        if key not in SOURCE_CRITERIA:
            raise ParameterError(f"assessment.sources.{key}", entry, f"unknown entry; sources take {sorted(SOURCE_CRITERIA)}")
        if not verified and SOURCE_CRITERIA[key] is not None:
            flagged.add(SOURCE_CRITERIA[key])
    return tuple(k for k in CRITERIA if k in flagged)


def design_speed_kmh(catenary: Mapping) -> float:
    """The line's design speed [km/h] (``catenary.design_speed_kmh``), the speed of its S0 run
    (TSI 4.2.12 note 2: "at the OCL design speed"); never taken from the speeds a sweep ran.
    ParameterError when it is missing or not a positive speed."""
    v = _number((catenary or {}).get("design_speed_kmh"))
    if v is None:
        raise ParameterError("catenary.design_speed_kmh", None, "is not given: S0 is the uplift at the line's design "
                             "speed (TSI 4.2.12 note 2); set it, e.g. catenary.design_speed_kmh=320")
    _finite("catenary.design_speed_kmh", v, positive=True)
    return float(v)


def _number(v):
    """YAML ints become floats; None and non-numbers pass through for validate() to judge."""
    if isinstance(v, bool) or v is None:
        return v
    if isinstance(v, (int, float, np.floating, np.integer)):
        return float(v)
    if isinstance(v, str) and v.strip().lower() in ("inf", ".inf"):
        return math.inf
    return v


def _column(columns: Mapping, key: str, n: int) -> np.ndarray:
    """A float column of length n; NaN where the key is absent or a value is None."""
    if key not in columns or columns[key] is None:
        return np.full(n, np.nan)
    a = np.asarray(columns[key], dtype=object).reshape(-1)
    out = np.array([_float_or_nan(x) for x in a], dtype=float)
    if out.size == 1 and n > 1:
        out = np.full(n, out[0])
    return out


def _float_or_nan(x) -> float:
    """float(x), or NaN for None, pandas NA and anything that is not a number."""
    try:
        return float(x)
    except (TypeError, ValueError):
        return math.nan


def _verdict(ok: np.ndarray, known: np.ndarray) -> np.ndarray:
    """Object array of True / False / None from a boolean test and a 'was assessable' mask."""
    out = np.empty(ok.shape, dtype=object)
    out[:] = [bool(o) if k else None for o, k in zip(ok, known)]
    return out


def _all(verdicts) -> np.ndarray:
    """Three-valued AND over criteria, element-wise: False > None > True."""
    n = len(verdicts[0])
    out = np.empty(n, dtype=object)
    for i in range(n):
        vals = [v[i] for v in verdicts]
        out[i] = False if any(x is False for x in vals) else None if any(x is None for x in vals) else True
    return out


def assess_table(columns: Mapping, criteria: Criteria) -> dict:
    """Assess every row of a stored sweep. ``columns`` maps stat names (f_mean_lp_N,
    f_std_lp_N, f_max_lp_N, loss_fraction, s0_mm, speed_kmh, speed_ratio_V_c,
    wave_speed_kmh) to equal-length arrays. Returns ``passes_<criterion>``, ``passes`` and
    ``fmax_within_statistical`` as object arrays of True/False/None and the numbers behind
    them (NUMBERS, the margins of MARGINS among them) as float arrays (NaN: not known)."""
    lengths = {np.asarray(v, dtype=object).size for v in columns.values() if v is not None}
    n = max(lengths, default=0)
    if len(lengths - {1}) > 1:
        raise ValueError(f"assess_table: columns of different lengths {sorted(lengths)}")
    col = {k: _column(columns, k, n) for k in
           ("f_mean_lp_N", "f_std_lp_N", "f_max_lp_N", "loss_fraction", "s0_mm", "speed_kmh",
            "speed_ratio_V_c", "wave_speed_kmh")}
    fm, sd, v = col["f_mean_lp_N"], col["f_std_lp_N"], col["speed_kmh"]
    ratio = np.where(np.isnan(col["speed_ratio_V_c"]), v / col["wave_speed_kmh"], col["speed_ratio_V_c"])
    lo, hi = criteria.fm_band(v)
    const = lambda x: np.full(n, np.nan if x is None else float(x))  # noqa: E731
    sig_max, smin, rmax, frig = (const(criteria.sigma_max_ratio), const(criteria.statistical_min_N),
                                 const(criteria.speed_ratio_max), const(criteria.fmax_rigid_limit_N))
    with np.errstate(invalid="ignore", divide="ignore"):
        sigma_ratio = sd / fm
    stat_min, fmax_stat = fm - 3.0 * sd, fm + 3.0 * sd
    loss_pct = 100.0 * col["loss_fraction"]
    loss_lim = criteria.loss_limit_percent(v)
    up_lim = const(criteria.uplift_limit_mm)
    fmax = col["f_max_lp_N"]
    fin = np.isfinite
    with np.errstate(invalid="ignore"):
        verdicts = {
            "mean_force": _verdict((fm >= lo) & (fm <= hi), fin(fm) & fin(lo) & fin(hi)),
            "sigma": _verdict(sd <= sig_max * fm, fin(sd) & fin(fm) & fin(sig_max)),
            "stat_min": _verdict(stat_min > smin, fin(stat_min) & fin(smin)),
            "loss": _verdict(loss_pct <= loss_lim, fin(loss_pct) & fin(loss_lim)),
            "uplift": _verdict(col["s0_mm"] <= up_lim, fin(col["s0_mm"]) & fin(up_lim)),
            "fmax": _verdict(fmax <= frig, fin(fmax) & fin(frig)),
            "wave_speed": _verdict(ratio <= rmax, fin(ratio) & fin(rmax)),
        }
        within = _verdict(fmax <= fmax_stat, fin(fmax) & fin(fmax_stat))
    out = {f"passes_{k}": verdicts[k] for k in CRITERIA}
    out["passes"] = _all([verdicts[k] for k in CRITERIA]) if n else np.empty(0, dtype=object)
    out["fmax_within_statistical"] = within
    out.update(speed_kmh=v, f_mean_lp_N=fm, fm_target_min_N=lo, fm_target_max_N=hi,
               fm_speed_max_kmh=const(criteria.fm_speed_max_kmh if criteria.has_band() else None),
               f_std_lp_N=sd, sigma_limit_N=sig_max * fm, sigma_ratio=sigma_ratio, sigma_max_ratio=sig_max,
               f_stat_min_lp_N=stat_min, stat_min_limit_N=smin, loss_percent=loss_pct, loss_limit_percent=loss_lim,
               s0_mm=col["s0_mm"], uplift_limit_mm=up_lim, f_max_lp_N=fmax, fmax_rigid_limit_N=frig,
               f_stat_max_lp_N=fmax_stat, speed_ratio_V_c=ratio, speed_ratio_max=rmax)
    out.update(fm_margin_N=np.minimum(fm - lo, hi - fm), sigma_ratio_margin=sig_max - sigma_ratio,
               stat_min_margin_N=stat_min - smin, loss_margin_percent=loss_lim - loss_pct,
               uplift_margin_mm=up_lim - col["s0_mm"], fmax_margin_N=frig - fmax, speed_ratio_margin=rmax - ratio)
    return out


def assess(stats: Mapping, criteria: Criteria) -> dict:
    """Assess one run's statistics (a dict of scalars, keys as in assess_table). Returns
    ``passes_<criterion>`` and ``passes`` (True/False/None) and the numbers behind them
    (floats, NaN where not known)."""
    table = assess_table({k: [v] for k, v in stats.items()}, criteria)
    return {k: (a[0] if a.dtype == object else float(a[0])) for k, a in table.items()}


def _fmt(x, unit="", digits=1, sign=False) -> str:
    if x is None or not math.isfinite(x):
        return "?"
    return f"{x:{'+' if sign else ''}.{digits}f}{unit}"


def _ratio(x) -> str:
    """0.3 -> '0.3', 0.25 -> '0.25' (a limit as the config gives it)."""
    return _fmt(x, "", 3).rstrip("0").rstrip(".")


def _loss_key(v: float, criteria: Optional[Criteria]) -> str:
    if criteria is None or not math.isfinite(v):
        return "assessment.loss.max_percent_low, _mid or _high"
    band = "high" if v >= criteria.loss_high_speed_kmh else "mid" if v > criteria.loss_low_speed_kmh else "low"
    return f"assessment.loss.max_percent_{band}"


def why_not_assessed(criterion: str, result: Mapping, criteria: Optional[Criteria] = None) -> str:
    """Why ``criterion`` could not be judged for an :func:`assess` result, naming the config key
    (or the statistic) that would let it be, e.g. "set assessment.steady_arm_uplift.space_mm";
    with the run's row in ``result``, a loss_fraction the run withheld says why (its
    ``raw_statistics_withheld``, e.g. a rigid head: contact=lagrange on the FE model)."""
    get = lambda k: _float_or_nan(result.get(k))  # noqa: E731
    fin = math.isfinite
    v = get("speed_kmh")
    if criterion == "mean_force":
        vmax = get("fm_speed_max_kmh")
        if not fin(vmax):
            return ("no Fm band: set assessment.mean_force.lower_a_N_per_kmh2, lower_b_N, upper_a_N_per_kmh2 "
                    "and upper_b_N")
        if fin(v) and v > vmax:
            return (f"speed {_fmt(v, ' km/h', 0)} beyond the {_fmt(vmax, ' km/h', 0)} of the Fm curves "
                    "(TSI 4.2.11; assessment.mean_force.speed_max_kmh)")
        return "f_mean_lp_N missing" if not fin(get("f_mean_lp_N")) else "speed outside the Fm curves' range"
    limit_key = {"sigma": ("sigma_max_ratio", "assessment.sigma_max_ratio", "f_std_lp_N or f_mean_lp_N"),
                 "stat_min": ("stat_min_limit_N", "assessment.statistical_min_N", "f_std_lp_N or f_mean_lp_N"),
                 "loss": ("loss_limit_percent", _loss_key(v, criteria), "loss_fraction"),
                 "fmax": ("fmax_rigid_limit_N", "assessment.fmax_rigid_limit_N", "f_max_lp_N"),
                 "wave_speed": ("speed_ratio_max", "assessment.speed_ratio_max", "speed_ratio_V_c or wave_speed_kmh")}
    if criterion in limit_key:
        number, key, stat = limit_key[criterion]
        if not fin(get(number)):
            return f"set {key}"
        withheld = result.get("raw_statistics_withheld")
        if criterion == "loss" and isinstance(withheld, str) and withheld:
            return f"loss_fraction withheld: {withheld}"
        return f"{stat} missing"
    if criterion == "uplift":
        why = [] if fin(get("uplift_limit_mm")) else ["set assessment.steady_arm_uplift.space_mm"]
        if not fin(get("s0_mm")):
            why.append("no S0: its run needs an upper Fm limit at the design speed (assessment.mean_force)"
                       if not fin(get("s0_target_fm_N")) and "s0_target_fm_N" in result else
                       "no S0: it is the two-pantograph run at the upper Fm of `catstudy assess`")
        return "; ".join(why)
    raise ValueError(f"unknown criterion {criterion!r}")


def _flag(criterion: str, criteria: Optional[Criteria]) -> str:
    """' (Fm band not verified)' for a criterion whose limit is not verified, else ''."""
    return f" ({LIMIT_NAMES[criterion]} not verified)" if criteria is not None and criterion in criteria.unverified else ""


def describe(result: Mapping, criteria: Optional[Criteria] = None) -> dict:
    """One line per criterion of an :func:`assess` result: its verdict, the value and the
    limit behind it, e.g. ``passes_sigma: σ 57.7 N > 0.3 Fm = 49.0 N``, or why it was not
    assessed (naming the key that would let it be); with ``criteria``, a limit that is not
    verified is flagged, e.g. ``(Fm band not verified)``. Keys: ``passes_<criterion>`` and
    ``fmax_within_statistical``."""
    get = lambda k: _float_or_nan(result.get(k))  # noqa: E731

    def line(key, text, missing):
        verdict = result.get(key)
        if verdict is None:
            return f"{key}: not assessed ({missing})"
        return f"{key}: {text(verdict)}"

    def criterion(name, text):
        return line(f"passes_{name}", lambda ok: text(ok) + _flag(name, criteria), why_not_assessed(name, result, criteria))

    v, fm, sd = get("speed_kmh"), get("f_mean_lp_N"), get("f_std_lp_N")
    lo, hi = get("fm_target_min_N"), get("fm_target_max_N")
    lines = {
        "passes_mean_force": criterion("mean_force", lambda ok: (
            f"Fm {_fmt(fm, ' N')} {'within' if ok else 'outside'} [{_fmt(lo, ' N')}, {_fmt(hi, ' N')}] at {_fmt(v, ' km/h', 0)}")),
        "passes_sigma": criterion("sigma", lambda ok: (
            f"σ {_fmt(sd, ' N')} {'<=' if ok else '>'} {_ratio(get('sigma_max_ratio'))} Fm = {_fmt(get('sigma_limit_N'), ' N')}")),
        "passes_stat_min": criterion("stat_min", lambda ok: (
            f"Fm - 3σ {_fmt(get('f_stat_min_lp_N'), ' N')} {'>' if ok else '<='} {_fmt(get('stat_min_limit_N'), ' N')}")),
        "passes_loss": criterion("loss", lambda ok: (
            f"contact loss {_fmt(get('loss_percent'), ' %', 3)} {'<=' if ok else '>'} NQ limit "
            f"{_fmt(get('loss_limit_percent'), ' %', 2)} at {_fmt(v, ' km/h', 0)}")),
        "passes_uplift": criterion("uplift", lambda ok: (
            f"S0 {_fmt(get('s0_mm'), ' mm')} {'<=' if ok else '>'} space / factor = {_fmt(get('uplift_limit_mm'), ' mm')}")),
        "passes_fmax": criterion("fmax", lambda ok: (
            f"Fmax {_fmt(get('f_max_lp_N'), ' N')} {'<=' if ok else '>'} {_fmt(get('fmax_rigid_limit_N'), ' N', 0)} "
            "(the most at rigid components)")),
        "passes_wave_speed": criterion("wave_speed", lambda ok: (
            f"V/c {_fmt(get('speed_ratio_V_c'), '', 3)} {'<=' if ok else '>'} {_fmt(get('speed_ratio_max'), '', 2)}")),
        "fmax_within_statistical": line("fmax_within_statistical", lambda ok: (
            f"Fmax {_fmt(get('f_max_lp_N'), ' N')} {'<=' if ok else '>'} Fm + 3σ = {_fmt(get('f_stat_max_lp_N'), ' N')} "
            "(usually within, TSI 4.2.12 note 3; not a criterion)"), "f_max_lp_N, Fm or σ missing"),
    }
    return lines


def failures(result: Mapping, criteria: Optional[Criteria] = None) -> list:
    """The lines of :func:`describe` for the criteria that failed (empty when none did)."""
    lines = describe(result, criteria)
    return [lines[f"passes_{k}"] for k in CRITERIA if result.get(f"passes_{k}") is False]


def criterion_rows(result: Mapping, criteria: Optional[Criteria] = None) -> list:
    """Each criterion of an :func:`assess` result as value, limit and margin (texts with their
    units; the margin is how far inside the limit the value lies, negative outside) and the
    verdict: passes, FAILS, or "not assessed (<what would let it be>)"; a limit that is not
    verified says so in the verdict. One dict per criterion, in CRITERIA order."""
    get = lambda k: _float_or_nan(result.get(k))  # noqa: E731
    v = get("speed_kmh")
    shown = {
        "mean_force": (f"Fm {_fmt(get('f_mean_lp_N'), ' N')}",
                       f"{_fmt(get('fm_target_min_N'))}–{_fmt(get('fm_target_max_N'), ' N')} at {_fmt(v, ' km/h', 0)}"
                       if math.isfinite(get("fm_target_max_N")) else "?", _fmt(get("fm_margin_N"), " N", sign=True)),
        "sigma": (f"σ/Fm {_fmt(get('sigma_ratio'), '', 3)}", f"≤ {_ratio(get('sigma_max_ratio'))}",
                  _fmt(get("sigma_ratio_margin"), "", 3, sign=True)),
        "stat_min": (f"Fm − 3σ {_fmt(get('f_stat_min_lp_N'), ' N')}", f"> {_fmt(get('stat_min_limit_N'), ' N')}",
                     _fmt(get("stat_min_margin_N"), " N", sign=True)),
        "loss": (f"loss {_fmt(get('loss_percent'), ' %', 3)}", f"≤ {_fmt(get('loss_limit_percent'), ' %', 2)}",
                 _fmt(get("loss_margin_percent"), " %", 3, sign=True)),
        "uplift": (f"S0 {_fmt(get('s0_mm'), ' mm')}", f"≤ {_fmt(get('uplift_limit_mm'), ' mm')}",
                   _fmt(get("uplift_margin_mm"), " mm", sign=True)),
        "fmax": (f"Fmax {_fmt(get('f_max_lp_N'), ' N')}", f"≤ {_fmt(get('fmax_rigid_limit_N'), ' N', 0)}",
                 _fmt(get("fmax_margin_N"), " N", sign=True)),
        "wave_speed": (f"V/c {_fmt(get('speed_ratio_V_c'), '', 3)}", f"≤ {_ratio(get('speed_ratio_max'))}",
                       _fmt(get("speed_ratio_margin"), "", 3, sign=True)),
    }
    rows = []
    for name in CRITERIA:
        ok = result.get(f"passes_{name}")
        verdict = (f"not assessed ({why_not_assessed(name, result, criteria)})" if ok is None
                   else ("passes" if ok else "FAILS") + _flag(name, criteria))
        value, limit, margin = (text.replace("?", "—") for text in shown[name])  # — : not known
        rows.append({"criterion": name, "value": value, "limit": limit, "margin": margin, "verdict": verdict})
    return rows
