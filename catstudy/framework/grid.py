"""Grids of cases: a resolved config -> the list of case configs (models x list-valued
parameters x speeds), each case's identity, and its parameters as unit-named columns."""
from __future__ import annotations

import functools
import hashlib
import itertools
import json

from ..errors import ParameterError
from ..hashing import canonical_json
from ..models import CASE_KEYS, apply_model, family_of, model_label
from . import provenance

UNITS = {
    "span": "m", "droppers": "m", "system_height": "m", "presag": "m", "gravity": "m_per_s2",
    "tension": "N", "linear_mass": "kg_per_m", "clamp_mass": "kg", "support_stiffness": "N_per_m",
    "m_c": "kg", "c_c": "N_s_per_m", "F_c": "N", "m1": "kg", "m2": "kg", "c1": "N_s_per_m", "c2": "N_s_per_m",
    "k1": "N_per_m", "k2": "N_per_m", "F1": "N", "F2": "N", "F2_amplitude": "N", "F2_frequency": "Hz",
    "load": "N", "k_max": "N_per_m", "k_min": "N_per_m", "k0": "N_per_m", "dt": "s",
    "contact.stiffness": "N_per_m", "contact.damping": "N_s_per_m", "points": "m",
    "bending_stiffness": "N_m2", "axial_stiffness": "N", "damping.alpha": "per_s", "damping.beta": "s", "element_length": "m",
    "masses": "kg", "stiffnesses": "N_per_m", "dampings": "N_s_per_m", "F0": "N", "lowpass_hz": "Hz",
    "stitch_wire.length": "m", "height_errors": "m", "height_profile.sigma": "m",
    "height_profile.wavelength_min": "m", "height_profile.wavelength_max": "m", "height_profile.dx": "m",
}


def base_case(cfg: dict) -> dict:
    """The case config (physics + solver + simulation) of a resolved config dict; the model
    label is derived from the stiffness and contact choices, never taken on trust."""
    case = {k: json.loads(json.dumps(cfg[k])) for k in CASE_KEYS if k in cfg and k != "model"}
    for part in ("catenary", "pantograph"):
        case[part].pop("provenance", None)
    case["catenary"].pop("design_speed_kmh", None)  # the line's, read by `catstudy assess` only: no case's result
    for k in ("fe", "pantographs"):
        if cfg.get(k):
            case[k] = json.loads(json.dumps(cfg[k]))
    case["model"] = model_label(case)
    return case


def flatten(d: dict, prefix: str = "") -> dict:
    """{dotted key: leaf value} of a nested mapping (``prefix`` before every key)."""
    out = {}
    for k, v in d.items():
        key = f"{prefix}{k}"
        if isinstance(v, dict):
            out.update(flatten(v, key + "."))
        else:
            out[key] = v
    return out


def _set_path(case: dict, path: str, value, copied: set | None = None) -> None:
    """Set a dotted config key; a number addresses a list element (``pantograph.masses.0``).
    ``copied``: the ids of the containers that belong to ``case`` alone; any other container
    on the path is copied first (so the objects ``case`` shares with other cases never change)."""
    node = case
    parts = path.split(".")
    for i, p in enumerate(parts):
        last = i == len(parts) - 1
        if isinstance(node, list) and p.isdigit() and int(p) < len(node):
            key = int(p)
        elif isinstance(node, dict) and p in node:
            key = p
        else:
            raise ParameterError(f"grid.{path}", value, "is not a parameter of the case config")
        if last:
            node[key] = value
        else:
            child = node[key]
            if copied is not None and isinstance(child, (dict, list)) and id(child) not in copied:
                child = node[key] = dict(child) if isinstance(child, dict) else list(child)
                copied.add(id(child))
            node = child


def _grid_combos(cfg: dict) -> tuple[list[str], list[tuple]]:
    grid = flatten(cfg.get("grid") or {})
    for k, v in grid.items():
        if not isinstance(v, (list, tuple)) or len(v) == 0:
            raise ParameterError(f"grid.{k}", v, "must be a non-empty list of values")
    keys = list(grid)
    if not cfg.get("grid_zip"):
        return keys, list(itertools.product(*[grid[k] for k in keys]))
    lengths = {len(grid[k]) for k in keys}
    if len(lengths) > 1:
        raise ParameterError("grid_zip", True, f"zipped grid lists must have equal lengths, got {sorted(lengths)}")
    return keys, (list(zip(*[grid[k] for k in keys])) if keys else [()])


def _copy(obj):
    """A deep copy of config data, as a JSON round trip gives it (which it falls back on for
    anything but str-keyed dicts, lists and plain scalars)."""
    kind = type(obj)
    if kind is dict and all(type(k) is str for k in obj):
        return {k: _copy(v) for k, v in obj.items()}
    if kind is list:
        return [_copy(v) for v in obj]
    if kind in (str, int, float, bool) or obj is None:
        return obj
    return json.loads(json.dumps(obj))


def expand(cfg: dict) -> list[dict]:
    """All cases of a sweep config: models x grid x speeds (grid zipped if ``grid_zip``).

    The config sections a grid point does not change are shared by its cases (one object,
    never mutated after expansion), so that validation, identity and columns of a section
    are computed once per section, not once per case; a section it changes is its own (a
    copy of each container on the path of a grid key; what lies off that path is shared)."""
    base = base_case(cfg)
    speeds = cfg.get("speeds_kmh") or []
    if not speeds:
        raise ParameterError("speeds_kmh", speeds, "needs at least one speed [km/h]")
    keys, combos = _grid_combos(cfg)
    labels = list(cfg.get("models") or [None])
    cases = []
    for label in labels:
        mcase = _copy(apply_model(base, label) if label else base)
        for combo in combos:
            gcase, copied = dict(mcase), set()  # each container on a grid key's path copied once
            for k, v in zip(keys, combo):
                _set_path(gcase, k, v, copied)
            gcase["model"] = model_label(gcase)
            grid_point = dict(zip(keys, combo))
            for v in speeds:
                cases.append({**gcase, "speed_kmh": float(v), "grid": grid_point})
    return cases


def _keys(case: dict) -> tuple:
    """The case's config sections that define its result (its model family says which)."""
    return family_of(case).identity_keys(case)


def identity(case: dict) -> dict:
    """What defines a case's result: its configuration and the code that computes it."""
    return {**{k: case[k] for k in _keys(case)}, "physics_version": provenance.physics_version()}


def identity_json(case: dict, memo: dict | None = None) -> str:
    """``canonical_json(identity(case))``, each config section serialised once per object and
    each scalar once per value (``memo``: (key, id or value) -> JSON, valid while the sections live)."""
    memo = {} if memo is None else memo
    parts = []
    for k, v in sorted(identity(case).items()):
        if isinstance(v, (dict, list)):
            key = (k, id(v))
        elif isinstance(v, (str, int, float)) or v is None:
            key = (k, type(v), repr(v))  # 250 and 250.0, 0.0 and -0.0 differ in JSON
        else:
            key = None
        text = memo.get(key) if key is not None else None
        if text is None:
            text = f"{json.dumps(k)}: {canonical_json(v)}"
            if key is not None:
                memo[key] = text
        parts.append(text)
    return "{" + ", ".join(parts) + "}"


def case_id(case: dict, memo: dict | None = None) -> str:
    """Digest of the case's identity; its canonical JSON is kept in ``case['identity_json']``."""
    case["identity_json"] = identity_json(case, memo)
    return hashlib.sha256(case["identity_json"].encode()).hexdigest()[:16]


@functools.lru_cache(maxsize=4096)
def column_name(key: str, is_list: bool) -> str:
    """The column of config key ``key`` with its unit (``pantograph.m1`` -> ``pantograph.m1_kg``);
    a key that ends in its unit keeps its name (``simulation.lowpass_hz``)."""
    leaf = key.split(".")[-1]
    unit = UNITS.get(".".join(key.split(".")[-2:])) or UNITS.get(leaf)
    if key.startswith("contact.") and leaf in ("stiffness", "damping"):
        unit = UNITS["contact." + leaf]
    if key.startswith("stiffness.points") and not is_list:
        unit = None
    if unit and leaf.lower().endswith(f"_{unit.lower()}"):  # the key names its unit already: lowpass_hz
        unit = None
    return f"{key}_{unit}" if unit else key


def _section_columns(name: str, section) -> dict:
    if not isinstance(section, dict):
        return {column_name(name, isinstance(section, list)): json.dumps(section) if isinstance(section, list) else section}
    return {column_name(k, isinstance(v, list)): (json.dumps(v) if isinstance(v, (list, dict)) else v)
            for k, v in flatten(section, name + ".").items()}


def param_columns(case: dict, memo: dict | None = None) -> dict:
    """Every parameter as a column, its unit in the name (lists as JSON); each config section
    flattened once per object (``memo``: id -> columns, valid while the sections live)."""
    memo = {} if memo is None else memo
    cols = {}
    for k in _keys(case):
        if k in ("model", "speed_kmh", "pantographs"):
            continue
        key = (k, id(case[k]))
        if key not in memo:
            memo[key] = _section_columns(k, case[k])
        cols.update(memo[key])
    return cols
