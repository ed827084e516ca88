"""Simulation of one case: system (Eq. 9) + settings -> statistics and time series.

The system, the solver settings and the experiment (a sweep, elsewhere) are separate
objects; this module holds no parameter values.
"""
from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np

from ..errors import ParameterError
from . import kernel as K
from .pantograph import CatenaryDynamics, PantographParams
from .profile import StiffnessProfile

STAT_COLUMNS = ("f_max_N", "f_min_N", "f_p2p_N", "f_mean_N", "f_std_N", "f_stat_max_N", "f_stat_min_N",
                "loss_fraction", "n_losses")


@dataclass(frozen=True)
class System:
    """Catenary (stiffness profile and equivalent 1-dof), pantograph and contact model."""

    pantograph: PantographParams
    stiffness: StiffnessProfile
    contact: object  #: a model from :mod:`catstudy.dynamics.contact`
    catenary: CatenaryDynamics = field(default_factory=CatenaryDynamics)

    def validate(self) -> "System":
        self.pantograph.validate()
        self.catenary.validate()
        self.contact.validate()
        if self.contact.code == 2 and self.catenary.m_c == 0 and self.contact.damping > 0:
            raise ParameterError("contact.damping", self.contact.damping,
                                 "penalty damping needs a catenary mass catenary.dynamics.m_c > 0")
        return self

    def parameter_tuple(self) -> tuple:
        """The kernel's parameter tuple (indices in :mod:`catstudy.dynamics.kernel`)."""
        p, c = self.pantograph, self.catenary
        P = np.zeros(K.N_PARAMS)
        P[[K.MC, K.CC, K.FC]] = c.m_c, c.c_c, c.F_c
        P[[K.M1, K.C1, K.K1, K.F1]] = p.m1, p.c1, p.k1, p.F1
        P[[K.M2, K.C2, K.K2, K.F2]] = p.m2, p.c2, p.k2, p.F2
        P[[K.KP, K.CP]] = self.contact.stiffness, self.contact.damping
        P[[K.FA, K.FF]] = p.F2_amplitude, p.F2_frequency
        return tuple(float(v) for v in P)

    def eigenvalues(self) -> np.ndarray:
        """Eigenvalues [1/s] of every linear regime the integrator meets (in contact and
        free, at k_min and k_max of the profile)."""
        p, c, ct = self.pantograph, self.catenary, self.contact
        head_frame_C = np.array([[p.c1, -p.c1], [-p.c1, p.c1 + p.c2]])
        head_frame_K = np.array([[p.k1, -p.k1], [-p.k1, p.k1 + p.k2]])
        lams = [_second_order_eigs(np.diag([p.m1, p.m2]), head_frame_C, head_frame_K)]  # free flight
        for k in (self.stiffness.k_min, self.stiffness.k_max):
            if ct.code == 2 and c.m_c > 0:  # penalty: catenary point, head, frame
                kp, cp = ct.stiffness, ct.damping
                M = np.diag([c.m_c, p.m1, p.m2])
                C = np.array([[c.c_c + cp, -cp, 0], [-cp, p.c1 + cp, -p.c1], [0, -p.c1, p.c1 + p.c2]])
                Kk = np.array([[k + kp, -kp, 0], [-kp, p.k1 + kp, -p.k1], [0, -p.k1, p.k1 + p.k2]])
            else:  # the head carries the catenary (bilateral) or a series spring (massless penalty)
                kc = k * ct.stiffness / (k + ct.stiffness) if ct.code == 2 else k
                M = np.diag([p.m1 + (c.m_c if ct.code != 2 else 0.0), p.m2])
                C = head_frame_C + np.diag([c.c_c if ct.code != 2 else 0.0, 0.0])
                Kk = head_frame_K + np.diag([kc, 0.0])
            lams.append(_second_order_eigs(M, C, Kk))
            if c.m_c > 0:  # the catenary point alone, free
                lams.append(_second_order_eigs(np.array([[c.m_c]]), np.array([[c.c_c]]), np.array([[k]])))
            elif c.c_c > 0:  # first-order catenary point, free and (penalty) in contact
                lams.append(np.array([-k / c.c_c, -(k + ct.stiffness) / (c.c_c + ct.damping)]))
        return np.concatenate(lams)


def _second_order_eigs(M, C, Kk):
    n = M.shape[0]
    Minv = np.linalg.inv(M)
    A = np.block([[np.zeros((n, n)), np.eye(n)], [-Minv @ Kk, -Minv @ C]])
    return np.linalg.eigvals(A)


def _rk4_amplification(z):
    return np.abs(1 + z + z**2 / 2 + z**3 / 6 + z**4 / 24)


def rk4_dt_limit(system: System) -> float:
    """Largest dt [s] for which RK4 is stable on every eigenvalue of the system."""
    lam = system.eigenvalues()
    lam = lam[np.abs(lam) > 0]

    def stable(dt):
        return np.all(_rk4_amplification(lam * dt) <= 1 + 1e-12)

    lo, hi = 0.0, 10.0 / np.max(np.abs(lam))
    while stable(hi):
        lo, hi = hi, 2 * hi
    for _ in range(30):  # to ~1e-8 relative
        mid = 0.5 * (lo + hi)
        lo, hi = (mid, hi) if stable(mid) else (lo, mid)
    return lo


@dataclass(frozen=True)
class SimulationSettings:
    speed_kmh: float  #: train speed [km/h]
    spans: int = 20  #: distance travelled [spans]
    transient_spans: int = 10  #: discarded at the start [spans]
    dt: float = 1e-4  #: RK4 time step [s]
    record: bool = False  #: keep the time series
    lowpass_hz: float | None = None  #: also give statistics of the force low-passed at this frequency [Hz]

    def validate(self) -> "SimulationSettings":
        if not (np.isfinite(self.speed_kmh) and self.speed_kmh > 0):
            raise ParameterError("speed_kmh", self.speed_kmh, "must be a positive speed [km/h]")
        if int(self.spans) != self.spans or self.spans < 1:
            raise ParameterError("simulation.spans", self.spans, "must be an integer >= 1")
        if int(self.transient_spans) != self.transient_spans or not 0 <= self.transient_spans < self.spans:
            raise ParameterError("simulation.transient_spans", self.transient_spans,
                                 f"must be an integer in [0, simulation.spans={self.spans})")
        if not (np.isfinite(self.dt) and self.dt > 0):
            raise ParameterError("solver.dt", self.dt, "must be a positive time step [s]")
        if self.lowpass_hz is not None and not (self.lowpass_hz > 0):
            raise ParameterError("simulation.lowpass_hz", self.lowpass_hz, "must be a positive frequency [Hz]")
        return self

    @property
    def speed(self) -> float:
        """[m/s]"""
        return self.speed_kmh / 3.6


def static_state(system: System) -> tuple[np.ndarray, int]:
    """Static equilibrium at x = 0 in contact: state vector and mode."""
    p, c = system.pantograph, system.catenary
    kc = float(system.stiffness(0.0))
    k = kc
    if system.contact.code == 2:  # penalty spring in series with the catenary
        k = kc * system.contact.stiffness / (kc + system.contact.stiffness)
    A = np.array([[p.k1 + k, -p.k1], [-p.k1, p.k1 + p.k2]])
    y1, y2 = np.linalg.solve(A, [p.F1 + k * c.F_c / kc, p.F2])
    mu = k * (y1 - c.F_c / kc)
    yc = y1 if system.contact.code != 2 else (mu + c.F_c) / kc
    s0 = np.array([yc, 0.0, y1, 0.0, y2, 0.0])
    return s0, (1 if mu >= 0 else 0)


@dataclass(frozen=True)
class SimulationResult:
    stats: dict
    t: np.ndarray | None = None  #: [s]
    x: np.ndarray | None = None  #: [m]
    force: np.ndarray | None = None  #: contact force [N]
    state: np.ndarray | None = None  #: (n, 6) y_c, v_c, y_1, v_1, y_2, v_2 [m, m/s]
    contact: np.ndarray | None = None  #: 1 in contact
    steps: int = 0

    def timeseries(self) -> dict:
        """Columns of the time series with units in their names."""
        return {"t_s": self.t, "x_m": self.x, "f_N": self.force, "y_c_m": self.state[:, 0],
                "y_1_m": self.state[:, 2], "y_2_m": self.state[:, 4], "contact": self.contact}


def simulate(system: System, settings: SimulationSettings, initial=None) -> SimulationResult:
    """Run one case with fixed-step RK4 (compiled kernel).

    ``initial``: optional (state, mode) replacing the static equilibrium at x = 0.
    """
    system.validate()
    settings.validate()
    dt_max = rk4_dt_limit(system)
    if settings.dt > dt_max:
        raise ParameterError("solver.dt", settings.dt,
                             f"exceeds the RK4 stability limit {dt_max:.3e} s of this system "
                             f"(highest eigenvalue |lambda| = {np.max(np.abs(system.eigenvalues())):.4g} 1/s)")
    V = settings.speed
    L = system.stiffness.period
    n_steps, i_window = step_counts(settings, L)
    s0, mode0 = static_state(system) if initial is None else (np.asarray(initial[0], float), int(initial[1]))
    record = settings.record or settings.lowpass_hz is not None
    stats, mu, st, ct = K.simulate_kernel(
        system.parameter_tuple(), int(system.contact.code), system.stiffness.x, system.stiffness.k,
        system.stiffness.geometry(), float(V), float(settings.dt), int(n_steps), int(i_window),
        tuple(float(v) for v in s0), int(mode0), bool(record))
    out = kernel_statistics(stats)
    if settings.lowpass_hz is not None:
        out.update(lowpass_statistics(mu[i_window:], settings.dt, settings.lowpass_hz))
    if not settings.record:
        return SimulationResult(out, steps=n_steps)
    t = np.arange(n_steps + 1) * settings.dt
    return SimulationResult(out, t, V * t, mu, st, ct, steps=n_steps)


def step_counts(settings: SimulationSettings, span: float) -> tuple[int, int]:
    """(steps to travel ``spans``, first sample of the steady window)."""
    V, dt = settings.speed, settings.dt
    n_steps = math.ceil(settings.spans * span / V / dt - 1e-9)
    i_window = math.ceil(settings.transient_spans * span / V / dt - 1e-9)
    return n_steps, i_window


def kernel_statistics(stats: np.ndarray) -> dict:
    n = stats[K.S_COUNT]
    mean = stats[K.S_SUM] / n
    std = math.sqrt(max(stats[K.S_SUMSQ] / n - mean * mean, 0.0))
    return _stat_dict(stats[K.S_MAX], stats[K.S_MIN], mean, std, stats[K.S_FREE] / n, int(stats[K.S_LOSSES]))


def _stat_dict(fmax, fmin, mean, std, loss_fraction, n_losses, suffix=""):
    return {
        f"f_max{suffix}_N": float(fmax), f"f_min{suffix}_N": float(fmin), f"f_p2p{suffix}_N": float(fmax - fmin),
        f"f_mean{suffix}_N": float(mean), f"f_std{suffix}_N": float(std),
        f"f_stat_max{suffix}_N": float(mean + 3 * std), f"f_stat_min{suffix}_N": float(mean - 3 * std),
        **({"loss_fraction": float(loss_fraction), "n_losses": int(n_losses)} if not suffix else {}),
    }


def window_statistics(force: np.ndarray, in_contact: np.ndarray) -> dict:
    """The statistics of :data:`STAT_COLUMNS` from a sampled force and contact flag."""
    losses = int(np.count_nonzero(in_contact[:-1].astype(bool) & ~in_contact[1:].astype(bool)))
    return _stat_dict(force.max(), force.min(), force.mean(), force.std(),
                      1.0 - np.mean(in_contact.astype(bool)), losses)


def lowpass_statistics(force: np.ndarray, dt: float, cutoff_hz: float) -> dict:
    """Statistics of the force after a zero-phase 4th-order Butterworth low-pass
    (EN 50317/50318 practice: 0-20 Hz), columns ``f_*_lp_N``."""
    from scipy.signal import butter, sosfiltfilt

    sos = butter(4, cutoff_hz, fs=1.0 / dt, output="sos")
    f = sosfiltfilt(sos, force)
    return _stat_dict(f.max(), f.min(), f.mean(), f.std(), 0.0, 0, suffix="_lp")
