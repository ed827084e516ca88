"""The browse page's answers, read from a result store: plain dicts, ready for JSON.

Only the columns a view needs are read (column pruning of each part file through
:meth:`Store.read_part`), and a column once read is kept in memory for its experiment; what a
part file holds (its columns, their types, each column's minimum and maximum) comes from its
Parquet footer, without reading a row. The page never gets more than ``max_points`` points
(20 000: larger selections are sampled here, the highest and lowest y kept) nor more than
PAGE_ROWS_MAX table rows (the table is sorted, searched and paged here). A query names
columns; a name that is not a column of the experiment is refused in one line
(:class:`ParameterError` naming the query key and its value).
"""
from __future__ import annotations

import difflib
import json
import math
import sqlite3
import threading
from dataclasses import dataclass
from pathlib import Path

import numpy as np
import pandas as pd

from ..errors import ParameterError
from ..framework.store import CASE_ID, Store, load_timeseries, one_row_each

MAX_POINTS = 20_000  #: points the page gets at most (a larger selection is sampled)
EXTREMES = 100  #: rows with the highest and the lowest y that a sample always keeps
PAGE_ROWS, PAGE_ROWS_MAX = 50, 500  #: table rows per page: default, most
MAX_CATEGORIES = 20  #: colours of a categorical key (the rest: "(other)"); above, a numeric key gets a scale
MAX_SAMPLES = 20_000  #: samples of a time series the page gets at most (every k-th)
KEYS = ("experiment", "case_id", "pantograph_index")  #: what tells the rows apart (as Store.load)
DEFAULT_Y = ("f_std_lp_N", "f_max_N")  #: of these, the one with the most values (the first where equal)
COLOUR_KEYS = ("model", "catenary.name", "pantograph.name", "pantograph_index", "contact_model",
               "stiffness_model", "physics_version", "steady_state_reached")
TABLE = ("model", "speed_kmh", "pantograph_index", "f_mean_lp_N", "f_std_lp_N", "f_max_N", "loss_fraction",
         "steady_state_reached")
NOT_KEYS = {"case_id", "config_json", "started_at_utc", "finished_at_utc", "experiment", "raw_statistics_withheld"}
STORE_FOLDERS = {"cases", "timeseries", "cache", "quarantine"}  #: folders of a store that hold no study
FIGURE_ROOTS = ("outputs", "multirun")  #: where sweeps write their run folders (and FE figures) by default


@dataclass(frozen=True)
class PartInfo:
    """What a part file's footer says: its row count, each column's kind (number, text, bool,
    other), its values that are not null and, where every row group has statistics, its
    (min, max)."""

    rows: int
    kinds: dict
    ranges: dict
    filled: dict


def _kind(arrow_type) -> str:
    import pyarrow as pa

    if pa.types.is_boolean(arrow_type):
        return "bool"
    if pa.types.is_integer(arrow_type) or pa.types.is_floating(arrow_type):
        return "number"
    if pa.types.is_string(arrow_type) or pa.types.is_large_string(arrow_type):
        return "text"
    return "other"


def read_part_info(path: Path) -> PartInfo:
    import pyarrow.parquet as pq

    meta = pq.read_metadata(path)
    kinds = {f.name: _kind(f.type) for f in meta.schema.to_arrow_schema()}
    ranges: dict = {}
    filled = dict.fromkeys(kinds, 0)
    for i in range(meta.num_row_groups):
        group = meta.row_group(i)
        for j in range(group.num_columns):
            column, stats = group.column(j), group.column(j).statistics
            name = column.path_in_schema
            nulls = stats.null_count if stats is not None and stats.has_null_count else 0
            filled[name] = filled.get(name, 0) + group.num_rows - nulls
            if stats is None or not stats.has_min_max or ranges.get(name, ()) is None:
                ranges[name] = None  # unknown: may vary
                continue
            low, high = ranges.get(name, (stats.min, stats.max))
            ranges[name] = (min(low, stats.min), max(high, stats.max))
    return PartInfo(meta.num_rows, kinds, ranges, filled)


class ExperimentRows:
    """The rows of one experiment (one per case and pantograph, deduplicated as
    :meth:`Store.load` does), read column by column on demand."""

    def __init__(self, store: Store, experiment: str, files: list, infos: list):
        self.store, self.experiment, self.files, self.infos = store, experiment, files, infos
        frames = []
        for k, (f, info) in enumerate(zip(files, infos)):
            df = store.read_part(f, columns=[c for c in KEYS if c in info.kinds and c != "experiment"])
            if df is not None:  # the experiment is the partition's: not read
                frames.append(df.assign(experiment=experiment, part_number=k, row_number=np.arange(len(df))))
        keys = one_row_each(pd.concat(frames, ignore_index=True)) if frames else pd.DataFrame(
            {"part_number": [], "row_number": []})
        self.part, self.row = keys["part_number"].to_numpy(int), keys["row_number"].to_numpy(int)
        self.values = {c: keys[c] for c in KEYS if c in keys}
        self.kinds = self._kinds()
        self.lock = threading.Lock()

    def __len__(self) -> int:
        return len(self.part)

    def _kinds(self) -> dict:
        kinds: dict = {}
        for info in self.infos:
            for name, kind in info.kinds.items():
                kinds[name] = kind if kinds.get(name, kind) == kind else "other"
        return kinds

    def varies(self, name: str) -> bool:
        """Whether ``name`` may take several values (from the footers: no row is read)."""
        ranges = [info.ranges.get(name) for info in self.infos if name in info.kinds]
        if any(r is None for r in ranges):
            return True
        return len({r[0] for r in ranges} | {r[1] for r in ranges}) > 1

    def filled(self, name: str) -> int:
        """Values of ``name`` that are not null, over the files (from the footers)."""
        return sum(info.filled.get(name, 0) for info in self.infos)

    def columns(self, names) -> dict:
        """{name: Series over the rows} for ``names`` (columns of this experiment)."""
        with self.lock:
            missing = [n for n in dict.fromkeys(names) if n not in self.values]
            if missing:
                self._read(missing)
            return {n: self.values[n] for n in names}

    def _read(self, names: list) -> None:
        parts = []
        for f, info in zip(self.files, self.infos):
            cols = [n for n in names if n in info.kinds]
            df = self.store.read_part(f, columns=cols) if cols else None
            parts.append(df if df is not None and len(df) == info.rows else pd.DataFrame(index=range(info.rows)))
        offsets = np.cumsum([0] + [len(p) for p in parts[:-1]])
        whole = pd.concat(parts, ignore_index=True)  # a column a part lacks: NaN there
        take = offsets[self.part] + self.row if len(self) else np.zeros(0, int)
        for n in names:
            column = whole[n] if n in whole else pd.Series(np.nan, index=whole.index)
            self.values[n] = column.iloc[take].reset_index(drop=True)

    def full_row(self, i: int) -> dict:
        """Every column of row ``i`` (its part file read whole)."""
        df = self.store.read_part(self.files[self.part[i]])
        if df is None:
            raise ParameterError("case", self.values["case_id"].iat[i], "its part file could not be read (quarantined)")
        return {k: plain(v) for k, v in df.iloc[int(self.row[i])].items()}


@dataclass(frozen=True)
class View:
    """What a query asks to see: the experiment, x and y (numeric columns), the colour key
    (a column, or "" for none) and the filters ((column, text) pairs)."""

    experiment: str
    x: str
    y: str
    color: str
    filters: tuple


def plain(v):
    """A JSON value: numpy scalars as Python ones, NaN and infinities as None."""
    if isinstance(v, np.generic):
        v = v.item()
    if isinstance(v, float) and not math.isfinite(v):
        return None
    if v is pd.NA or v is pd.NaT:
        return None
    if isinstance(v, pd.Timestamp):
        return v.isoformat()
    return v


def plain_list(series: pd.Series) -> list:
    if pd.api.types.is_float_dtype(series.dtype):
        a = series.to_numpy(float)
        return np.where(np.isfinite(a), a, None).tolist()
    return [plain(v) for v in series.tolist()]


def spaced(n: int) -> str:
    """20000 -> '20 000'."""
    return f"{n:,}".replace(",", " ")


def one(query: dict, key: str, default: str = "") -> str:
    values = query.get(key) or [default]
    return values[-1]


def count(query: dict, key: str, default: int, least: int = 0, most: int | None = None) -> int:
    text = one(query, key, str(default))
    try:
        n = int(text)
    except ValueError:
        raise ParameterError(key, text, "must be an integer") from None
    if n < least or (most is not None and n > most):
        raise ParameterError(key, n, f"must lie in {least}..{most}" if most is not None else f"must be >= {least}")
    return n


def refuse_name(key: str, name: str, choices, what: str) -> ParameterError:
    near = difflib.get_close_matches(name, list(choices), n=2, cutoff=0.6)
    hint = f"; did you mean {' or '.join(near)}?" if near else ""
    return ParameterError(key, name, f"no such {what}{hint}")


def load_criteria(name: str) -> dict:
    """The assessment config ``conf/assessment/<name>.yaml`` (checked), for the verdicts."""
    import yaml

    from ..assessment import criteria_from_dict
    from ..paths import conf_dir

    folder = conf_dir() / "assessment"
    choices = sorted(p.stem for p in folder.glob("*.yaml"))
    if name not in choices:
        raise ParameterError("--assessment", name, f"no such assessment; choose one of {', '.join(choices)}")
    cfg = yaml.safe_load((folder / f"{name}.yaml").read_text())
    criteria_from_dict(cfg)
    return cfg


class Browser:
    """The answers of the page's JSON API over the store at ``path``. ``assessment``: the
    TSI / EN 50367 criteria a row's verdict is computed with (conf/assessment/); ``runs``:
    the folders searched for a case's FE figures (a sweep draws them in its run folder, not
    in the store)."""

    def __init__(self, path, assessment: str = "ac_25kv", runs=FIGURE_ROOTS, max_points: int = MAX_POINTS):
        self.store = Store(path)
        self.assessment, self.criteria_cfg = assessment, load_criteria(assessment)
        self.runs = [Path(r) for r in runs]
        self.max_points = max_points
        self.lock = threading.Lock()  # over self.building
        self.building: dict = {}  # experiment -> the lock of its reader
        self.summarising = threading.Lock()
        self.infos: dict = {}  # part file -> PartInfo (part files are never rewritten)
        self.cached: dict = {}  # experiment -> ExperimentRows of its current files
        self.summary_of: tuple = ((), None)  # (part files, Store.summary())

    # -- the store ---------------------------------------------------------------------
    def info(self, f: Path) -> PartInfo | None:
        if f not in self.infos:
            try:
                self.infos[f] = read_part_info(f)
            except Exception:  # noqa: BLE001 - a damaged file: the store quarantines it on reading
                self.store.read_part(f, columns=[])
                return None
        return self.infos[f]

    def rows_of(self, experiment: str) -> ExperimentRows:
        """The experiment's rows, read again when its part files changed (one reader at a
        time per experiment; other experiments and the summary meanwhile go on)."""
        files = self.store.part_files(experiment=experiment)
        with self.lock:
            building = self.building.setdefault(experiment, threading.Lock())
        with building:
            cached = self.cached.get(experiment)
            if cached is not None and cached.files == files:
                return cached
            if not files:
                raise refuse_name("experiment", experiment, self.names(), "experiment in this store")
            pairs = [(f, i) for f in files if (i := self.info(f)) is not None]
            rows = ExperimentRows(self.store, experiment, [f for f, _ in pairs], [i for _, i in pairs])
            self.cached[experiment] = rows
            return rows

    def summary(self) -> pd.DataFrame:
        """:meth:`Store.summary`, again only when the part files changed."""
        files = self.store.part_files()
        with self.summarising:
            if self.summary_of[0] != files or self.summary_of[1] is None:
                self.summary_of = (files, self.store.summary())
            return self.summary_of[1]

    def names(self) -> list:
        return [str(e) for e in self.summary()["experiment"]]

    # -- the API -----------------------------------------------------------------------
    def experiments(self, query: dict | None = None) -> dict:
        """The experiments (rows, models, physics versions, when they ran), the Optuna studies
        and where FE figures are looked for."""
        out = []
        for r in self.summary().to_dict("records"):
            files = self.store.part_files(experiment=r["experiment"])
            out.append({**{k: plain(v) for k, v in r.items()}, **self.ran(files)})
        return {"store": str(self.store.path.resolve()), "experiments": out, "studies": self.studies(),
                "assessment": self.assessment, "figure_roots": [str(r.resolve()) for r in self.runs],
                "max_points": self.max_points}

    def ran(self, files: list) -> dict:
        """The first start and the last finish of an experiment's rows (from the footers)."""
        starts, ends = [], []
        for f in files:
            info = self.info(f)
            if info is not None:
                starts += [info.ranges[k][0] for k in ("started_at_utc",) if info.ranges.get(k)]
                ends += [info.ranges[k][1] for k in ("finished_at_utc",) if info.ranges.get(k)]
        return {"first_started_utc": min(starts, default=None), "last_finished_utc": max(ends, default=None)}

    def columns(self, query: dict) -> dict:
        """The numeric columns (x, y, ranges), the keys to colour by and filter on, the defaults."""
        data = self.rows_of(self.experiment(query))
        numeric = sorted(n for n, k in data.kinds.items() if k == "number")
        keys = [c for c in COLOUR_KEYS if c in data.kinds]
        keys += sorted(n for n, k in data.kinds.items() if n not in keys and n not in NOT_KEYS and k != "other"
                       and (k != "number" or "." in n or n.endswith("_index")) and data.varies(n))
        y = max((c for c in DEFAULT_Y if c in numeric), key=data.filled, default=numeric[0] if numeric else "")
        return {"experiment": data.experiment, "rows": len(data), "numeric": numeric, "keys": keys,
                "columns": sorted(data.kinds),
                "defaults": {"x": "speed_kmh" if "speed_kmh" in numeric else (numeric[0] if numeric else ""),
                             "y": y, "color": "model" if "model" in data.kinds else ""}}

    def experiment(self, query: dict) -> str:
        name = one(query, "experiment")
        if not name:
            names = self.names()
            if not names:
                raise ParameterError("experiment", "", "the store holds no cases")
            return names[0]
        return name

    def view(self, query: dict) -> tuple:
        """(rows, View) of a query, every name checked against the experiment's columns."""
        data = self.rows_of(self.experiment(query))
        defaults = self.columns({"experiment": [data.experiment]})["defaults"]
        x, y = one(query, "x", defaults["x"]), one(query, "y", defaults["y"])
        for key, name in (("x", x), ("y", y)):
            if data.kinds.get(name) != "number":
                raise refuse_name(key, name, [n for n, k in data.kinds.items() if k == "number"],
                                  f"numeric column in experiment {data.experiment!r}")
        color = one(query, "color", defaults["color"])
        if color and color not in data.kinds:
            raise refuse_name("color", color, data.kinds, f"column in experiment {data.experiment!r}")
        filters = tuple(self.filter_of(data, text) for text in query.get("f", []))
        return data, View(data.experiment, x, y, color, filters)

    def filter_of(self, data: ExperimentRows, text: str) -> tuple:
        """``column:value``, ``column:a,b`` (any of) or ``column:low..high`` (numbers, either end open)."""
        name, sep, spec = text.partition(":")
        if not sep:
            raise ParameterError("f", text, "a filter is column:value, column:a,b or column:low..high")
        if name not in data.kinds:
            raise refuse_name("f", name, data.kinds, f"column in experiment {data.experiment!r} (filter {text!r})")
        return name, spec

    def mask(self, data: ExperimentRows, filters: tuple) -> np.ndarray:
        keep = np.ones(len(data), bool)
        for name, spec in filters:
            keep &= self.matches(data.columns([name])[name], data.kinds[name], name, spec)
        return keep

    @staticmethod
    def matches(values: pd.Series, kind: str, name: str, spec: str) -> np.ndarray:
        if kind == "number":
            try:
                if ".." in spec:
                    low, high = (float(s) if s.strip() else math.nan for s in spec.split("..", 1))
                    v = values.to_numpy(float)
                    with np.errstate(invalid="ignore"):
                        return (np.isnan(low) | (v >= low)) & (np.isnan(high) | (v <= high))
                return values.isin([float(s) for s in spec.split(",")]).to_numpy()
            except ValueError:
                raise ParameterError("f", f"{name}:{spec}", f"{name} is numeric: give numbers, a,b or low..high") from None
        wanted = set(spec.split(","))
        if kind == "bool":
            wanted = {w.lower() for w in wanted}
            return values.map(lambda v: str(v).lower() in wanted).to_numpy(bool)
        return values.astype(str).isin(wanted).to_numpy()

    def points(self, query: dict) -> dict:
        """x, y and colour of the filtered rows with finite x and y; at most ``max_points``
        of them (a sample that keeps the EXTREMES highest and lowest y), and a note saying so."""
        data, view = self.view(query)
        names = [view.x, view.y, "case_id", *([view.color] if view.color else [])]
        cols = data.columns(names + (["pantograph_index"] if "pantograph_index" in data.kinds else []))
        x, y = cols[view.x].to_numpy(float), cols[view.y].to_numpy(float)
        selected = np.flatnonzero(self.mask(data, view.filters))
        finite = selected[np.isfinite(x[selected]) & np.isfinite(y[selected])]
        shown = self.sample(finite, y)
        out = {"experiment": view.experiment, "x": view.x, "y": view.y, "color": view.color, "rows": len(data),
               "selected": int(selected.size), "matched": int(finite.size), "shown": int(shown.size),
               "sampled": bool(shown.size < finite.size),
               "x_values": plain_list(cols[view.x].iloc[shown]), "y_values": plain_list(cols[view.y].iloc[shown]),
               "case_ids": cols["case_id"].iloc[shown].tolist(),
               "pantographs": (plain_list(cols["pantograph_index"].iloc[shown]) if "pantograph_index" in cols
                               else [None] * int(shown.size))}
        out.update(self.colours(cols[view.color] if view.color else None, data.kinds.get(view.color), shown, finite))
        out["note"] = self.note(out, view)
        return out

    def sample(self, rows: np.ndarray, y: np.ndarray) -> np.ndarray:
        """At most ``max_points`` of ``rows``: the EXTREMES lowest and highest y, and a draw
        (seeded: the same view shows the same points) from the others."""
        if rows.size <= self.max_points:
            return rows
        k = min(EXTREMES, self.max_points // 4)
        values = y[rows]
        keep = np.zeros(rows.size, bool)
        keep[np.argpartition(values, k)[:k]] = True
        keep[np.argpartition(values, -k)[-k:]] = True
        rest = np.flatnonzero(~keep)
        keep[np.random.default_rng(0).choice(rest, self.max_points - int(keep.sum()), replace=False)] = True
        return rows[keep]

    @staticmethod
    def colours(values: pd.Series | None, kind: str | None, shown: np.ndarray, matched: np.ndarray) -> dict:
        if values is None:
            return {"color_kind": "none", "colors": []}
        if kind == "number" and values.iloc[matched].nunique() > MAX_CATEGORIES:
            return {"color_kind": "numeric", "colors": plain_list(values.iloc[shown])}
        labels = values.iloc[shown].map(label)
        common = labels.value_counts().index[:MAX_CATEGORIES - 1] if labels.nunique() > MAX_CATEGORIES else None
        if common is not None:
            labels = labels.where(labels.isin(common), "(other)")
        return {"color_kind": "category", "colors": labels.tolist()}

    @staticmethod
    def note(out: dict, view: View) -> str:
        text = (f"showing {spaced(out['shown'])} of {spaced(out['matched'])} points, sampled (the {EXTREMES} highest "
                f"and lowest {view.y} always kept)" if out["sampled"] else f"showing all {spaced(out['shown'])} points")
        if out["selected"] < out["rows"]:
            text += f"; the filters keep {spaced(out['selected'])} of {spaced(out['rows'])} rows"
        if out["matched"] < out["selected"]:
            text += f"; {spaced(out['selected'] - out['matched'])} rows without a finite {view.x} or {view.y}"
        return text

    def rows(self, query: dict) -> dict:
        """One page of the filtered rows, searched (``q``: any text column contains it) and
        sorted (``sort``, ``desc=1``) here."""
        data, view = self.view(query)
        shown = [c for c in ("case_id", *TABLE, view.x, view.y, view.color, *[n for n, _ in view.filters])
                 if c and c in data.kinds]
        shown = list(dict.fromkeys(shown))
        cols = data.columns(shown)
        rows = np.flatnonzero(self.mask(data, view.filters))
        q = one(query, "q").strip()
        if q:
            hit = np.zeros(rows.size, bool)
            for c in (c for c in shown if data.kinds[c] in ("text", "bool")):
                hit |= cols[c].iloc[rows].astype(str).str.contains(q, case=False, regex=False).to_numpy()
            rows = rows[hit]
        sort = one(query, "sort")
        if sort:
            if sort not in shown:
                raise refuse_name("sort", sort, shown, "column of the table")
            ordered = cols[sort].iloc[rows].sort_values(ascending=one(query, "desc") != "1", na_position="last",
                                                        kind="stable")
            rows = ordered.index.to_numpy()  # the columns' index is the row number
        offset = count(query, "offset", 0)
        limit = count(query, "limit", PAGE_ROWS, 1, PAGE_ROWS_MAX)
        page = pd.DataFrame({c: cols[c].iloc[rows[offset:offset + limit]].reset_index(drop=True) for c in shown})
        return {"experiment": view.experiment, "columns": shown, "matched": int(rows.size), "offset": offset,
                "rows": [[plain(v) for v in r] for r in page.itertuples(index=False)],
                "pantographs": plain_list(page["pantograph_index"]) if "pantograph_index" in page else None}

    def find(self, data: ExperimentRows, query: dict) -> int:
        case = one(query, "case")
        ids = data.columns(["case_id"])["case_id"].to_numpy()
        hits = np.flatnonzero(ids == case)
        p = one(query, "p")
        if p and "pantograph_index" in data.kinds:
            index = data.columns(["pantograph_index"])["pantograph_index"].to_numpy(float)[hits]
            hits = hits[index == count(query, "p", 0)]
        if not hits.size:
            raise ParameterError("case", case, f"no such case in experiment {data.experiment!r}"
                                 + (f" (pantograph {p})" if p else ""))
        return int(hits[0])

    def case(self, query: dict) -> dict:
        """Every column of a row, its verdict, whether its time series is stored and its FE figures."""
        data = self.rows_of(self.experiment(query))
        row = data.full_row(self.find(data, query))
        case_id = row["case_id"]
        return {"experiment": data.experiment, "row": row, "verdict": self.verdict(row),
                "timeseries": self.store.has_timeseries(case_id), "figures": self.figure_names(case_id),
                "figure_roots": [str(r.resolve()) for r in self.runs]}

    def verdict(self, row: dict) -> dict:
        """The TSI / EN 50367 verdict of a row with every criterion's value, limit, margin and
        verdict: the row's own ``passes_*`` columns where it has them, else computed from its
        statistics with the browser's criteria for a family that is assessed; else "not assessed"."""
        from ..assessment import criteria_from_dict, criterion_rows
        from ..framework.verdicts import assessment_rows

        stored = row.get("passes") is not None or any(row.get(f"passes_{k}") is not None for k in ("sigma", "loss"))
        if not stored and not assessed_family(row.get("model_family")):
            return {"verdict": "not assessed", "criteria": [], "failures": "", "unverified": "",
                    "source": f"rows of the {row.get('model_family')!r} model family get no TSI / EN 50367 verdict "
                              "(catstudy judges FE rows: a 1-dof model carries no waves, uplift or several pantographs)"}
        result = row if stored else {**row, **assessment_rows([row], {"assessment": self.criteria_cfg})[0]}
        ok = result.get("passes")
        return {"verdict": "passes" if ok is True else "FAILS" if ok is False else "not all assessed",
                "criteria": criterion_rows(result, criteria_from_dict(self.criteria_cfg)),
                "failures": result.get("assessment_failures") or "", "unverified": result.get("assessment_unverified") or "",
                "source": "the verdict stored with the row" if stored else
                          f"computed from the row's statistics with assessment={self.assessment} (catstudy browse "
                          "--assessment NAME for other criteria; S0 comes from `catstudy assess`)"}

    def timeseries(self, query: dict) -> dict:
        """A stored time series, every k-th sample (at most MAX_SAMPLES)."""
        case = one(query, "case")
        if not CASE_ID.fullmatch(case):
            raise ParameterError("case", case, "is not a case id (letters, digits, _ and - only)")
        try:
            df = load_timeseries(self.store.path, case)
        except KeyError:
            raise ParameterError("case", case, "no time series stored for this case (a sweep with "
                                 "store.timeseries=true keeps them)") from None
        step = max(1, math.ceil(len(df) / MAX_SAMPLES))
        part = df.iloc[::step]
        numeric = [c for c in part.columns if pd.api.types.is_numeric_dtype(part[c]) and c != "case_id"]
        return {"case": case, "samples": len(df), "step": step,
                "columns": {c: plain_list(part[c].astype(float)) for c in numeric}}

    def figure_names(self, case_id: str) -> list:
        return [str(p) for p in self.figures(case_id)]

    def figures(self, case_id: str) -> list:
        """The FE figures of a case in the run folders under ``runs`` (``<run>/figures/*_<case_id>.png``);
        ParameterError for a ``case`` that is no case id (no pattern, no path reaches the disk)."""
        if not CASE_ID.fullmatch(case_id):
            raise ParameterError("case", case_id, "is not a case id (letters, digits, _ and - only)")
        found = []
        for root in self.runs:
            if root.is_dir():
                found += sorted(root.rglob(f"figures/*_{case_id}.png"))
        return found

    def studies(self) -> list:
        """The Optuna studies in the store's folder (SQLite files and journal logs), each with
        the optuna-dashboard command that opens it."""
        out = []
        for f in sorted(self.study_files()):
            names = sqlite_studies(f) if f.suffix in (".db", ".sqlite", ".sqlite3") else journal_studies(f)
            if names:
                url = f"sqlite:///{f.resolve()}" if f.suffix != ".log" else str(f.resolve())
                out.append({"file": str(f), "studies": names, "command": f"optuna-dashboard {url}"})
        return out

    def study_files(self) -> list:
        root = self.store.path
        if not root.is_dir():
            return []
        files = [p for p in root.iterdir() if p.is_file()]
        for sub in root.iterdir():
            if sub.is_dir() and sub.name not in STORE_FOLDERS:
                files += [p for p in sub.iterdir() if p.is_file()]
        return [f for f in files if f.suffix in (".db", ".sqlite", ".sqlite3", ".log")]


def label(v) -> str:
    v = plain(v)
    if v is None:
        return "(none)"
    return f"{v:g}" if isinstance(v, float) else str(v)


def assessed_family(name) -> bool:
    from ..models import families

    return any(f.name == name and f.assessed for f in families())


def sqlite_studies(path: Path) -> list:
    """The study names of an Optuna SQLite file ([] for another file)."""
    try:
        with open(path, "rb") as fh:
            if fh.read(16) != b"SQLite format 3\x00":
                return []
        con = sqlite3.connect(f"file:{path}?mode=ro", uri=True)
        try:
            return [r[0] for r in con.execute("SELECT study_name FROM studies ORDER BY study_id")]
        finally:
            con.close()
    except sqlite3.Error:
        return []


def journal_studies(path: Path) -> list:
    """The study names of an Optuna journal file ([] for another file)."""
    names = []
    try:
        with open(path, encoding="utf-8") as fh:
            for line in fh:
                if '"study_name"' in line:
                    entry = json.loads(line)
                    if "op_code" in entry and entry.get("study_name") not in names:
                        names.append(entry["study_name"])
    except (OSError, UnicodeDecodeError, json.JSONDecodeError):
        return []
    return names
