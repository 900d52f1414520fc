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
    not match the paper's)."""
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
