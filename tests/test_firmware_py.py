"""tubdrum.firmware: the core's controller algorithms from Python.

- f32 bit for bit: tests/data/firmware_f32_golden.txt holds a recorded input (four accelerometers,
  two dwells) and the f32 bit patterns the core computes on it (demodulated blocks, estimate,
  speed limit); the Rust test rust/tubdrum/tests/firmware_f32_golden.rs computes them with the
  core directly and checks the file, this test feeds the same input through the bindings and
  must get the same bits.
- the demodulator against an independent numpy implementation of its definition (trapezoidal
  rule over the drum angle, block boundary interpolated at 2π·n), in f64 to rounding;
- the estimate from a simulated noisy run (the time integration of the machine, accelerometers
  from q̈, 5 % noise) recovers the unbalance put in;
- bad inputs give ArgumentError naming the argument (and the sample or measurement index).
"""

from pathlib import Path

import numpy as np
import pytest

import tubdrum
from tubdrum import firmware
from tubdrum.errors import ArgumentError

GOLDEN = Path(__file__).with_name("data") / "firmware_f32_golden.txt"


def _f32(hexes):
    return np.array([int(h, 16) for h in hexes], dtype=np.uint32).view(np.float32)


def _golden():
    g = {"sensor": {}, "dwell": {}, "theta": {}, "signal": {}, "block": []}
    for line in GOLDEN.read_text().splitlines():
        if line.startswith("#"):
            continue
        w = line.split()
        key = w[0]
        if key == "sensor":
            v = _f32(w[2:])
            g["sensor"][int(w[1])] = (v[:3], v[3:])
        elif key == "dwell":
            g["dwell"][int(w[1])] = _f32(w[2:])[0]
        elif key == "theta":
            g["theta"][int(w[1])] = _f32(w[2:])
        elif key == "signal":
            g["signal"][(int(w[1]), int(w[2]))] = _f32(w[3:])
        elif key == "block":
            g["block"].append((int(w[1]), int(w[2]), _f32(w[3:])))
        elif key == "estimate":
            v = _f32(w[1:])
            g["planes"], g["estimate"] = v[:2], v[2:]
        elif key == "limit":
            g["limit_point"] = _f32(w[1:4])
            g["limit_spec"] = _f32(w[4:9])
            g["n_speeds"] = int(w[9])
            g["limit"] = _f32(w[10:18])
            g["advice"] = w[18]
    return g


def _same_bits(got, want, what):
    got = np.asarray(got, dtype=np.float64)
    want = np.asarray(want, dtype=np.float32)
    # the bindings widen f32 to f64 exactly: the value is an f32, and it is the golden one
    assert np.array_equal(got.astype(np.float32).astype(np.float64), got), f"{what}: not an f32 value"
    assert np.array_equal(got.astype(np.float32).view(np.uint32), want.view(np.uint32)), (what, got, want)


def test_f32_path_is_bit_for_bit_the_core():
    g = _golden()
    sensors = [firmware.Sensor(p.astype(float), d.astype(float), "acceleration") for _, (p, d) in sorted(g["sensor"].items())]
    blocks = iter(g["block"])
    speeds, amps, sigmas, used = [], [], [], []
    n_blocks = 0
    for k in sorted(g["dwell"]):
        dt = float(g["dwell"][k])
        for j, s in enumerate(sensors):
            b = firmware.Demodulator(dt, revolutions=4, harmonics=2, dtype="f32").process(
                g["signal"][(k, j)].astype(float), g["theta"][k].astype(float))
            assert b.dtype == "f32" and "f32" in b.model
            for i in range(len(b)):
                kk, jj, want = next(blocks)
                assert (kk, jj) == (k, j)
                got = [b.amplitudes[i, 0].real, b.amplitudes[i, 0].imag, b.amplitudes[i, 1].real, b.amplitudes[i, 1].imag,
                       b.mean[i], b.speed[i], b.duration[i], b.samples[i], b.noise[i], b.sigma[i], b.speed_variation[i]]
                _same_bits(got, want, f"block {k} {j} {i}")
                n_blocks += 1
                speeds.append(b.speed[i])
                amps.append(b.amplitudes[i, 0])
                sigmas.append(b.sigma[i])
                used.append(s)
    assert n_blocks == len(g["block"]) == 16
    est = firmware.Estimator(tubdrum.reference_machine(), dtype="f32", planes=tuple(float(v) for v in g["planes"]))
    e = est.estimate(used, speeds, amps, sigmas)
    got = [e.plane_amounts[0].real, e.plane_amounts[0].imag, e.plane_amounts[1].real, e.plane_amounts[1].imag,
           e.amount, e.phase, e.axial, e.couple.real, e.couple.imag, e.amount_sigma, e.phase_sigma, e.axial_sigma,
           e.relative_residual, e.fit_ratio, e.condition, e.sensitivity]
    _same_bits(got, g["estimate"], "estimate")
    c, f, top, useful, margin = (float(v) for v in g["limit_spec"])
    lim = est.safe_top_speed(e, g["limit_point"].astype(float), clearance=c, top_speed=top, force_limit=f,
                             useful_speed=useful, n_speeds=g["n_speeds"], passage_margin=margin)
    got = [lim.top_speed, lim.violation_speed, *lim.passage_peak, *lim.passage_force, lim.excursion_at_top, lim.force_at_top]
    _same_bits(got, g["limit"], "limit")
    assert {"Proceed": "proceed", "ReducedSpeed": "reduced speed", "Redistribute": "redistribute"}[g["advice"]] == lim.advice

    # the f64 path is a different computation (not the f32 one relabelled) that agrees to f32's rounding
    e64 = firmware.Estimator(tubdrum.reference_machine(), dtype="f64", planes=est.planes).estimate(used, speeds, amps, sigmas)
    assert e64.amount != e.amount
    assert abs(e64.amount / e.amount - 1) < 1e-4 and abs(e64.phase - e.phase) < 1e-4 and abs(e64.axial - e.axial) < 1e-4


def _demod_numpy(s, theta, dt, n_rev, k_max):
    """The demodulator's definition, written independently: Yₖ = (1/(π·n))·∫ s·e^{−ikθ} dθ over
    each block of 2π·n of drum angle, trapezoidal rule on the samples, s linear between samples."""
    steps = np.diff(theta)
    steps = steps - 2 * np.pi * np.floor((steps + np.pi) / (2 * np.pi))
    phi = np.concatenate([[0.0], np.cumsum(steps)])  # angle covered since the first sample
    big = 2 * np.pi * n_rev
    out = []
    b = 0
    while phi[-1] >= (b + 1) * big:
        lo, hi = b * big, (b + 1) * big
        inner = (phi > lo) & (phi < hi)
        x = np.concatenate([[lo], phi[inner], [hi]])
        sv = np.interp(x, phi, s)
        th = theta[0] + x
        ys = [np.trapezoid(sv * np.exp(-1j * k * th), x) / (np.pi * n_rev) for k in range(1, k_max + 1)]
        mean = np.trapezoid(sv, x) / big
        n_samples = np.interp(hi, phi, np.arange(len(phi))) - np.interp(lo, phi, np.arange(len(phi)))
        out.append((ys, mean, big / (n_samples * dt), n_samples))
        b += 1
    return out


def test_demodulator_against_an_independent_numpy_implementation():
    rng = np.random.default_rng(7)
    dt = 1e-3
    t = np.arange(6000) * dt
    w = 35.0 * (1 + 0.05 * np.sin(2 * np.pi * 0.7 * t))  # ±5 % speed ripple
    phi = np.concatenate([[0.0], np.cumsum(0.5 * (w[1:] + w[:-1]) * dt)])
    theta = np.mod(phi + 0.3, 2 * np.pi)  # wrapped, as an encoder gives it
    s = 0.7 + 0.3 * np.cos(phi + 0.3 + 0.4) - 0.1 * np.sin(2 * (phi + 0.3)) + 0.01 * rng.standard_normal(len(t))
    b = firmware.Demodulator(dt, revolutions=3, harmonics=2).process(s, theta)
    ref = _demod_numpy(s, np.unwrap(theta), dt, 3, 2)
    assert len(b) == len(ref) >= 9
    for i, (ys, mean, speed, n) in enumerate(ref):
        for k in range(2):
            assert abs(b.amplitudes[i, k] - ys[k]) < 1e-12, (i, k)
        assert b.mean[i] == pytest.approx(mean, rel=1e-12)
        assert b.speed[i] == pytest.approx(speed, rel=1e-10)
        assert b.samples[i] == pytest.approx(n, rel=1e-10)
    # and the amplitudes are the signal's: 0.3·e^{0.4i} at 1×, 0.1·i·e^{0.6i}… within the noise
    assert np.all(np.abs(b.amplitudes[:, 0] - 0.3 * np.exp(0.4j)) < 5 * b.sigma + 0.003)
    # pieces: the block in progress carries over between calls
    d = firmware.Demodulator(dt, revolutions=3, harmonics=2)
    b1, b2 = d.process(s[:2500], theta[:2500]), d.process(s[2500:], theta[2500:])
    assert np.array_equal(np.concatenate([b1.amplitudes, b2.amplitudes]), b.amplitudes)


def _simulated_run(machine, sensors, profile, t_end, noise, seed):
    tr = machine.simulate(profile, t_end, accelerations=True, model="linear")
    sig = np.column_stack([tr.qddot @ machine.point_map(s.point).T @ np.asarray(s.direction) for s in sensors])
    rng = np.random.default_rng(seed)
    sig = sig + noise * np.std(sig[len(sig) // 2:], axis=0) * rng.standard_normal(sig.shape)
    return tr, sig


def test_estimate_recovers_the_unbalance_of_a_simulated_noisy_run():
    truth = tubdrum.reference_machine().with_changes({"unbalance[0].axial": 0.05, "unbalance[0].phase_deg": 40.0})
    sensors = [firmware.Sensor((0.0, y, 0.30), d) for y in (0.175, -0.175) for d in ((1, 0, 0), (0, 0, 1))]
    w1, w2 = tubdrum.rpm(300), tubdrum.rpm(400)
    profile = tubdrum.Profile.table([(0, 0), (3, w1), (9, w1), (10, w2), (16, w2)])
    tr, sig = _simulated_run(truth, sensors, profile, 16.0, 0.05, 3)
    dt = float(tr.t[1] - tr.t[0])
    settled = ((tr.t > 5) & (tr.t < 9)) | (tr.t > 12)
    for dtype in ("f64", "f32"):
        est = firmware.Estimator(tubdrum.reference_machine(), dtype=dtype)
        e, blocks = est.estimate_from_signals(sig, tr.theta, sensors, dt, revolutions=4, select=settled)
        assert e.measurements >= 30 and e.valid, e.flags
        assert abs(e.amount / 0.185 - 1) < 0.01, e.amount
        assert abs(e.phase_deg - 40.0) < 0.5, e.phase_deg
        assert abs(e.axial - 0.05) < 0.005, e.axial
        # the error is of the order the estimate states
        assert abs(e.amount - 0.185) < 5 * e.amount_sigma + 1e-4
        lim = est.safe_top_speed(e, (0.0, 0.175, 0.30), clearance=0.02, top_speed=tubdrum.rpm(1200))
        assert lim.advice in ("proceed", "reduced speed", "redistribute") and "safe top speed" in lim.model


def test_bad_inputs_name_the_argument():
    m = tubdrum.reference_machine()
    cases = [
        (lambda: firmware.Demodulator(1e-3, dtype="f16"), "dtype"),
        (lambda: firmware.Demodulator(1e-3, revolutions=0), "revolutions"),
        (lambda: firmware.Demodulator(1e-3, harmonics=5), "harmonics"),
        (lambda: firmware.Demodulator(-1.0), "sample_interval"),
        (lambda: firmware.Demodulator(float("nan")), "sample_interval"),
        (lambda: firmware.Demodulator(1e-3).process([0.0, 1.0, 2.0], [0.0, 0.1]), "theta"),
        (lambda: firmware.Demodulator(1e-3).process([0.0, 1.0, 2.0, 1.0], [0.0, 0.1, 0.05, 0.2]), "theta[2]"),
        (lambda: firmware.Demodulator(1e-3).process([0.0, 1.0, 2.0], [0.0, 0.1, 3.5]), "theta[2]"),
        (lambda: firmware.Demodulator(1e-3).process([0.0, np.nan, 2.0], [0.0, 0.1, 0.2]), "samples[1]"),
        (lambda: firmware.Demodulator(1e-3).process([0.0, 1.0], [0.0, np.inf]), "theta[1]"),
        (lambda: firmware.Sensor((0, 0, 0), (0, 0, 0)), "sensor.direction"),
        (lambda: firmware.Sensor((0, 0, np.nan), (1, 0, 0)), "sensor.point"),
        (lambda: firmware.Sensor((0, 0, 0), (1, 0, 0), "force"), "sensor.quantity"),
        (lambda: firmware.Estimator("reference"), "machine"),
        (lambda: firmware.Estimator(m, planes=(0.1, 0.1)), "planes"),
        (lambda: firmware.Estimator(m, dtype="f128"), "dtype"),
    ]
    s = firmware.Sensor((0.0, 0.175, 0.3), (1, 0, 0))
    est = firmware.Estimator(m)
    y = np.array([1 + 1j, 2 + 0j])
    cases += [
        (lambda: est.estimate([s, s], [30.0, -1.0], y), "speeds[1]"),
        (lambda: est.estimate([s, s], [30.0, np.nan], y), "speeds[1]"),
        (lambda: est.estimate([s, s], [30.0, 40.0], [1 + 1j, np.nan]), "amplitudes[1]"),
        (lambda: est.estimate([s, s], [30.0, 40.0], y, [0.1, 0.0]), "sigmas"),
        (lambda: est.estimate([s, s], [30.0, 40.0], y, [0.1, -0.1]), "sigmas[1]"),
        (lambda: est.estimate([s], [30.0, 40.0], y), "sensors"),
        (lambda: est.estimate([s, "x"], [30.0, 40.0], y), "sensors[1]"),
        (lambda: est.estimate([], [], []), "measurements"),
        (lambda: firmware.Estimator(m, min_snr=0.0).estimate(s, [30.0, 40.0], y), "min_snr"),
        (lambda: est.safe_top_speed([0.1, 0.1], (0, 0.175, 0.3), clearance=0.0, top_speed=100.0), "clearance"),
        (lambda: est.safe_top_speed([0.1, 0.1], (0, 0.175, 0.3), clearance=0.02, top_speed=-1.0), "top_speed"),
        (lambda: est.safe_top_speed([0.1, 0.1], (0, 0.175, 0.3), clearance=0.02, top_speed=100.0, n_speeds=1), "n_speeds"),
        (lambda: est.safe_top_speed([0.1, 0.1], (0, 0.175, 0.3), 0.02, 100.0, passage_margin=0.5), "passage_margin"),
        (lambda: est.safe_top_speed([0.1, np.nan], (0, 0.175, 0.3), 0.02, 100.0), "plane_amounts"),
        (lambda: est.safe_top_speed([0.1, 0.1], (0, 0.175), 0.02, 100.0), "point"),
        (lambda: est.estimate_from_signals(np.zeros((10, 2)), np.zeros(10), [s], 1e-3), "sensors"),
    ]
    for call, name in cases:
        with pytest.raises(ArgumentError) as ei:
            call()
        assert str(ei.value).startswith(name), (name, str(ei.value))
    # restart=True skips bad samples instead, and says which
    b = firmware.Demodulator(1e-3).process([0.0, np.nan, 2.0, 3.0], [0.0, 0.1, 0.2, 0.3], restart=True)
    assert list(b.restarts) == [1] and len(b) == 0
