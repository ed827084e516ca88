"""Structured-config schemas (Hydra ConfigStore): a wrong type or an unknown key fails
at compose time. Value checks (signs, ranges) are the physics validators' job."""
from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any, Dict, List, Optional

from hydra.core.config_store import ConfigStore
from omegaconf import MISSING


@dataclass
class WireConf:
    tension: float = MISSING  # [N]
    linear_mass: float = MISSING  # [kg/m]
    clamp_mass: float = 0.0  # [kg]
    bending_stiffness: Optional[float] = None  # [N m^2] EI (FE model)


@dataclass
class MessengerConf(WireConf):
    support_stiffness: Optional[float] = None  # [N/m] messenger support in the FE dynamics


@dataclass
class SpectralDensityConf:
    frequency_per_m: Optional[List[float]] = None  # [1/m] spatial frequencies, increasing
    density_m3: Optional[List[float]] = None  # [m^2 / (1/m)] one-sided PSD at each


@dataclass
class HeightProfileConf:
    """FE: the contact wire's dz(x) in the contact gap (catstudy.catenary.fe.irregular): a
    file (two columns x [m], dz [m]), a band-limited random profile, or a spectral density.
    Every field unset: the ideal wire. A typed node, so that a dotted key
    (``catenary.contact_wire.height_profile.file=PATH``) and a grid over one work."""
    file: Optional[str] = None  # measured (x [m], dz [m]); stored absolute with its sha256
    sha256: Optional[str] = None  # of the file's bytes: computed when the case is identified, checked when given
    sigma: Optional[float] = None  # [m] standard deviation (band-limited random)
    wavelength_min: Optional[float] = None  # [m]
    wavelength_max: Optional[float] = None  # [m]
    psd: Optional[SpectralDensityConf] = field(default_factory=SpectralDensityConf)
    seed: Optional[int] = None  # random profiles
    dx: Optional[float] = None  # [m] sampling of a random profile


@dataclass
class ContactWireConf(WireConf):
    support: str = "free"  # free | fixed | spring
    support_stiffness: float = 0.0  # [N/m]
    presag: Any = 0.0  # [m] mid-span value, or a list of heights per dropper (FE)
    height_errors: Any = None  # FE: [m] upward offset per dropper of the section (list) or {sigma [m], seed}
    height_profile: Optional[HeightProfileConf] = field(default_factory=HeightProfileConf)  # FE: dz(x) in the contact gap


@dataclass
class DropperConf:
    linear_mass: float = 0.0  # [kg/m]
    tension_only: bool = False
    axial_stiffness: Optional[float] = None  # [N] EA (FE model)


@dataclass
class RayleighConf:
    alpha: float = 0.0  # [1/s] mass-proportional
    beta: float = 0.0  # [s] stiffness-proportional


@dataclass
class StitchWireConf:
    """FE model: a stitch wire at every interior support (catstudy.catenary.fe.params.FEStitchWire)."""
    length: float = 0.0  # [m]; 0: no stitch wire
    tension: Optional[float] = None  # [N]
    linear_mass: Optional[float] = None  # [kg/m]
    bending_stiffness: Optional[float] = None  # [N m^2]
    clamp_mass: float = 0.0  # [kg] each of its two clamps on the messenger


@dataclass
class OverlapConf:
    """FE model: an overlap between two tension lengths (catstudy.catenary.fe.params.FEOverlap)."""
    n_spans: int = 0  # spans where both tension lengths run; 0: one tension length
    at_span: Optional[int] = None  # index of the overlap's first span
    uplift_at_anchor_m: Optional[float] = None  # [m] out-running wire above the working height at its last support


@dataclass
class CatenaryDynamicsConf:
    m_c: float = 0.0  # [kg]
    c_c: float = 0.0  # [N s/m]
    F_c: float = 0.0  # [N]


@dataclass
class CatenaryConf:
    name: str = MISSING
    span: float = MISSING  # [m]
    n_spans: int = MISSING
    droppers: List[float] = MISSING  # [m] within a span
    messenger: MessengerConf = field(default_factory=MessengerConf)
    contact_wire: ContactWireConf = field(default_factory=ContactWireConf)
    dropper: DropperConf = field(default_factory=DropperConf)
    system_height: float = MISSING  # [m]
    gravity: float = 9.81  # [m/s^2]
    dynamics: CatenaryDynamicsConf = field(default_factory=CatenaryDynamicsConf)
    damping: RayleighConf = field(default_factory=RayleighConf)  # FE model
    stitch_wire: StitchWireConf = field(default_factory=StitchWireConf)  # FE model; length 0: none
    overlap: OverlapConf = field(default_factory=OverlapConf)  # FE model (fe.method=direct); n_spans 0: none
    design_speed_kmh: Optional[float] = None  # [km/h] the OCL design speed: the S0 run of `catstudy assess` (not part of a case)
    provenance: Dict[str, Any] = field(default_factory=dict)


@dataclass
class PantographConf:
    """A 2-dof pantograph (m1 ... F2) or a lumped N-mass chain (masses ... F0)."""
    name: str = MISSING
    m1: Optional[float] = None  # [kg]
    c1: Optional[float] = None  # [N s/m]
    k1: Optional[float] = None  # [N/m]
    m2: Optional[float] = None  # [kg]
    c2: Optional[float] = None  # [N s/m]
    k2: Optional[float] = None  # [N/m]
    F2: Optional[float] = None  # [N]
    F1: float = 0.0  # [N]
    F2_amplitude: float = 0.0  # [N]
    F2_frequency: float = 0.0  # [Hz]
    masses: Optional[List[float]] = None  # [kg] head down
    stiffnesses: Optional[List[float]] = None  # [N/m], the last to the car body
    dampings: Optional[List[float]] = None  # [N s/m]
    F0: Optional[float] = None  # [N] static uplift on the lowest mass
    # aerodynamic uplift a V^2 + b V + c (V in km/h) on the head and on the frame (lowest mass)
    aero_head_a_N_per_kmh2: float = 0.0
    aero_head_b_N_per_kmh: float = 0.0
    aero_head_c_N: float = 0.0
    aero_frame_a_N_per_kmh2: float = 0.0
    aero_frame_b_N_per_kmh: float = 0.0
    aero_frame_c_N: float = 0.0
    provenance: Dict[str, Any] = field(default_factory=dict)


@dataclass
class StiffnessConf:
    name: str = MISSING  # nonsmooth | smooth | constant
    load: float = 100.0  # mu [N]
    points: Any = 501  # count over the span, or positions [m]
    span_index: Optional[int] = None  # default: centre span
    k_max: Optional[float] = None  # [N/m] smooth: given directly (no catenary computation)
    k_min: Optional[float] = None  # [N/m]
    k0: Optional[float] = None  # [N/m] smooth/constant: mean stiffness
    alpha: Optional[float] = None  # [-] smooth: variation coefficient


@dataclass
class SolverConf:
    name: str = "rk4"  # rk4 | reference
    dt: float = 1e-4  # [s]
    rtol: float = 1e-10  # reference only
    atol: float = 1e-13  # reference only


@dataclass
class SimulationConf:
    spans: int = 20
    transient_spans: int = 10
    lowpass_hz: Optional[float] = None  # [Hz], e.g. 20 (EN 50317)
    window_spans: Optional[List[int]] = None  # FE: evaluation window [first, end) in spans
    pantograph_positions_m: Optional[List[float]] = None  # FE: start positions, leading first


@dataclass
class ParallelConf:
    n_jobs: int = -1  # -1: every core of this process (its share in a joblib multirun or of Optuna's trial threads)
    backend: str = "auto"  # auto (threads where the kernels release the GIL, else loky) | threads | loky | dask | sequential
    scheduler: Optional[str] = None  # dask scheduler address, e.g. tcp://127.0.0.1:8786
    chunk_steps: float = 5.0e5  # integration steps per task (~0.1 s: joblib overhead ~1-2 %)
    progress: bool = True


@dataclass
class StoreConf:
    path: str = "results"
    timeseries: bool = False  # also store time series, keyed by case_id
    write: bool = True
    figures: Any = 2  # FE sweeps: figures of this many cases, spread over the sweep (first and last), in the run directory; all | none
    flush_seconds: float = 5.0  # results are written at least this often (what a kill can lose)


@dataclass
class SweepConf:
    print: str = "summary"  # the table a sweep prints: summary (all rows up to 40, else the first and last with counts) | all


@dataclass
class ReportConf:
    kind: str = "paper"  # paper | fidelity | pantograph_spacing | irregular_wire
    out_dir: str = "reports/paper"
    recompute: bool = True
    timeseries_speeds_kmh: List[float] = field(default_factory=lambda: [210.0, 320.0])
    include_calibrated: bool = True  # also report conf/catenary/manabe_calibrated.yaml
    source: Optional[str] = None  # any stored experiment: its force-against-speed figures only
    fidelity: Dict[str, Any] = field(default_factory=dict)  # report.kind=fidelity: see experiments/fidelity
    spacing: Dict[str, Any] = field(default_factory=dict)  # report.kind=pantograph_spacing


@dataclass
class BoundConf:
    low: float = MISSING
    high: float = MISSING
    log: bool = False


@dataclass
class OptimizeConf:
    target: str = "pantograph"  # pantograph | catenary (calibration)
    n_trials: int = 20
    n_jobs: int = 1  # trials in threads
    storage: Optional[str] = None  # RDB URL or journal:///file.log; default: SQLite optuna.db in store.path
    study_name: str = "pantograph"
    seed: int = 0
    model: str = "NSWC"
    objectives: List[str] = field(default_factory=lambda: ["worst_cv"])  # worst_cv | f_max | f_p2p | worst_stat_max
    constraints: List[str] = field(default_factory=lambda: ["no_loss"])  # no_loss | f_min_positive
    bounds: Dict[str, BoundConf] = field(default_factory=dict)
    pruning: bool = True
    write_conf: Optional[str] = None  # calibration: also write the calibrated catenary YAML to this path
    fit_claims: Optional[List[str]] = None  # calibration: the paper claims fitted (default: see study.calibration)


@dataclass
class FEConf:
    element_length: float = 0.25  # [m] largest beam element (never across a dropper or support)
    method: str = "cms"  # cms (component-mode synthesis, default) | modal (global modal basis) | direct (reference)
    modal_cutoff_hz: float = 120.0  # [Hz] highest natural frequency of the modal basis


@dataclass
class Config:
    experiment_name: str = "default"  # the store partition (and column "experiment")
    model: Optional[str] = None  # SSNC | SSWC | NSNC | NSWC, or derived from stiffness x contact
    models: List[str] = field(default_factory=list)  # several models in one sweep
    speed_kmh: float = 210.0
    speeds_kmh: List[float] = field(default_factory=lambda: [100.0, 150.0, 250.0, 320.0])
    grid: Dict[str, Any] = field(default_factory=dict)
    grid_zip: bool = False
    catenary: CatenaryConf = field(default_factory=CatenaryConf)
    pantograph: PantographConf = field(default_factory=PantographConf)
    pantographs: List[PantographConf] = field(default_factory=list)  # FE: one per start position
    stiffness: StiffnessConf = field(default_factory=StiffnessConf)
    contact: Dict[str, Any] = field(default_factory=dict)  # name + the model's own parameters
    fe: FEConf = field(default_factory=FEConf)
    assessment: Dict[str, Any] = field(default_factory=dict)  # EN 50367 / TSI criteria
    sensitivity: Dict[str, Any] = field(default_factory=dict)  # SALib problem, method, outputs
    solver: SolverConf = field(default_factory=SolverConf)
    simulation: SimulationConf = field(default_factory=SimulationConf)
    parallel: ParallelConf = field(default_factory=ParallelConf)
    store: StoreConf = field(default_factory=StoreConf)
    sweep: SweepConf = field(default_factory=SweepConf)
    report: ReportConf = field(default_factory=ReportConf)
    optimize: OptimizeConf = field(default_factory=OptimizeConf)


def register() -> None:
    cs = ConfigStore.instance()
    cs.store(name="catstudy_schema", node=Config)
