"""Type stubs of ``tubdrum._core``, the Rust extension (rust/tubdrum-py). Users call the Python API
(``tubdrum.Machine`` and friends); these stubs give editors and type checkers the binding's
signatures. ``tests/test_core_stub.py`` checks that every function and method here exists in the
extension with the same parameters, and the other way round.

Every function releases the GIL. Errors are the classes of ``tubdrum.errors``; long calls raise
KeyboardInterrupt on Ctrl-C. Units are SI: rad/s, m, rad, N, kg.
"""

from typing import Any, Callable, Optional, Sequence, TypedDict

import numpy as np
import numpy.typing as npt

__version__: str
REFERENCE_TOML: str
WHIRL_TOLERANCE: float
STABILITY_TOLERANCE: float
MAX_SPEED: float
MAX_LENGTH: float
AUDIT_DEFAULT_LIMITS: dict[str, float]

FloatArray = npt.NDArray[np.float64]
ComplexArray = npt.NDArray[np.complex128]
Progress = Optional[Callable[[int], Any]]
#: (amount, mass, radius, axial, phase_deg) of one unbalance; None where not given
UnbalanceTuple = tuple[Optional[float], Optional[float], Optional[float], Optional[float], float]

# ----------------------------------------------------------------------------------------------
# Result types: what each call returns (plain dicts of numpy arrays). ``tests/test_core_results.py``
# calls every function and checks that the keys are exactly these, nested ones included.
# k: speeds (or path points, or samples), n: modes, e: support elements (springs, then dampers).

class MatricesDict(TypedDict):
    M: FloatArray  # (6, 6) kg, kg·m
    G: FloatArray  # (6, 6) G(ω)
    D: FloatArray  # (6, 6) N·s/m
    A: FloatArray  # (6, 6) N/m, with accel·K_ω̇
    A_geometric: FloatArray  # (6, 6) the part of A from gravity and tension

class UndampedModesDict(TypedDict):
    eigenvalues: FloatArray  # (n,) ω², 1/s²
    frequencies_hz: FloatArray  # (n,)
    shapes: FloatArray  # (6, n) M-normalised
    rigid_body: npt.NDArray[np.bool_]  # (n,)

class MachineInfo(TypedDict):
    name: Optional[str]
    spring_names: list[str]
    damper_names: list[str]
    probes: list[tuple[str, list[float]]]
    speed_rpm: list[float]
    profile: list[tuple[float, float]]
    tub_mass: float
    drum_mass: float
    drum_polar_inertia: float  # J_p, kg·m²
    total_mass: float
    center_of_mass: list[float]
    drum_center: list[float]
    paper_projection: bool
    gravity: float
    static_load: bool
    unbalances: list[tuple[float, float, float]]  # (U kg·m, axial m, phase rad)
    damper_friction: list[Optional[tuple[float, Optional[float]]]]  # (F_f N, k_m N/m or None) per damper
    stops: list[Any]
    cabinet: bool  # a [cabinet] on [[foot]] entries: the 12-coordinate model
    foot_names: list[str]

class CabinetStaticDict(TypedDict):
    q: FloatArray  # (12,) the tub's six (absolute), then the cabinet's, m and rad
    foot_forces: FloatArray  # (n_feet, 3) N, the floor's static reaction on each foot
    weight: float  # N, the whole machine's
    link_maps: FloatArray  # (e, 3, 12) q -> relative displacement of each element's ends
    link_tensors: FloatArray  # (e, 3, 3) K or H, world axes
    cabinet_points: FloatArray  # (e, 3) each element's cabinet end, m
    foot_maps: FloatArray  # (n_feet, 3, 12)
    foot_names: list[str]
    center: list[float]  # the cabinet's centre, m

class CabinetResponseDict(TypedDict, total=False):
    q: ComplexArray  # (k, 12)
    foot_forces: ComplexArray  # (k, n_feet, 3) N, the floor's reaction on each foot
    support_forces: ComplexArray  # (k, e, 3) N, each element's force on the cabinet

class CabinetForcesDict(TypedDict):
    foot_forces: ComplexArray  # (k, n_feet, 3) N
    support_forces: ComplexArray  # (k, e, 3) N

class WalkingDict(TypedDict):
    margin: FloatArray  # (k, n_feet) N, min over a revolution of mu N - |F_t|
    min_normal: FloatArray  # (k, n_feet) N
    yaw_margin: FloatArray  # (k,) N m
    slip_speeds: FloatArray  # (n_feet,) rad/s, NaN: never
    lift_off_speeds: FloatArray  # (n_feet,) rad/s, NaN: never
    yaw_slip_speed: Optional[float]
    walk_speed: Optional[float]
    static_normal: FloatArray  # (n_feet,) N
    min_margin: FloatArray  # (n_feet,) N, the smallest over the range, refined between grid speeds
    min_yaw_margin: float  # N m, likewise
    speeds: FloatArray  # (k,) rad/s

class StaticEquilibriumDict(TypedDict):
    q: FloatArray  # (6,) from the drawn configuration, m and rad
    tensions: FloatArray  # (n_springs,) N
    weight_shares: FloatArray  # (e,)
    spring_forces: FloatArray  # (n_springs, 3) N on the tub, world axes
    A_geometric: FloatArray  # (6, 6)

class ModesDict(TypedDict):
    speed: float
    eigenvalues: ComplexArray  # (n,) 1/s
    shapes: ComplexArray  # (6, n)
    whirl_index: FloatArray  # (n,)
    energy: FloatArray  # (n, 6) kinetic-energy shares
    real_eigenvalues: FloatArray
    zero_eigenvalues: int

class CriticalSpeedsDict(TypedDict):
    speed: FloatArray  # rad/s
    harmonic: FloatArray
    branch: npt.NDArray[np.int64]
    eigenvalues: ComplexArray
    shapes: ComplexArray
    whirl_index: FloatArray
    energy: FloatArray

class CampbellDict(TypedDict):
    eigenvalues: ComplexArray  # (k, n) NaN where a branch is absent
    whirl_index: FloatArray  # (k, n)
    energy: FloatArray  # (k, n, 6)
    tracking_mac: FloatArray  # (k, n)
    harmonics: list[float]
    critical: CriticalSpeedsDict
    speeds: FloatArray  # (k,) rad/s

class ConnectivityDict(TypedDict):
    frequencies_hz: FloatArray
    rigid_body: npt.NDArray[np.bool_]
    spread: float
    energy: FloatArray
    purity: FloatArray
    normalized_stiffness: FloatArray
    coupling: FloatArray
    threshold: float
    significant: list[tuple[int, int, float, list[str]]]  # (i, j, c_ij, causes)

class SupportAmplitudesDict(TypedDict):
    support_forces: ComplexArray  # (k, e, 3) N
    total_force: ComplexArray  # (k, 3) N
    total_moment: ComplexArray  # (k, 3) N·m about O
    n_supports: int

class UnbalanceResponseDict(SupportAmplitudesDict):
    q: ComplexArray  # (k, 6)

class HarmonicBalanceDict(TypedDict):
    path_speeds: FloatArray  # (k,) rad/s, may turn back at folds
    q: ComplexArray  # (k, 6)
    stable: npt.NDArray[np.bool_]
    growth: FloatArray  # largest Floquet growth rate, 1/s
    fold: npt.NDArray[np.bool_]
    elongations: FloatArray  # (k, n_friction) m
    friction_dampers: list[int]
    support_forces: ComplexArray
    total_force: ComplexArray
    total_moment: ComplexArray
    steps: int
    rejected: int
    newton_iterations: int
    model: str

class MultiHarmonicBalanceDict(HarmonicBalanceDict):
    harmonics: ComplexArray  # (k, H + 1, 6) harmonics 0..H of q - q_s
    residuals: FloatArray  # (k,) relative
    iterations: npt.NDArray[np.uint64]  # (k,) Newton iterations per point
    jacobians: int
    samples: int
    skipped_speeds: FloatArray  # rad/s

class HarmonicBalanceBatchDict(TypedDict):
    peak: FloatArray
    peak_speed: FloatArray
    end: FloatArray
    end_force: FloatArray
    folds: list[int]
    unstable: list[int]

class SweepDict(TypedDict, total=False):
    """reduce "max" / "at": values and at_speed; reduce "full": full."""
    values: FloatArray  # (variants, dim) m
    at_speed: FloatArray  # (variants, dim) rad/s
    full: ComplexArray  # (variants, k, dim)

class TransientDict(TypedDict):
    """A run's history. A nonlinear run's dict also holds DrumStatesDict's and
    TransientOutputsDict's keys (computed during the run); a linear run's are computed on demand
    (transient_profile_eval, transient_linear_outputs)."""
    method: str
    model: str
    t: FloatArray  # (k,) s
    q: FloatArray  # (k, 6)
    qdot: FloatArray  # (k, 6)
    n_dampers: int
    n_stops: int
    step: Optional[float]
    n_steps: int
    n_rejected: int
    n_rhs: int

class DrumStatesDict(TypedDict):
    theta: FloatArray  # (k,) rad
    speed: FloatArray  # (k,) rad/s
    accel: FloatArray  # (k,) rad/s²

class TransientOutputsDict(TypedDict, total=False):
    """All keys from a nonlinear run and from transient_linear_outputs with every part;
    "pose", "support_forces" or the rest ("contact") when fewer parts are asked for."""
    pose: FloatArray  # (k, 6) from the drawn configuration
    support_forces: FloatArray  # (k, e, 3) N
    damper_forces: FloatArray  # (k, n_dampers) N
    stop_forces: FloatArray  # (k, n_stops) N
    stop_impacts: list[int]
    stop_peak_forces: list[float]
    stop_min_gaps: list[float]

class ClearanceDict(TypedDict):
    speeds: FloatArray  # (k,) rad/s
    margin: FloatArray  # (k, n_stops) m
    excursion: FloatArray  # (k, n_stops) m
    static_approach: list[float]  # (n_stops,) m
    clearance: list[float]  # (n_stops,) m
    first_contact_speed: list[Optional[float]]  # rad/s or None per stop

class BalancerTransientDict(TransientDict, DrumStatesDict, TransientOutputsDict):
    balancer_angles: FloatArray  # (k, n_balls) rad on the drum
    balancer_rates: FloatArray
    static_pose: FloatArray

class BalancerDeviceDict(TypedDict):
    kind: str
    rings: list[tuple[float, float, float, int, int]]
    particles: list[int]

class BalancerSteadyStateDict(TypedDict):
    speed: float
    state: FloatArray
    angles: FloatArray
    multipliers: ComplexArray
    spectral_radius: float
    iterations: int
    residual: float

class PrincipalDict(TypedDict):
    values: list[float]
    axes: FloatArray
    angles_deg: list[float]

class ElementAxesDict(TypedDict):
    axis_points: FloatArray
    axis_directions: FloatArray
    axis_magnitudes: list[float]
    axis_pitches: list[float]
    pairwise_distances: list[float]
    center: list[float]
    center_distances: list[float]
    is_main_center: bool
    principal: PrincipalDict

class AuditElementDict(TypedDict):
    name: str
    kind: str
    attach: list[float]
    tensor: FloatArray

class AuditGeometryDict(TypedDict):
    system_center_of_mass: list[float]
    drum_center: list[float]
    tub_principal: PrincipalDict
    system_principal: PrincipalDict
    stiffness: ElementAxesDict
    damping: ElementAxesDict
    axis_offset: float
    spin_axis_angle_deg: float
    drum_offset: float
    tub_inertia: FloatArray
    elements: list[AuditElementDict]

class AuditMetricsDict(TypedDict):
    peak_amplitude: list[float]
    peak_amplitude_speed: list[float]
    top_speed_amplitude: list[float]
    peak_force: float
    peak_force_speed: float
    top_speed_force: float

class AuditCorrectionDict(TypedDict):
    rule: str
    how: str
    M: FloatArray
    A: FloatArray
    D: FloatArray
    metrics: AuditMetricsDict
    machine: "Machine"

class AuditRuleDict(TypedDict):
    id: str
    name: str
    unit: str  # "m" or "deg"
    limit_name: str
    value: float  # inf where undefined (no centre), NaN where the rule does not apply
    limit: float
    applies: bool
    passed: bool
    terms: list[tuple[str, float, str, str]]  # (symbol, SI value, unit, what it couples)

class AuditRunDict(TypedDict):
    geometry: AuditGeometryDict
    base: AuditMetricsDict
    corrections: list[AuditCorrectionDict]
    rules: list[AuditRuleDict]
    centrifugal: list[tuple[str, float, str, str]]

class LayoutsDict(TypedDict):
    peak_amplitude: FloatArray  # (layouts, points) m; NaN where a layout failed
    top_speed_amplitude: FloatArray
    peak_amplitude_speed: FloatArray
    peak_force: FloatArray
    peak_force_speed: FloatArray
    top_speed_force: FloatArray
    max_natural_hz: FloatArray
    ok: npt.NDArray[np.bool_]
    errors: list[Optional[str]]

class DemodulatedBlocksDict(TypedDict):
    amplitudes: ComplexArray  # (blocks, harmonics)
    mean: FloatArray
    speed: FloatArray
    duration: FloatArray
    samples: FloatArray
    noise: FloatArray
    sigma: FloatArray
    speed_variation: FloatArray
    end: npt.NDArray[np.int64]
    restarts: npt.NDArray[np.int64]
    dtype: str

class EstimateFlagsDict(TypedDict):
    ill_conditioned: bool
    near_resonance: bool
    low_signal: bool
    poor_fit: bool
    uncertainty_unknown: bool

class EstimateDict(TypedDict):
    planes: FloatArray
    plane_amounts: ComplexArray
    amount: float
    phase: float
    axial: float
    couple: complex
    amount_sigma: float
    phase_sigma: float
    axial_sigma: float
    relative_residual: float
    fit_ratio: float
    condition: float
    sensitivity: float
    measurements: int
    flags: EstimateFlagsDict
    valid: bool

class SpeedLimitDict(TypedDict):
    top_speed: float
    advice: str
    limited_by: str
    violation_speed: float
    passage_peak: tuple[float, float]
    passage_force: tuple[float, float]
    excursion_at_top: float
    force_at_top: float


class CabinetSimulateDict(TypedDict):
    t: FloatArray  # (k,) s
    q: FloatArray  # (k, 12)
    qdot: FloatArray  # (k, 12)
    foot_forces: FloatArray  # (k, n_feet, 3) N, the floor's reaction, static part included
    slide: FloatArray  # (k, n_feet, 2) m
    first_slip: list[Optional[float]]  # s, per foot
    first_lift: list[Optional[float]]
    steps: int
    step: float
    model: str

class Machine:
    """A validated machine (immutable): scenario plus the f64 core model."""

    @staticmethod
    def from_toml(text: str) -> "Machine": ...
    @staticmethod
    def from_dict(d: dict[str, Any]) -> "Machine": ...
    def to_dict(self) -> dict[str, Any]: ...
    def to_toml(self) -> str: ...
    def with_changes(self, changes: Sequence[tuple[str, Any]]) -> "Machine": ...
    def resolve_path(self, path: str, field: str = "path") -> list[tuple[str, Any]]: ...
    def matrices(self, speed: float = 0.0, accel: float = 0.0) -> MatricesDict: ...
    def forcing(self, speed: float) -> ComplexArray: ...
    def forcing_at(self, theta: float, speed: float, accel: float) -> FloatArray: ...
    def undamped_modes(self) -> UndampedModesDict: ...
    def info(self) -> MachineInfo: ...
    def static_equilibrium(self) -> StaticEquilibriumDict: ...
    def nonlinear_acceleration(self, pose: Sequence[float], pose_rate: Sequence[float], theta: float, speed: float,
                               accel: float) -> FloatArray: ...
    def point_motion(self, poses: FloatArray, point: Sequence[float], rates: Optional[FloatArray] = None) -> FloatArray: ...
    def point_map(self, point: Sequence[float]) -> FloatArray: ...

def modes(machine: Machine, speed: float, solver: str = "schur") -> ModesDict: ...
def campbell(machine: Machine, speeds: FloatArray, harmonics: Sequence[float] = ..., solver: str = "schur",
             progress: Progress = None) -> CampbellDict: ...
def undamped_critical_speeds(machine: Machine, harmonic: float = 1.0) -> FloatArray: ...
def connectivity(machine: Machine, threshold: float = ...) -> ConnectivityDict: ...
def unbalance_response(machine: Machine, speeds: FloatArray, unbalances: Optional[Sequence[UnbalanceTuple]] = None,
                       supports: bool = True) -> UnbalanceResponseDict: ...
def support_amplitudes(machine: Machine, speeds: FloatArray, q: ComplexArray) -> SupportAmplitudesDict: ...
def harmonic_balance(machine: Machine, speeds: FloatArray, stops: bool = False) -> HarmonicBalanceDict: ...
def multi_harmonic_balance(machine: Machine, speeds: FloatArray, harmonics: int, stops: bool = False,
                           samples: Optional[int] = None) -> MultiHarmonicBalanceDict: ...
def multi_harmonic_point(machine: Machine, harmonics: ComplexArray, point: Sequence[float], samples: int) -> ComplexArray: ...
def with_friction_state(machine: Machine, state: str) -> Machine: ...
def describing_function(force: float, mount_stiffness: Optional[float], amplitudes: FloatArray) -> tuple[FloatArray, FloatArray]: ...
def harmonic_balance_batch(machines: Sequence[Machine], speeds: FloatArray, point: Optional[Sequence[float]] = None,
                           progress: Optional[Callable[[int], Any]] = None) -> HarmonicBalanceBatchDict: ...
def sweep(machine: Machine, paths: Sequence[str], speeds: FloatArray, output: str = "q",
          point: Optional[Sequence[float]] = None, reduce: str = "max", at: float = 0.0,
          grid: Optional[Sequence[Sequence[Any]]] = None, rows: Optional[Sequence[Sequence[Any]]] = None,
          samples: Optional[FloatArray] = None, chunk: int = 0, threads: Optional[int] = None,
          max_bytes: float = 1.0e9, progress: Progress = None) -> SweepDict: ...
def transient_profile_check(kind: str, points: Sequence[tuple[float, float]]) -> None: ...
def transient_profile_eval(kind: str, points: Sequence[tuple[float, float]], t: FloatArray) -> tuple[FloatArray, FloatArray, FloatArray]: ...
def transient_simulate(machine: Machine, kind: str, points: Sequence[tuple[float, float]], t_end: float,
                       t_eval: Optional[FloatArray] = None, method: str = ..., rtol: float = 1e-8,
                       atol: Optional[float] = None, step: Optional[float] = None, rho_inf: float = 0.9,
                       q0: Optional[Sequence[float]] = None, qdot0: Optional[Sequence[float]] = None,
                       accelerations: bool = False, model: str = "linear") -> TransientDict: ...
def clearance_margins(machine: Machine, speeds: FloatArray, orbits: ComplexArray) -> ClearanceDict: ...
def clearance_periodic(machine: Machine, speeds: FloatArray, orbits: ComplexArray) -> ClearanceDict: ...
def clearance_linear(machine: Machine, speeds: FloatArray) -> ClearanceDict: ...
def transient_steady_state(machine: Machine, speeds: FloatArray) -> ComplexArray: ...
def transient_linear_outputs(machine: Machine, q: FloatArray, qdot: FloatArray,
                             parts: Optional[Sequence[str]] = None) -> TransientOutputsDict: ...
def balancer_devices(machine: Machine) -> list[BalancerDeviceDict]: ...
def balancer_steady_state(machine: Machine, speed: float) -> BalancerSteadyStateDict: ...
def balancer_stability_boundary(machine: Machine, lo: float, hi: float, n_scan: int = 16) -> Optional[float]: ...
def balancer_simulate(machine: Machine, kind: str, points: Sequence[tuple[float, float]], t_end: float,
                      t_eval: Optional[FloatArray] = None, method: str = ..., rtol: float = 1e-8,
                      atol: Optional[float] = None, step: Optional[float] = None,
                      q0: Optional[Sequence[float]] = None, qdot0: Optional[Sequence[float]] = None,
                      accelerations: bool = False, model: str = "nonlinear",
                      angles0: Optional[Sequence[float]] = None) -> BalancerTransientDict: ...
def audit_geometry(machine: Machine, meet_tol: float = 1e-6) -> AuditGeometryDict: ...
def audit_run(machine: Machine, points: FloatArray, speeds: FloatArray, meet_tol: float = 1e-6,
              refine: bool = True, limits: Sequence[tuple[str, float]] = ...) -> AuditRunDict: ...
def evaluate_layouts(machine: Machine, paths: Sequence[str], values: FloatArray, points: FloatArray,
                     speeds: FloatArray, refine: bool = False, with_modes: bool = False) -> LayoutsDict: ...
def response_curves(machine: Machine, point: FloatArray, speeds: FloatArray) -> tuple[ComplexArray, ComplexArray]: ...
def refined_peaks(machine: Machine, speeds: FloatArray, measures: Sequence[tuple[str, int, Sequence[float]]],
                  unbalances: Optional[Sequence[UnbalanceTuple]] = None) -> tuple[FloatArray, FloatArray]: ...
# the cabinet's 12-coordinate model (tubdrum.cabinet)
def cabinet_matrices(machine: Machine, speed: float = 0.0, accel: float = 0.0) -> MatricesDict: ...
def cabinet_simulate(machine: Machine, kind: str, points: Sequence[tuple[float, float]], t_end: float, step: float,
                     every: int = 1, q0: Optional[Sequence[float]] = None, qdot0: Optional[Sequence[float]] = None,
                     contacts: bool = True) -> CabinetSimulateDict: ...
def cabinet_forcing(machine: Machine, speed: float) -> ComplexArray: ...
def cabinet_forcing_at(machine: Machine, theta: float, speed: float, accel: float) -> FloatArray: ...
def cabinet_static(machine: Machine) -> CabinetStaticDict: ...
def cabinet_point_map(machine: Machine, point: Sequence[float]) -> FloatArray: ...
def cabinet_undamped_modes(machine: Machine) -> UndampedModesDict: ...
def cabinet_modes(machine: Machine, speed: float) -> ModesDict: ...
def cabinet_campbell(machine: Machine, speeds: FloatArray, harmonics: Sequence[float] = ...) -> CampbellDict: ...
def cabinet_response(machine: Machine, speeds: FloatArray, forces: bool = True) -> CabinetResponseDict: ...
def cabinet_forces(machine: Machine, speeds: FloatArray, q: ComplexArray) -> CabinetForcesDict: ...
def cabinet_walking(machine: Machine, speeds: FloatArray) -> WalkingDict: ...

class FirmwareDemodulator:
    """The core's streaming synchronous demodulator (tubdrum_core::firmware::demod) in f32 or f64;
    the block in progress carries over from one ``process`` call to the next."""

    def __init__(self, sample_interval: float, revolutions: int = 4, harmonics: int = 1, dtype: str = "f64") -> None: ...
    @property
    def dtype(self) -> str: ...
    @property
    def harmonics(self) -> int: ...
    def reset(self) -> None: ...
    def process(self, samples: FloatArray, theta: FloatArray, restart: bool = False) -> DemodulatedBlocksDict: ...

class FirmwareEstimator:
    """The core's two-plane unbalance estimator and safe top speed on a machine's linear model,
    built once in f32 or f64."""

    def __init__(self, machine: Machine, dtype: str = "f64") -> None: ...
    @property
    def dtype(self) -> str: ...
    def estimate(self, points: FloatArray, directions: FloatArray, quantities: Sequence[str], speeds: FloatArray,
                 amplitudes: ComplexArray, sigmas: FloatArray, planes: Sequence[float], max_condition: float = 20.0,
                 max_sensitivity: float = 2.0, min_snr: float = 10.0, max_residual: float = 0.25,
                 tilt_correction: bool = True) -> EstimateDict: ...
    def safe_top_speed(self, plane_amounts: ComplexArray, planes: Sequence[float], point: Sequence[float],
                       clearance: float, force_limit: float, top_speed: float, useful_speed: float = 0.0,
                       n_speeds: int = 400, passage_margin: float = 1.1) -> SpeedLimitDict: ...
