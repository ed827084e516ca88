"""Figures (matplotlib, Agg). Every axis labelled with its unit."""
from __future__ import annotations

from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402

STYLE = {"SSNC": dict(color="k", ls="-"), "SSWC": dict(color="tab:blue", ls="-", marker="^", ms=3),
         "NSNC": dict(color="tab:green", ls="-", marker="^", ms=3), "NSWC": dict(color="tab:red", ls="-", marker="^", ms=3)}


def _save(fig, path: Path, formats=("png",)) -> list[Path]:
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    out = []
    for ext in formats:
        p = path.with_suffix("." + ext)
        tmp = p.with_name(f".{p.name}.tmp.{ext}")
        fig.savefig(tmp, dpi=130, bbox_inches="tight")
        tmp.replace(p)
        out.append(p)
    plt.close(fig)
    return out


def stiffness_figure(x, k_nonsmooth, k_smooth, path, title="Fig. 4: catenary stiffness along the span", droppers=()):
    fig, ax = plt.subplots(figsize=(7, 3.8))
    ax.plot(x, np.asarray(k_nonsmooth) / 1e3, "k-", lw=1.4, label="nonsmooth (catenary equations)")
    ax.plot(x, np.asarray(k_smooth) / 1e3, "k--", lw=1.2, label="smooth (Eq. 10)")
    for d in droppers:
        ax.axvline(d, color="0.85", lw=0.6, zorder=0)
    ax.set_xlabel("position in span x [m]")
    ax.set_ylabel("stiffness k [kN/m]")
    ax.set_title(title)
    ax.legend(frameon=False)
    ax.grid(alpha=0.3)
    return _save(fig, path)


def force_history(t, f, path, title, contact=None):
    fig, ax = plt.subplots(figsize=(7, 3.5))
    ax.plot(t, f, "k-", lw=0.8)
    ax.axhline(0, color="0.6", lw=0.6)
    ax.set_xlabel("time t [s]")
    ax.set_ylabel("contact force [N]")
    ax.set_title(title)
    ax.grid(alpha=0.3)
    return _save(fig, path)


def force_vs_speed(df, models, path, title):
    """Maximum (markers) and peak-to-peak (dashed) contact force against speed."""
    fig, ax = plt.subplots(figsize=(7, 4))
    for m in models:
        g = df[df["model"] == m].sort_values("speed_kmh")
        if g.empty:
            continue
        st = STYLE.get(m, {})
        ax.plot(g["speed_kmh"], g["f_max_N"], label=f"{m} maximum", **st)
        ax.plot(g["speed_kmh"], g["f_p2p_N"], label=f"{m} peak-to-peak", color=st.get("color"), ls="--", lw=1)
    ax.set_xlabel("train speed V [km/h]")
    ax.set_ylabel("contact force [N]")
    ax.set_title(title)
    ax.legend(frameon=False, fontsize=8)
    ax.grid(alpha=0.3)
    return _save(fig, path)


def timeseries_pair(series: dict, path, title):
    """series: {label: (t [s], f [N])}, one panel per speed key 'model @ V'."""
    speeds = sorted({k[1] for k in series})
    fig, axes = plt.subplots(len(speeds), 1, figsize=(7, 2.8 * len(speeds)), squeeze=False)
    for ax, v in zip(axes[:, 0], speeds):
        for (model, vv), (t, f) in series.items():
            if vv != v:
                continue
            st = STYLE.get(model, {})
            ax.plot(t, f, color=st.get("color", "k"), lw=0.9, ls="-" if model != "SSNC" else "--", label=model)
        ax.axhline(0, color="0.6", lw=0.6)
        ax.set_title(f"V = {v:g} km/h", fontsize=10)
        ax.set_xlabel("time in the steady window t [s]")
        ax.set_ylabel("contact force [N]")
        ax.legend(frameon=False, fontsize=8)
        ax.grid(alpha=0.3)
    fig.suptitle(title)
    fig.tight_layout()
    return _save(fig, path)
