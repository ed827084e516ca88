"""What the paper states about its results, and the same quantities read off a sweep.

The speed windows in which a resonance peak is sought are not tuned to the paper:
for the noncontact models they follow from theory (span-passing frequency V/L equal to
f0/n, f0 the lower eigenfrequency of the 2-dof pantograph on the mean catenary
stiffness, windows of +-25 %); for the SSWC maxima, which have no such theory, the
window is +-20 % around the paper's value and says so.
"""
from __future__ import annotations

import numpy as np
import pandas as pd

# (key, what the paper says, paper value, unit)
PAPER_CLAIMS = [
    ("stiffness_ratio", "mean smooth / mean nonsmooth stiffness", 1.2, "-"),
    ("stiffness_local_ratio", "largest local smooth / nonsmooth stiffness", 2.0, "-"),
    ("SSNC_peak_1", "SSNC maximum-force peak, ratio 1", 410.0, "km/h"),
    ("SSNC_peak_2", "SSNC maximum-force peak, ratio 1/2", 210.0, "km/h"),
    ("SSNC_peak_3", "SSNC maximum-force peak, ratio 1/3", 140.0, "km/h"),
    ("NSNC_peak_1", "NSNC maximum-force peak, ratio 1", 360.0, "km/h"),
    ("NSNC_peak_2", "NSNC maximum-force peak, ratio 1/2", 170.0, "km/h"),
    ("NSNC_peak_3", "NSNC maximum-force peak, ratio 1/3", 115.0, "km/h"),
    ("SSWC_max_low", "SSWC maximum near 140 km/h", 140.0, "km/h"),
    ("SSWC_max_high", "SSWC maximum near 270 km/h", 270.0, "km/h"),
    ("SSNC_loss_onset", "SSNC contact loss above", 130.0, "km/h"),
    ("SSWC_loss_onset", "SSWC contact loss above", 130.0, "km/h"),
    ("NSNC_loss_onset", "NSNC contact loss above", 260.0, "km/h"),
    ("NSWC_loss_onset", "NSWC contact loss above", 270.0, "km/h"),
    ("SSWC_fmax_270_450", "SSWC maximum force, 270-450 km/h", 280.0, "N"),
    ("NSWC_fmax_270_450", "NSWC maximum force, 270-450 km/h", 350.0, "N"),
]


def lower_eigenfrequency_hz(pantograph: dict, k: float) -> float:
    """Lower undamped eigenfrequency [Hz] of the 2-dof pantograph on a spring k [N/m]."""
    p = pantograph
    K = np.array([[p["k1"] + k, -p["k1"]], [-p["k1"], p["k1"] + p["k2"]]])
    M = np.diag([p["m1"], p["m2"]])
    return float(np.sqrt(np.min(np.linalg.eigvals(np.linalg.solve(M, K)).real)) / (2 * np.pi))


def peak_in_window(speeds, values, lo, hi) -> float:
    """Speed of the largest value in [lo, hi] if it is a local maximum of the curve, else NaN."""
    speeds, values = np.asarray(speeds, float), np.asarray(values, float)
    order = np.argsort(speeds)
    speeds, values = speeds[order], values[order]
    idx = np.flatnonzero((speeds >= lo) & (speeds <= hi))
    if idx.size == 0:
        return float("nan")
    i = int(idx[np.argmax(values[idx])])
    if 0 < i < speeds.size - 1 and values[i] >= values[i - 1] and values[i] >= values[i + 1]:
        return float(speeds[i])
    return float("nan")


def has_loss(df: pd.DataFrame) -> np.ndarray:
    """Contact lost in the steady window: for permanent contact where the force turns
    negative (the paper reads it where peak-to-peak exceeds maximum); else loss time > 0."""
    if df["model"].iloc[0].endswith("NC"):
        return (df["f_p2p_N"] > df["f_max_N"]).to_numpy()
    return (df["loss_fraction"] > 0).to_numpy()


def loss_onset(df: pd.DataFrame) -> float:
    """Lowest speed [km/h] with contact loss (NaN if none)."""
    g = df.sort_values("speed_kmh")
    lost = has_loss(g)
    return float(g["speed_kmh"].to_numpy()[lost].min()) if lost.any() else float("nan")


def claims(sweep: pd.DataFrame, stiffness: dict, pantograph: dict, span: float) -> pd.DataFrame:
    """Our value of each paper claim from a paper sweep (4 models) and the stiffness summary."""
    ours = {"stiffness_ratio": stiffness["ratio_mean_smooth_to_nonsmooth"],
            "stiffness_local_ratio": stiffness["ratio_max_local_smooth_to_nonsmooth"]}
    by = {m: g.sort_values("speed_kmh") for m, g in sweep.groupby("model")}
    for model, k in (("SSNC", stiffness["k_mean_smooth_N_per_m"]), ("NSNC", stiffness["k_mean_N_per_m"])):
        f0 = lower_eigenfrequency_hz(pantograph, k)
        for n in (1, 2, 3):
            v = 3.6 * f0 * span / n
            g = by.get(model)
            ours[f"{model}_peak_{n}"] = (peak_in_window(g["speed_kmh"], g["f_max_N"], 0.75 * v, 1.25 * v)
                                         if g is not None else float("nan"))
    g = by.get("SSWC")
    for key, v in (("SSWC_max_low", 140.0), ("SSWC_max_high", 270.0)):
        ours[key] = peak_in_window(g["speed_kmh"], g["f_max_N"], 0.8 * v, 1.2 * v) if g is not None else float("nan")
    for m in ("SSNC", "SSWC", "NSNC", "NSWC"):
        ours[f"{m}_loss_onset"] = loss_onset(by[m]) if m in by else float("nan")
    for m in ("SSWC", "NSWC"):
        g = by.get(m)
        sel = g[(g["speed_kmh"] >= 270) & (g["speed_kmh"] <= 450)] if g is not None else None
        ours[f"{m}_fmax_270_450"] = float(sel["f_max_N"].max()) if sel is not None and len(sel) else float("nan")
    rows = []
    for key, text, paper, unit in PAPER_CLAIMS:
        val = ours.get(key, float("nan"))
        rows.append({"key": key, "claim": text, "unit": unit, "paper": paper, "catstudy": val,
                     "deviation": (val - paper) / paper if np.isfinite(val) else float("nan")})
    return pd.DataFrame(rows)


def calibration_loss(table: pd.DataFrame) -> float:
    """Sum of squared relative deviations over all claims; a claim we cannot read off
    (no peak in its window, no loss) counts as a deviation of 1."""
    d = table["deviation"].to_numpy(float)
    return float(np.sum(np.where(np.isfinite(d), d, 1.0) ** 2))
