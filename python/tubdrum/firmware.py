"""The controller's algorithms from Python: the same core code the ``no_std`` firmware links.

Three steps, each the generic Rust function of ``tubdrum-core``'s ``firmware`` module run in the
precision chosen with ``dtype`` (``"f32"``, a controller's single-precision FPU, or ``"f64"``):

1. :class:`Demodulator` — synchronous (order-tracking) demodulation of a sensor signal against
   the drum angle θ: per block of whole revolutions, the k× amplitudes Yₖ of
   s(θ) = s₀ + Re(Σ Yₖ·e^{ikθ}), with the block's mean speed and a noise estimate.
2. :class:`Estimator` — least squares of measured 1× amplitudes on the model's influence
   coefficients (unit unbalance in each of two correction planes) → static and couple unbalance
   with uncertainty and validity flags; :meth:`Estimator.estimate_from_signals` runs 1 and 2 on
   recorded signals in one call.
3. :meth:`Estimator.safe_top_speed` — the highest top speed whose steady-state excursion at a
   point and whose transmitted force stay within limits, resonance passage included.

In f32 every input is rounded once to the nearest f32 and every result widens to f64 exactly:
the numbers are bit for bit those of the core in f32. Theory: docs/theory.md, section
"Firmware algorithms".

Examples
--------
>>> import numpy as np
>>> import tubdrum
>>> from tubdrum import firmware
>>> w = 30.0                                      # rad/s
>>> t = np.arange(4096) * 1e-3
>>> theta = w * t
>>> s = 0.3 * np.cos(theta + 0.5)                 # Y₁ = 0.3·e^{0.5i}
>>> b = firmware.Demodulator(1e-3, revolutions=4).process(s, theta)
>>> y1 = complex(b.amplitudes[0, 0])
>>> round(abs(y1), 4), round(float(np.angle(y1)), 4)
(0.3, 0.5)
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from . import _core
from .errors import ArgumentError
from .fmt import short_repr

__all__ = ["Sensor", "Blocks", "Demodulator", "UnbalanceEstimate", "SpeedLimit", "Estimator", "QUANTITIES"]

#: What a sensor measures along its direction at its tub point: its signal units.
QUANTITIES = {"displacement": "m", "velocity": "m/s", "acceleration": "m/s²"}


def _dtype(dtype) -> str:
    d = str(np.dtype(dtype)) if not isinstance(dtype, str) else dtype
    if d not in ("f32", "f64", "float32", "float64"):
        raise ArgumentError(f'dtype: must be "f32" or "f64" (got {dtype!r})')
    return "f32" if d in ("f32", "float32") else "f64"


def _model(kind: str, dtype: str) -> str:
    return f"{kind} (tubdrum-core firmware, {dtype})"


@dataclass(frozen=True)
class Sensor:
    """A tub-fixed sensor.

    Parameters
    ----------
    point : (3,) float, m — where it sits, in tub axes.
    direction : (3,) float — what it measures along (any non-zero length; the core normalises).
    quantity : str — "displacement" (m), "velocity" (m/s) or "acceleration" (m/s²; on a machine
        with gravity the specific force a tub-fixed accelerometer reads, tilt term included).
    name : str — a label for summaries.
    """

    point: tuple
    direction: tuple
    quantity: str = "acceleration"
    name: str = ""

    def __post_init__(self):
        for what in ("point", "direction"):
            v = np.asarray(getattr(self, what), dtype=float)
            if v.shape != (3,) or not np.all(np.isfinite(v)):
                raise ArgumentError(f"sensor.{what}: must be 3 finite numbers (got {getattr(self, what)!r})")
            object.__setattr__(self, what, tuple(float(x) for x in v))
        if not any(self.direction):
            raise ArgumentError("sensor.direction: must not be the zero vector")
        if self.quantity not in QUANTITIES:
            raise ArgumentError(f"sensor.quantity: must be one of {sorted(QUANTITIES)} (got {self.quantity!r})")


@dataclass
class Blocks:
    """Demodulated blocks of whole revolutions (one row per block).

    Attributes
    ----------
    amplitudes : (b, K) complex — Yₖ, k = 1 … K, signal units, 0-to-peak: s = Re(Yₖ·e^{ikθ}).
    mean : (b,) float — s₀, the block mean over angle.
    speed : (b,) float, rad/s — mean speed of the block (angle covered / duration).
    duration : (b,) float, s.
    samples : (b,) float — samples in the block (fractional: the boundary falls between samples).
    noise : (b,) float — rms of what is left after s₀ and the K orders (signal units).
    sigma : (b,) float — 2·noise/√samples, rms of the complex error of each Yₖ for white noise.
    speed_variation : (b,) float — (max − min)/mean of the angle step in the block.
    end : (b,) int — index of the sample that completed each block (in this call's arrays).
    restarts : (r,) int — samples rejected with ``restart=True`` (each restarts the block).
    dtype, model : str — the precision and what produced the numbers.
    """

    __repr__ = short_repr

    amplitudes: np.ndarray
    mean: np.ndarray
    speed: np.ndarray
    duration: np.ndarray
    samples: np.ndarray
    noise: np.ndarray
    sigma: np.ndarray
    speed_variation: np.ndarray
    end: np.ndarray
    restarts: np.ndarray
    dtype: str
    model: str

    def __len__(self) -> int:
        return len(self.speed)

    @property
    def speed_rpm(self) -> np.ndarray:
        """Block speeds, rpm."""
        return self.speed * 30.0 / np.pi


class Demodulator:
    """The core's streaming synchronous demodulator (``tubdrum_core::firmware::demod``).

    The k× amplitude of a block of n whole revolutions is Yₖ = (1/(π·n))·∫ s·e^{−ikθ} dθ, the
    trapezoidal rule over the drum **angle** (so a speed that ripples changes only the weights),
    the block boundary at exactly 2π·n interpolated between samples. State carries over between
    :meth:`process` calls, so a signal may arrive in pieces.

    Parameters
    ----------
    sample_interval : float, s — time between samples (gives the blocks' durations and speeds).
    revolutions : int — revolutions per block, ≥ 1.
    harmonics : int — orders demodulated, 1 … 4.
    dtype : "f32" or "f64".
    """

    def __init__(self, sample_interval: float, revolutions: int = 4, harmonics: int = 1, dtype="f64"):
        self.dtype = _dtype(dtype)
        self._native = _core.FirmwareDemodulator(float(sample_interval), int(revolutions), int(harmonics), self.dtype)

    @property
    def harmonics(self) -> int:
        """K, the orders demodulated."""
        return self._native.harmonics

    def reset(self) -> None:
        """Drops the block in progress (e.g. after a speed step)."""
        self._native.reset()

    def process(self, samples, theta, restart: bool = False) -> Blocks:
        """Feeds a whole signal in one call.

        Parameters
        ----------
        samples : (n,) float — the sensor signal (signal units).
        theta : (n,) float, rad — the drum angle at each sample, unwrapped or wrapped (only the
            step, wrapped to (−π, π], is used; in f32 pass a wrapped angle).
        restart : bool — on a bad sample (not finite, the drum turning back, a step ≥ π) drop the
            block and go on (listed in ``.restarts``) instead of raising ArgumentError.

        Returns
        -------
        Blocks
        """
        s = np.ascontiguousarray(samples, dtype=np.float64)
        th = np.ascontiguousarray(theta, dtype=np.float64)
        if s.ndim != 1 or th.ndim != 1:
            raise ArgumentError(f"samples, theta: must be 1-D arrays (got shapes {s.shape} and {th.shape})")
        d = self._native.process(s, th, bool(restart))
        return Blocks(
            amplitudes=d["amplitudes"], mean=d["mean"], speed=d["speed"], duration=d["duration"], samples=d["samples"],
            noise=d["noise"], sigma=d["sigma"], speed_variation=d["speed_variation"], end=d["end"],
            restarts=d["restarts"], dtype=self.dtype, model=_model("synchronous demodulation", self.dtype),
        )


@dataclass
class UnbalanceEstimate:
    """A two-plane unbalance estimate.

    Attributes
    ----------
    planes : (2,) float, m — the correction planes y_a, y_b on the spin axis.
    plane_amounts : (2,) complex, kg·m — U_a, U_b (amount·e^{iφ}).
    amount : float, kg·m — static unbalance |S|, S = U_a + U_b.
    phase : float, rad — arg S, measured like a scenario unbalance's phase.
    axial : float, m — y* = Re(C/S), C = U_a·y_a + U_b·y_b: the plane a single unbalance would sit in.
    couple : complex, kg·m² — C − y*·S, what no single plane explains.
    amount_sigma, phase_sigma, axial_sigma : float — 1σ of amount (kg·m), phase (rad), plane (m).
    relative_residual : float — rms residual over rms reading (weighted by 1/σ when given).
    fit_ratio : float — √(Σ|r/σ|²/(m − 2)): ≈ 1 when the σ are right and the model fits.
    condition : float — cond(R) of the weighted influence matrix.
    sensitivity : float — largest |d ln H / d ln κ| (stiffness sensitivity) over the measurements.
    measurements : int
    flags : dict — ill_conditioned, near_resonance, low_signal, poor_fit, uncertainty_unknown.
    valid : bool — no flag but uncertainty_unknown set.
    dtype, model : str
    """

    __repr__ = short_repr

    planes: np.ndarray
    plane_amounts: np.ndarray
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
    flags: dict
    valid: bool
    dtype: str
    model: str

    @property
    def phase_deg(self) -> float:
        """arg S, degrees."""
        return float(np.degrees(self.phase))


@dataclass
class SpeedLimit:
    """The safe top speed for an unbalance.

    Attributes
    ----------
    top_speed : float, rad/s — the allowed top speed (0 when not even the lowest grid speed is).
    advice : str — "proceed", "reduced speed" or "redistribute" (below the useful speed).
    limited_by : str — "none", "excursion at top", "excursion in passage", "force at top",
        "force in passage".
    violation_speed : float, rad/s — the first violation (NaN when none).
    passage_peak : (float, float) — largest steady-state excursion (m) up to the allowed top, and
        where (rad/s).
    passage_force : (float, float) — largest resultant support force (N) and where (rad/s).
    excursion_at_top : float, m; force_at_top : float, N — at the allowed top speed.
    dtype, model : str
    """

    __repr__ = short_repr

    top_speed: float
    advice: str
    limited_by: str
    violation_speed: float
    passage_peak: tuple
    passage_force: tuple
    excursion_at_top: float
    force_at_top: float
    dtype: str
    model: str

    @property
    def top_speed_rpm(self) -> float:
        """The allowed top speed, rpm."""
        return self.top_speed * 30.0 / np.pi


@dataclass
class Estimator:
    """The core's unbalance estimator on a machine's linear model, in f32 or f64.

    Parameters
    ----------
    machine : tubdrum.Machine — the controller's model (its own unbalance is not used).
    dtype : "f32" or "f64" — the model is built once in this precision from the scenario.
    planes : (2,) float, m, optional — correction planes y_a ≠ y_b; default the drum's ends,
        y_D ± L/2 (``drum.length`` of the scenario).
    max_condition, max_sensitivity, min_snr, max_residual : float — validity thresholds
        (defaults 20, 2, 10, 0.25; docs/theory.md, section "Firmware algorithms").
    tilt_correction : bool — with gravity, include the tilt term g·ψ an accelerometer reads.

    Examples
    --------
    >>> import tubdrum
    >>> from tubdrum import firmware
    >>> est = firmware.Estimator(tubdrum.reference_machine(), dtype="f32")
    >>> [round(y, 3) for y in est.planes]
    [-0.095, 0.095]
    """

    machine: object
    dtype: str = "f64"
    planes: tuple = None
    max_condition: float = 20.0
    max_sensitivity: float = 2.0
    min_snr: float = 10.0
    max_residual: float = 0.25
    tilt_correction: bool = True
    _native: object = field(default=None, repr=False)

    def __post_init__(self):
        self.dtype = _dtype(self.dtype)
        native = getattr(self.machine, "_native", None)
        if native is None:
            raise ArgumentError(f"machine: expected a tubdrum.Machine (got {type(self.machine).__name__})")
        if self.planes is None:
            drum = self.machine.to_dict().get("drum", {})
            length = drum.get("length")
            if length is None:
                raise ArgumentError("planes: the scenario has no drum.length; give the two correction planes y_a, y_b (m)")
            y = float(self.machine._info["drum_center"][1])
            self.planes = (y - 0.5 * float(length), y + 0.5 * float(length))
        p = np.asarray(self.planes, dtype=float)
        if p.shape != (2,) or not np.all(np.isfinite(p)) or p[0] == p[1]:
            raise ArgumentError(f"planes: must be two different finite axial positions y_a, y_b, m (got {self.planes!r})")
        self.planes = (float(p[0]), float(p[1]))
        self._native = _core.FirmwareEstimator(native, self.dtype)

    def estimate(self, sensors, speeds, amplitudes, sigmas=None) -> UnbalanceEstimate:
        """The two-plane estimate from m measured 1× amplitudes.

        Parameters
        ----------
        sensors : Sensor or sequence of m Sensor — which sensor read each amplitude (one Sensor
            for all).
        speeds : (m,) float, rad/s — each block's mean speed (:attr:`Blocks.speed`).
        amplitudes : (m,) complex — Y₁ in signal units (:attr:`Blocks.amplitudes` [:, 0]).
        sigmas : (m,) float, optional — rms of each Y₁'s complex error (:attr:`Blocks.sigma`);
            None: unknown, the residual sets the scale.

        Returns
        -------
        UnbalanceEstimate
        """
        y = np.atleast_1d(np.asarray(amplitudes, dtype=np.complex128))
        w = np.atleast_1d(np.asarray(speeds, dtype=np.float64))
        m = len(y)
        if isinstance(sensors, Sensor):
            sensors = [sensors] * m
        sensors = list(sensors)
        if len(sensors) != m or len(w) != m or y.ndim != 1 or w.ndim != 1:
            raise ArgumentError(f"sensors, speeds, amplitudes: need one of each per measurement "
                                f"(got {len(sensors)}, {w.shape}, {y.shape})")
        for j, s in enumerate(sensors):
            if not isinstance(s, Sensor):
                raise ArgumentError(f"sensors[{j}]: expected a tubdrum.firmware.Sensor (got {type(s).__name__})")
        sg = np.zeros(m) if sigmas is None else np.atleast_1d(np.asarray(sigmas, dtype=np.float64))
        d = self._native.estimate(
            np.array([s.point for s in sensors], dtype=float).reshape(m, 3),
            np.array([s.direction for s in sensors], dtype=float).reshape(m, 3),
            [s.quantity for s in sensors], w, y, sg, list(self.planes), float(self.max_condition),
            float(self.max_sensitivity), float(self.min_snr), float(self.max_residual), bool(self.tilt_correction),
        )
        return UnbalanceEstimate(**d, dtype=self.dtype, model=_model("two-plane least squares on the linear model", self.dtype))

    def estimate_from_signals(self, signals, theta, sensors, sample_interval: float, revolutions: int = 4,
                              speed_range=None, max_speed_variation: float = 0.05, select=None, restart: bool = False):
        """Demodulates recorded signals and estimates the unbalance from their steady blocks.

        Parameters
        ----------
        signals : (n,) or (n, c) float — c sensor channels sampled together (signal units).
        theta : (n,) float, rad — the drum angle at each sample.
        sensors : Sensor or sequence of c Sensor — one per channel.
        sample_interval : float, s.
        revolutions : int — revolutions per block.
        speed_range : (float, float), rad/s, optional — keep only blocks whose speed is inside.
        max_speed_variation : float — keep only blocks whose angle step varies by less than this
            (relative): the estimate assumes a steady state, so ramps are left out.
        select : (n,) bool, optional — keep only blocks that start and end on selected samples
            (e.g. leave out the settling after a speed change: the transient is not a steady state).
        restart : bool — see :meth:`Demodulator.process`.

        Returns
        -------
        (UnbalanceEstimate, list of Blocks) — the estimate and every channel's blocks (all of them,
        before selection).
        """
        x = np.asarray(signals, dtype=np.float64)
        if x.ndim == 1:
            x = x[:, None]
        if x.ndim != 2:
            raise ArgumentError(f"signals: must be (n,) or (n, channels) (got shape {x.shape})")
        c = x.shape[1]
        if isinstance(sensors, Sensor):
            sensors = [sensors]
        sensors = list(sensors)
        if len(sensors) != c:
            raise ArgumentError(f"sensors: need one per channel ({c} channels, {len(sensors)} sensors)")
        if select is not None:
            select = np.asarray(select, dtype=bool)
            if select.shape != (x.shape[0],):
                raise ArgumentError(f"select: must be one bool per sample ({x.shape[0]}), got shape {select.shape}")
        blocks, sel_s, sel_w, sel_y, sel_sg = [], [], [], [], []
        for j in range(c):
            b = Demodulator(sample_interval, revolutions, 1, self.dtype).process(x[:, j], theta, restart)
            blocks.append(b)
            keep = b.speed_variation <= max_speed_variation
            if select is not None:
                start = np.clip(b.end - np.ceil(b.samples).astype(int), 0, None)
                keep &= select[b.end] & select[start]
            if speed_range is not None:
                lo, hi = speed_range
                keep &= (b.speed >= lo) & (b.speed <= hi)
            sel_s += [sensors[j]] * int(keep.sum())
            sel_w.append(b.speed[keep])
            sel_y.append(b.amplitudes[keep, 0])
            sel_sg.append(b.sigma[keep])
        if not sel_s:
            raise ArgumentError("signals: no block of whole revolutions passes speed_range and max_speed_variation")
        sg = np.concatenate(sel_sg)
        return self.estimate(sel_s, np.concatenate(sel_w), np.concatenate(sel_y), sg if np.all(sg > 0) else None), blocks

    def safe_top_speed(self, estimate, point, clearance: float, top_speed: float, force_limit: float = np.inf,
                       useful_speed: float = 0.0, n_speeds: int = 400, passage_margin: float = 1.1) -> SpeedLimit:
        """The highest safe top speed for an (estimated) unbalance.

        Parameters
        ----------
        estimate : UnbalanceEstimate, or (2,) complex plane amounts U_a, U_b (kg·m) in :attr:`planes`.
        point : (3,) float, m — the tub point whose excursion is limited (e.g. the front edge top).
        clearance : float, m — largest allowed 0-to-peak excursion of ``point``.
        top_speed : float, rad/s — the requested top speed.
        force_limit : float, N — largest allowed resultant support force (inf: none).
        useful_speed : float, rad/s — below it the advice is "redistribute".
        n_speeds : int — grid speeds of the scan (≥ 2).
        passage_margin : float — factor (≥ 1) on the resonance peaks of the ramp (default 1.1).

        Returns
        -------
        SpeedLimit
        """
        if isinstance(estimate, UnbalanceEstimate):
            u, planes = estimate.plane_amounts, estimate.planes
        else:
            u, planes = estimate, self.planes
        u = np.asarray(u, dtype=np.complex128).ravel()
        pt = np.asarray(point, dtype=float).ravel()
        if pt.shape != (3,):
            raise ArgumentError(f"point: must be 3 numbers, m (got {point!r})")
        d = self._native.safe_top_speed(u, [float(v) for v in planes], [float(v) for v in pt], float(clearance),
                                        float(force_limit), float(top_speed), float(useful_speed), int(n_speeds),
                                        float(passage_margin))
        return SpeedLimit(**d, dtype=self.dtype, model=_model("safe top speed on the linear steady state", self.dtype))
