"""Self-balancing devices ([[balancer]]): the Python API, closed forms on the reference machine,
the liquid model's sign change and capacity, and the paper's efficiency claim."""

import numpy as np
import pytest

import tubdrum
import tubdrum.balancer
from tubdrum.errors import ArgumentError, ScenarioError

BALLS = {"kind": "ball", "mass": 1.0, "radius": 0.2, "drag": 0.01, "count": 2, "ball_diameter": 0.03}
LIQUID = {"kind": "liquid", "mass": 1.0, "radius": 0.2, "drag": 0.05}


def with_devices(base, *devices):
    d = base.to_dict()
    d["balancer"] = [dict(x) for x in devices]
    return tubdrum.Machine.from_dict(d)


def corrected_layout(m):
    """The reference with the audit's failing layout rules corrected: the springs' shift of rule 4a
    (centre of stiffness onto O) and the dampers' shift of rule 5a (centre of damping onto O)."""
    rules = {r.id: r for r in m.audit().rules}
    d = rules["4a"].corrected_machine.to_dict()
    d["damper"] = rules["5a"].corrected_machine.to_dict()["damper"]
    return tubdrum.Machine.from_dict(d)


def test_simulate_auto_picks_the_nonlinear_model_and_reports_angles():
    m = with_devices(tubdrum.reference_machine(), BALLS)
    tr = m.simulate(tubdrum.Profile.constant(tubdrum.rpm(300.0)), 1.0)
    assert tr.model == "nonlinear"
    assert tr.balancer_angles.shape == (len(tr.t), 2)
    with pytest.raises(ArgumentError, match="nonlinear"):
        m.simulate(tubdrum.Profile.constant(tubdrum.rpm(300.0)), 1.0, model="linear")
    # a machine without devices has no angle columns
    tr0 = tubdrum.reference_machine().simulate(tubdrum.Profile.constant(tubdrum.rpm(300.0)), 0.5)
    assert tr0.balancer_angles.shape == (len(tr0.t), 0)


@pytest.mark.parametrize("change, field", [
    ({"mass": -1.0}, "balancer[0].mass"),
    ({"radius": 0.0}, "balancer[0].radius"),
    ({"count": 9}, "balancer[0].count"),
    ({"ball_diameter": 0.5}, "balancer[0].ball_diameter"),
    ({"kind": "magnet"}, "balancer[0].kind"),
    ({"fill": 0.5}, "balancer[0].fill"),
    ({"drag": -0.1}, "balancer[0].drag"),
])
def test_scenario_errors_name_the_field(change, field):
    with pytest.raises(ScenarioError, match=field.replace("[", r"\[").replace("]", r"\]")):
        with_devices(tubdrum.reference_machine(), {**BALLS, **change})


def test_a_misspelt_key_is_suggested():
    with pytest.raises(ScenarioError, match="ball_diameter"):
        with_devices(tubdrum.reference_machine(), {**{k: v for k, v in BALLS.items() if k != "ball_diameter"}, "ball_diametr": 0.03})


def test_round_trip_keeps_the_devices():
    m = with_devices(tubdrum.reference_machine(), BALLS, {**LIQUID, "chambers": 2, "chamber_axial": [0.09, -0.09]})
    m2 = tubdrum.Machine.from_dict(m.to_dict())
    assert m2.to_dict()["balancer"] == m.to_dict()["balancer"]
    devs = tubdrum.balancer.devices(m2)
    assert [d["kind"] for d in devs] == ["ball", "liquid"]
    # the paper's two-chamber device: two rings of 8 segments at the given planes
    assert [r[1] for r in devs[1]["rings"]] == [0.09, -0.09]
    assert len(devs[1]["particles"]) == 16


def test_two_balls_cancel_the_reference_unbalance_at_1200_rpm():
    """Above every critical (the reference's are below 140 rpm) two balls of m_b = 0.5 kg on
    R_b = 0.2 m settle at ψ = φ + π ± arccos(U/(2·m_b·R_b)) = 180° ± 22.33° (U = 0.185 kg·m, φ = 0)
    and the front edge's amplitude drops by more than 10×."""
    m0 = tubdrum.reference_machine()
    m = with_devices(m0, BALLS)
    p = tubdrum.Profile.table([(0.0, 0.0), (10.0, tubdrum.rpm(1200.0)), (60.0, tubdrum.rpm(1200.0))])
    tr = m.simulate(p, 60.0)
    alpha = np.degrees(np.arccos(0.185 / (2 * 0.5 * 0.2)))
    got = np.sort(np.degrees(tr.balancer_angles[-1]) % 360.0)
    np.testing.assert_allclose(got, [180.0 - alpha, 180.0 + alpha], atol=0.2)
    tr0 = m0.simulate(p, 60.0, model="nonlinear")
    a = tr.envelope().amplitude[-50:].max()
    a0 = tr0.envelope().amplitude[-50:].max()
    assert a0 / a > 10.0, (a0, a)


def test_liquid_changes_sign_across_the_critical_speeds_and_meets_its_capacity():
    """Below the first critical (54 rpm) the liquid gathers on the heavy side (worse); above them
    it moves opposite the unbalance (better). Far above them the gathered liquid's resultant is
    its capacity C = mass·R·sin(π·fill)/(π·fill) = 0.1273 kg·m, so the residual unbalance is
    U − C and the amplitude ratio (U/(U − C))·(M + mass)/M = 3.26 (M = 60.7 kg, the mass the
    unbalance shakes far above resonance; 1 kg of liquid added)."""
    m = with_devices(tubdrum.reference_machine(), LIQUID)
    e = m.balancer_efficiency(speeds=[tubdrum.rpm(30.0), tubdrum.rpm(600.0), tubdrum.rpm(1200.0)], settle=30.0)
    ratio = e.amplitude_without / e.amplitude_with
    assert ratio[0] < 0.9, ratio
    assert ratio[1] > 2.0 and ratio[2] > 2.0, ratio
    cap = 1.0 * 0.2 * np.sin(np.pi * 0.5) / (np.pi * 0.5)
    want = 0.185 / (0.185 - cap) * (60.7 + 1.0) / 60.7
    assert abs(ratio[2] / want - 1.0) < 0.03, (ratio[2], want)
    assert e.model == "nonlinear" and e.mode == "steady"


def test_liquid_redistributes_continuously():
    """The liquid's resultant changes continuously through the run-up (no segment jumps): the
    per-sample change of every segment's angle stays small, and at the top speed the segments
    are gathered opposite the unbalance (mean direction within 5° of 180°)."""
    m = with_devices(tubdrum.reference_machine(), LIQUID)
    tr = m.simulate(tubdrum.Profile.from_machine(m), 20.0)
    a = tr.balancer_angles
    assert np.max(np.abs(np.diff(a, axis=0))) < 0.05
    z = np.exp(1j * a[-1]).mean()
    assert abs(np.degrees(np.angle(z)) % 360.0 - 180.0) < 5.0


def test_the_papers_claim_efficiency_is_higher_on_the_corrected_layout():
    """The paper: its liquid device's efficiency was 1.65 on the initial rig and 1.79 once the
    layout met its rules. Here: the reference machine and the same machine with the audit's
    failing rules (4a, 5a) corrected, each with the same 1 kg liquid ring, along the file's run-up
    (0 → 1200 rpm in 20 s). The claim is checked on the efficiency at resonance (the paper's
    measure of the peak); the figures are printed (the rig's geometry is unpublished, so they need
    not match the paper's).

    Measured (run-up at resonance / run-up mean / steady at resonance / steady mean over 40–1200 rpm):
    liquid 0.989 / 2.435 / 1.570 / 1.703 on the reference, 1.033 / 2.337 / 1.045 / 1.806 corrected;
    two balls 1.052 / 1.613 / 1.326 / 1.618 and 1.013 / 1.585 / 0.892 / 1.529. So the claim holds
    for the liquid device's run-up peak and steady mean only: the correction raises the bare
    machine's resonance peak (8.8 → 10.6 mm), and a device that slips through resonance (as the
    drum accelerates) changes the peak little either way."""
    ref = tubdrum.reference_machine()
    cor = corrected_layout(ref)
    assert all(r.passed for r in cor.audit().rules)
    e_ref = with_devices(ref, LIQUID).balancer_efficiency()
    e_cor = with_devices(cor, LIQUID).balancer_efficiency()
    print(f"liquid efficiency at resonance: reference {e_ref.at_resonance:.3f}, corrected {e_cor.at_resonance:.3f} "
          f"(paper 1.65, 1.79); mean: {e_ref.mean:.3f}, {e_cor.mean:.3f}")
    assert e_cor.at_resonance > e_ref.at_resonance


def test_efficiency_needs_devices():
    with pytest.raises(ArgumentError, match="no \\[\\[balancer\\]\\]"):
        tubdrum.reference_machine().balancer_efficiency()


# --- the balanced state and its stability against an independent sympy Lagrangian ---------------

_A, _K, _H = 0.25, 5000.0, 50.0
_PTS = [[_A, 0.0, 0.0], [-_A, 0.0, 0.0], [0.0, 0.0, _A], [0.0, 0.0, -_A]]


def _axisymmetric_machine():
    """Isotropic bellows and dampers at four points of the XZ plane: the support is axisymmetric
    about the spin axis, so in drum-rotating coordinates the linearised motion in the XZ plane is
    time-invariant (and y, α, γ decouple from it at linear order)."""
    return tubdrum.Machine.from_dict({
        "tub": {"mass": 50.0, "inertia": [2.0, 2.5, 2.0]},
        "drum": {"mass": 10.0, "inertia": {"transverse": 0.2, "polar": 0.3}, "axis": [0.0, 0.0], "center": 0.0},
        "unbalance": [{"amount": 0.02, "phase_deg": 30.0}],
        "spring": [{"attach": p, "components": [_K, _K, _K]} for p in _PTS],
        "damper": [{"attach": p, "components": [_H, _H, _H]} for p in _PTS],
        "probe": [{"name": "front", "point": [0.0, 0.3, 0.3]}],
        "balancer": [{"kind": "ball", "mass": 0.2, "radius": 0.25, "drag": 0.002, "count": 2, "ball_diameter": 0.02}],
    })


@pytest.fixture(scope="module")
def planar_linearisation():
    """The planar problem built independently: tub translation (u, w) in drum-rotating axes and its
    rotation β about Y, the drum (polar inertia at β̇ + ω, its whole mass at e = U/m₂ as the
    amount-only unbalance), two balls at θ + ψⱼ on R_b; Lagrange's equations from sympy with a
    Rayleigh function for the dashpots and the balls' drag, linearised about u = w = β = 0,
    ψ = ψ* (the closed-form balanced angles). Returns λ(ω): the eigenvalues of the 10×10
    first-order matrix (checked to be time-invariant and the state to be an equilibrium)."""
    sp = pytest.importorskip("sympy")
    q = sp.symbols("u w b p1 p2")
    qd = sp.symbols("ud wd bd p1d p2d")
    qdd = sp.symbols("udd wdd bdd p1dd p2dd")
    t, om = sp.symbols("t omega", positive=True)
    u, w, b, p1, p2 = q
    th = om * t

    def ry(a):  # rotation about +Y on (x, z): a tub angle φ points along (cos φ, −sin φ)
        return sp.Matrix([[sp.cos(a), sp.sin(a)], [-sp.sin(a), sp.cos(a)]])

    def ddt(e):
        return sum(sp.diff(e, a) * ad for a, ad in zip(q, qd)) + sp.diff(e, t)

    r = ry(th) * sp.Matrix([u, w])
    m1, m2, j1, jp, unb, ph = 50.0, 10.0, 2.5, 0.3, 0.02, np.radians(30.0)
    mb, rb, cb = 0.1, 0.25, 0.002
    vr = sp.Matrix([ddt(r[0]), ddt(r[1])])
    kin = 0.5 * m1 * (vr.T * vr)[0] + 0.5 * j1 * qd[2] ** 2 + 0.5 * jp * (qd[2] + om) ** 2
    for mass, rad, ang in [(m2, unb / m2, th + ph), (mb, rb, th + p1), (mb, rb, th + p2)]:
        pp = r + ry(b) * sp.Matrix([rad * sp.cos(ang), -rad * sp.sin(ang)])
        v = sp.Matrix([ddt(pp[0]), ddt(pp[1])])
        kin += 0.5 * mass * (v.T * v)[0]
    pot, ray = 0, 0.5 * cb * (qd[3] ** 2 + qd[4] ** 2)
    for a in _PTS:
        pp = r + ry(b) * sp.Matrix([a[0], a[2]]) - sp.Matrix([a[0], a[2]])
        v = sp.Matrix([ddt(pp[0]), ddt(pp[1])])
        pot += 0.5 * _K * (pp.T * pp)[0]
        ray += 0.5 * _H * (v.T * v)[0]
    lag = kin - pot
    eqs = []
    for qi, qdi in zip(q, qd):
        p_i = sp.diff(lag, qdi)
        dt = sum(sp.diff(p_i, a) * ad for a, ad in zip(q, qd)) + sum(sp.diff(p_i, a) * ad for a, ad in zip(qd, qdd)) + sp.diff(p_i, t)
        eqs.append(dt - sp.diff(lag, qi) + sp.diff(ray, qdi))
    alpha = np.arccos(unb / (2 * mb * rb))
    base = np.arctan2(-np.sin(ph), -np.cos(ph))
    at = {u: 0, w: 0, b: 0, p1: base - alpha, p2: base + alpha}
    at.update({x: 0 for x in qd + qdd})
    jac = [sp.lambdify([om, t], sp.Matrix([[sp.diff(E, x) for x in xs] for E in eqs]).subs(at), "numpy") for xs in (qdd, qd, q)]
    res = sp.lambdify([om, t], sp.Matrix(eqs).subs(at), "numpy")

    def eigenvalues(speed):
        mm, cc, kk = (np.array(f(speed, 0.37), dtype=float) for f in jac)
        for f, ref in zip(jac, (mm, cc, kk)):
            np.testing.assert_allclose(np.array(f(speed, 1.9), dtype=float), ref, atol=1e-9)
        assert np.abs(np.array(res(speed, 0.8), dtype=float)).max() < 1e-9
        first = np.block([[np.zeros((5, 5)), np.eye(5)], [-np.linalg.solve(mm, kk), -np.linalg.solve(mm, cc)]])
        return np.linalg.eigvals(first)

    return eigenvalues


@pytest.mark.parametrize("speed", [15.0, 18.0, 22.0, 30.0, 60.0])
def test_floquet_multipliers_match_the_independent_linearisation(planar_linearisation, speed):
    """Each eigenvalue λ of the independent planar model appears among the Rust balanced state's
    Floquet multipliers as exp(λ·T), T = 2π/ω (the rotating axes turn by 2π in T, so the two
    spectra map exactly); measured agreement 3e-6 (central differences of 1e-7 and rtol 1e-11)."""
    lam = planar_linearisation(speed)
    s = tubdrum.balancer.balanced_state(_axisymmetric_machine(), speed)
    period = 2 * np.pi / speed
    for lk in lam:
        assert np.min(np.abs(s.multipliers - np.exp(lk * period))) < 2e-5, (lk, np.exp(lk * period))
    np.testing.assert_allclose(s.spectral_radius, np.exp(lam.real.max() * period), atol=2e-5)
    assert s.residual < 1e-9


def test_stability_boundary_matches_the_independent_linearisation(planar_linearisation):
    """The speed above which perfect balancing is stable: Rust (shooting + Floquet, scan and
    bisection) against the independent model's max Re λ = 0 (bisection); within 0.1 %."""
    lo, hi = 15.0, 60.0
    f = lambda wv: planar_linearisation(wv).real.max()
    # the independent boundary: the last sign change of max Re λ on a scan, then bisection
    ws = np.geomspace(lo, hi, 12)
    signs = [f(wv) < 0 for wv in ws]
    k = max(i for i in range(1, len(ws)) if signs[i] and not signs[i - 1])
    assert all(signs[k:])
    a, b = ws[k - 1], ws[k]
    while b - a > 1e-5 * b:
        mid = 0.5 * (a + b)
        a, b = (a, mid) if f(mid) < 0 else (mid, b)
    rust = tubdrum.balancer.stability_boundary(_axisymmetric_machine(), lo, hi, 12)
    print(f"balanced state stable above {rust:.4f} rad/s (independent model {b:.4f} rad/s)")
    assert abs(rust / b - 1.0) < 1e-3


def test_cli_balance(tmp_path, capsys):
    import json

    from tubdrum import cli

    f = tmp_path / "balls.toml"
    f.write_text(with_devices(tubdrum.reference_machine(), BALLS).to_toml())
    assert cli.main(["balance", str(f), "--json", "--ramp", "10:1200", "--plot", str(tmp_path / "png")]) == 0
    out = json.loads(capsys.readouterr().out)
    assert out["model"] == "nonlinear" and out["devices"][0]["kind"] == "ball"
    assert out["efficiency_at_resonance"] > 0 and out["efficiency_mean"] > 0
    assert (tmp_path / "png" / "balancer_angles.png").exists() and (tmp_path / "png" / "balancer_envelopes.png").exists()
    # a machine without devices is a usage error naming the file
    assert cli.main(["balance", "reference"]) == 2
    assert "no [[balancer]]" in capsys.readouterr().err


def test_report_has_a_balancer_section(tmp_path):
    from tubdrum.report import write_report

    m = with_devices(tubdrum.reference_machine(), BALLS)
    page = write_report(m, tmp_path / "rep")
    assert "Self-balancing devices" in page.read_text()


def test_hanging_machine_balls_reach_the_balanced_orbit_with_gravity():
    """With gravity (the shipped hanging machine) the balls start gathered at the bottom; with
    enough drag (0.05 N·m·s/rad: drag·ω = 6.3 N·m ≫ m_b·g·R_b = 0.98 N·m) the run-up carries them
    to the balanced periodic orbit that the shooting finds directly (stable, ρ < 1); with 0.01
    (drag·ω = 1.26 N·m) they are never picked up and lie at the bottom (ψ̇ = −ω)."""
    p = tubdrum.Profile.table([(0.0, 0.0), (10.0, tubdrum.rpm(1200.0)), (60.0, tubdrum.rpm(1200.0))])
    m = with_devices(tubdrum.shipped_machine("hanging"), {**BALLS, "drag": 0.05})
    tr = m.simulate(p, 60.0, t_eval=np.linspace(59.0, 60.0, 201))
    s = tubdrum.balancer.balanced_state(m, tubdrum.rpm(1200.0))
    assert s.stable and s.residual < 1e-8
    # the orbit's angles at θ = 0 against the run's mean over its last second (gravity makes ψ
    # oscillate by g/(R_b·ω²) = 3e-3 rad at 1×)
    got = np.sort(np.degrees(tr.balancer_angles.mean(axis=0)) % 360.0)
    want = np.sort(np.degrees(s.angles) % 360.0)
    np.testing.assert_allclose(got, want, atol=0.3)
    slow = with_devices(tubdrum.shipped_machine("hanging"), BALLS)
    tr = slow.simulate(p, 60.0, t_eval=np.linspace(59.0, 60.0, 11))
    np.testing.assert_allclose(tr.balancer_angles[-1] - tr.balancer_angles[0], -tubdrum.rpm(1200.0) * 1.0, rtol=0.05)
