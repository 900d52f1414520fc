//! The large-motion model against closed forms, finite differences and the linear model
//! (docs/theory.md, "Gravity and large motion").

use tubdrum_core::element::ElementSpec;
use tubdrum_core::large_motion::{
    acceleration, apply_linearisation, kinetic_energy, mass_matrix_at, potential, potential_gradient, potential_hessian,
    rotation, rotation_matrix, Drive,
};
use tubdrum_core::model::{DrumSpec, TubSpec, UnbalanceSpec};
use tubdrum_core::{Mat3, Mat6, Machine, MachineBuilder, Vec3, Vec6};

fn rel(a: &Mat6<f64>, b: &Mat6<f64>) -> f64 {
    (a - b).amax() / b.amax().max(1e-300)
}

/// An asymmetric machine: offset drum axis, full tub inertia, angled and anchored springs with
/// lateral stiffness and preload, a bellows, angled and anchored dampers, given lengths.
fn asymmetric(gravity: f64, preload: f64, unbalance: f64) -> Machine<f64> {
    asymmetric_with(gravity, preload, unbalance, true)
}

fn asymmetric_with(gravity: f64, preload: f64, unbalance: f64, dampers: bool) -> Machine<f64> {
    let tub = TubSpec { mass: 45.0, inertia: [[1.6, 0.05, -0.03], [0.05, 2.1, 0.02], [-0.03, 0.02, 1.4]] };
    let drum = DrumSpec {
        mass: 11.0,
        transverse_inertia: 0.22,
        polar_inertia: 0.37,
        axis: [0.012, -0.018],
        center: 0.03,
        radius: Some(0.2),
    };
    let mut b = MachineBuilder::<f64>::new(&tub, &drum).unwrap();
    if unbalance > 0.0 {
        b.add_unbalance(&UnbalanceSpec { mass: Some(0.8), radius: Some(unbalance), axial: Some(0.07), phase_deg: 20.0, ..Default::default() })
            .unwrap();
        b.add_unbalance(&UnbalanceSpec { mass: Some(0.5), radius: Some(unbalance), axial: Some(-0.05), phase_deg: 200.0, ..Default::default() })
            .unwrap();
    }
    let angled = |attach: [f64; 3], k: f64, lat: f64, chi: f64, splay: f64, phi: f64, len: f64| ElementSpec {
        attach,
        axial: Some(k),
        lateral: Some(lat),
        angle_deg: Some(chi),
        splay: Some(splay),
        rotation_deg: Some(phi),
        length: Some(len),
        ..Default::default()
    };
    b.add_spring(&ElementSpec { preload: Some(preload), ..angled([-0.21, -0.03, 0.22], 5800.0, 150.0, 73.0, -1.0, 4.0, 0.25) }).unwrap();
    b.add_spring(&ElementSpec { preload: Some(1.1 * preload), ..angled([0.19, -0.01, 0.23], 6300.0, 0.0, 77.0, 1.0, -3.0, 0.31) })
        .unwrap();
    b.add_spring(&ElementSpec { attach: [0.0, 0.2, 0.05], components: Some([400.0, 3000.0, 1500.0]), ..Default::default() }).unwrap();
    b.add_spring(&ElementSpec { attach: [0.05, -0.2, -0.1], axial: Some(900.0), anchor: Some([0.3, -0.25, -0.35]), ..Default::default() })
        .unwrap();
    if dampers {
        b.add_damper(&angled([-0.15, -0.06, -0.25], 180.0, 10.0, 70.0, 1.0, 2.0, 0.2)).unwrap();
        b.add_damper(&ElementSpec { attach: [0.15, -0.05, -0.26], axial: Some(170.0), anchor: Some([0.22, -0.1, -0.45]), ..Default::default() })
            .unwrap();
        b.add_damper(&ElementSpec { attach: [0.0, 0.2, 0.05], components: Some([36.0, 150.0, 100.0]), ..Default::default() }).unwrap();
    }
    b.set_gravity(gravity).unwrap();
    b.build().unwrap()
}

#[test]
fn rotation_derivatives_match_finite_differences() {
    let ang = Vec3::new(0.31, -0.42, 0.17);
    let rot = rotation(&ang);
    assert!((rot.r - rotation_matrix(&ang)).amax() < 1e-15);
    assert!((rot.r.transpose() * rot.r - Mat3::identity()).amax() < 1e-15);
    let h = 1e-6;
    for i in 0..3 {
        let mut e = Vec3::zeros();
        e[i] = h;
        let d = (rotation_matrix(&(ang + e)) - rotation_matrix(&(ang - e))) / (2.0 * h);
        assert!((d - rot.d[i]).amax() < 1e-9, "dR/da{i}");
        for j in 0..3 {
            let dd = (rotation(&(ang + e)).d[j] - rotation(&(ang - e)).d[j]) / (2.0 * h);
            assert!((dd - rot.dd[i][j]).amax() < 1e-9, "d2R/da{i}da{j}");
        }
    }
}

#[test]
fn without_load_the_linearisation_is_the_linear_model() {
    // g = 0, f0 = 0: the Hessian of the exact potential, Bᵀ·M_b·B and the damping at q = 0 are the
    // linear model's A, M, D (docs/theory.md: "With g = 0 and f₀ = 0 it is exactly the linear model").
    let m = asymmetric(0.0, 0.0, 0.0);
    assert!(m.equilibrium.is_none());
    let mut lin = m;
    apply_linearisation(&mut lin, Vec6::zeros());
    assert!(rel(&lin.stiffness_matrix(), &m.stiffness_matrix()) < 1e-13);
    assert!(rel(&lin.mass_matrix(), &m.mass_matrix()) < 1e-15);
    assert!(rel(&lin.damping_matrix(), &m.damping_matrix()) < 1e-13);
    assert!(rel(&lin.gyroscopic(80.0), &m.gyroscopic(80.0)) < 1e-15);
    assert!(rel(&lin.k_omegadot(), &m.k_omegadot()) < 1e-15);
    assert_eq!(lin.geometric_stiffness(), Mat6::zeros());
}

#[test]
fn equilibrium_is_a_stable_minimum_with_zero_gradient() {
    let m = asymmetric(9.81, 120.0, 0.0);
    let q = m.equilibrium.unwrap().pose;
    let g = potential_gradient(&m, &q);
    // the gradient balances the weight (≈ 550 N) to rounding
    assert!(g.amax() < 1e-9 * 56.0 * 9.81, "gradient {g}");
    let h = potential_hessian(&m, &q);
    assert!(nalgebra::Cholesky::new(h).is_some());
    // and a minimum: every small step raises V
    let v0 = potential(&m, &q);
    for i in 0..6 {
        for s in [-1.0, 1.0] {
            let mut dq = Vec6::zeros();
            dq[i] = s * 1e-4;
            assert!(potential(&m, &(q + dq)) > v0);
        }
    }
    assert!(q[2] < -0.01, "the tub sinks: sag {}", q[2]);
}

#[test]
fn hessian_matches_finite_differences_of_the_gradient() {
    let m = asymmetric(9.81, 80.0, 0.0);
    let q = m.equilibrium.unwrap().pose + Vec6::new(0.003, -0.002, 0.004, 0.02, -0.015, 0.01);
    let h = potential_hessian(&m, &q);
    let d = 1e-6;
    let mut fd = Mat6::zeros();
    for j in 0..6 {
        let mut e = Vec6::zeros();
        e[j] = d;
        fd.set_column(j, &((potential_gradient(&m, &(q + e)) - potential_gradient(&m, &(q - e))) / (2.0 * d)));
    }
    assert!(rel(&h, &fd) < 1e-7, "{}", rel(&h, &fd));
    // and the gradient matches finite differences of the potential
    for j in 0..6 {
        let mut e = Vec6::zeros();
        e[j] = d;
        let g = (potential(&m, &(q + e)) - potential(&m, &(q - e))) / (2.0 * d);
        assert!((g - potential_gradient(&m, &q)[j]).abs() < 1e-6 * potential_gradient(&m, &q).amax());
    }
}

/// The generalized force of the exact equations, f(q, q̇) = M(q)·q̈(q, q̇) (no unbalance, so the
/// mass matrix is M(q) of the balanced drum), in the residual form M(q)·q̈ − f = 0.
fn generalized_force(m: &Machine<f64>, q: &Vec6<f64>, v: &Vec6<f64>, drive: &Drive<f64>) -> Vec6<f64> {
    mass_matrix_at(m, q) * acceleration(m, q, v, drive).unwrap()
}

#[test]
fn jacobian_of_the_equations_at_equilibrium_is_the_linear_model() {
    // docs/theory.md: at q_s the linear M, G + D, A (with its geometric part) and K_ω̇ are the
    // derivatives of the exact equations, checked by finite differences to 1e-6. Residual form:
    // ∂f/∂q = −(A + ω̇·K_ω̇), ∂f/∂q̇ = −(G(ω) + D); M(q_s) = the linear M.
    let m = asymmetric(9.81, 100.0, 0.0);
    let q_s = m.equilibrium.unwrap().pose;
    let (omega, omegadot) = (60.0, 4.0);
    let drive = Drive { theta: 0.3, omega, omegadot };
    let d = 1e-6;
    let mut dq = Mat6::zeros();
    let mut dv = Mat6::zeros();
    for j in 0..6 {
        let mut e = Vec6::zeros();
        e[j] = d;
        let z = Vec6::zeros();
        dq.set_column(j, &((generalized_force(&m, &(q_s + e), &z, &drive) - generalized_force(&m, &(q_s - e), &z, &drive)) / (2.0 * d)));
        dv.set_column(j, &((generalized_force(&m, &q_s, &e, &drive) - generalized_force(&m, &q_s, &(-e), &drive)) / (2.0 * d)));
    }
    let a = m.stiffness_matrix() + m.k_omegadot() * omegadot;
    let c = m.gyroscopic(omega) + m.damping_matrix();
    assert!(rel(&(-dq), &a) < 1e-6, "A: {}", rel(&(-dq), &a));
    assert!(rel(&(-dv), &c) < 1e-6, "G + D: {}", rel(&(-dv), &c));
    assert!(rel(&mass_matrix_at(&m, &q_s), &m.mass_matrix()) < 1e-15);
    // the constant part is the drive reaction −J_p·ω̇ on β (through Eᵀ at q_s)
    let f0 = generalized_force(&m, &q_s, &Vec6::zeros(), &drive);
    let expect = m.forcing(0.3, omega, omegadot);
    assert!((f0 - expect).amax() < 1e-9 * expect.amax(), "{f0} vs {expect}");
}

#[test]
fn hanging_on_vertical_springs_is_a_pendulum() {
    // Four vertical springs (χ = 90°) of stiffness k and drawn length ℓ₀ at the height of O hold a
    // point-like tub: it sags by W/(4k), each carries W/4, and the lateral stiffness is the tension's
    // Σ f/ℓ = W/ℓ with ℓ = ℓ₀ + W/(4k): a pendulum of length ℓ, ω² = g/ℓ.
    let (mass, k, l0, g) = (40.0, 5000.0, 0.3, 9.81);
    let tub = TubSpec { mass, inertia: [[1.0, 0.0, 0.0], [0.0, 1.2, 0.0], [0.0, 0.0, 0.9]] };
    let drum = DrumSpec { mass: 0.0, transverse_inertia: 0.0, polar_inertia: 0.0, axis: [0.0, 0.0], center: 0.0, radius: None };
    let mut b = MachineBuilder::<f64>::new(&tub, &drum).unwrap();
    for (x, y) in [(0.2, 0.15), (-0.2, 0.15), (0.2, -0.15), (-0.2, -0.15)] {
        // anchored straight above (an angle-form element at the height of O has no "side away from O")
        b.add_spring(&ElementSpec { attach: [x, y, 0.0], axial: Some(k), anchor: Some([x, y, l0]), ..Default::default() }).unwrap();
    }
    b.set_gravity(g).unwrap();
    let m = b.build().unwrap();
    let eq = m.equilibrium.unwrap();
    let w = mass * g;
    assert!((eq.pose[2] + w / (4.0 * k)).abs() < 1e-12, "sag {}", eq.pose[2]);
    for t in &eq.tensions[..4] {
        assert!((t - w / 4.0).abs() < 1e-9);
    }
    let l = l0 + w / (4.0 * k);
    let a = m.stiffness_matrix();
    assert!((a[(0, 0)] - w / l).abs() < 1e-9 * w / l, "{} vs {}", a[(0, 0)], w / l);
    assert!((a[(1, 1)] - w / l).abs() < 1e-9 * w / l);
    assert!((a[(2, 2)] - 4.0 * k).abs() < 1e-9 * k);
    assert!((eq.geometric[(0, 0)] - w / l).abs() < 1e-9 * w / l);
    let modes = tubdrum_core::modal::undamped_modes(&m.mass_matrix(), &m.stiffness_matrix()).unwrap();
    let f_pendulum = (g / l).sqrt() / (2.0 * std::f64::consts::PI);
    let closest = modes.frequencies_hz.iter().map(|f| (f - f_pendulum).abs()).fold(f64::INFINITY, f64::min);
    assert!(closest < 1e-9 * f_pendulum, "pendulum {f_pendulum} Hz not among {:?}", modes.frequencies_hz);
}

#[test]
fn preload_equal_to_the_weight_share_leaves_the_tub_in_place() {
    // springs preloaded with exactly the tension the weight needs: the drawn configuration is the
    // equilibrium (q_s = 0) and the tension is the preload
    let (mass, k, l0, g) = (40.0, 5000.0, 0.3, 9.81);
    let tub = TubSpec { mass, inertia: [[1.0, 0.0, 0.0], [0.0, 1.2, 0.0], [0.0, 0.0, 0.9]] };
    let drum = DrumSpec { mass: 0.0, transverse_inertia: 0.0, polar_inertia: 0.0, axis: [0.0, 0.0], center: 0.0, radius: None };
    let mut b = MachineBuilder::<f64>::new(&tub, &drum).unwrap();
    for (x, y) in [(0.2, 0.15), (-0.2, 0.15), (0.2, -0.15), (-0.2, -0.15)] {
        b.add_spring(&ElementSpec {
            attach: [x, y, 0.1],
            axial: Some(k),
            angle_deg: Some(90.0),
            length: Some(l0),
            preload: Some(mass * g / 4.0),
            ..Default::default()
        })
        .unwrap();
    }
    b.set_gravity(g).unwrap();
    let m = b.build().unwrap();
    let eq = m.equilibrium.unwrap();
    assert!(eq.pose.amax() < 1e-14, "{}", eq.pose);
    assert!((m.stiffness_matrix()[(0, 0)] - mass * g / l0).abs() < 1e-9 * mass * g / l0);
    for t in &eq.tensions[..4] {
        assert!((t - mass * g / 4.0).abs() < 1e-9 * mass * g);
    }
}

#[test]
fn static_equilibrium_refuses_a_layout_that_cannot_carry_the_tub() {
    // one spring pushing from below (compression) at a point above O: the tub topples
    let tub = TubSpec { mass: 40.0, inertia: [[1.0, 0.0, 0.0], [0.0, 1.2, 0.0], [0.0, 0.0, 0.9]] };
    let drum = DrumSpec { mass: 0.0, transverse_inertia: 0.0, polar_inertia: 0.0, axis: [0.0, 0.0], center: 0.0, radius: None };
    let mut b = MachineBuilder::<f64>::new(&tub, &drum).unwrap();
    b.add_spring(&ElementSpec { attach: [0.0, 0.0, 0.3], axial: Some(20000.0), anchor: Some([0.0, 0.0, -0.5]), ..Default::default() })
        .unwrap();
    b.add_spring(&ElementSpec { attach: [0.0, 0.0, 0.0], components: Some([100.0, 100.0, 0.0]), ..Default::default() }).unwrap();
    b.set_gravity(9.81).unwrap();
    let e = b.build().unwrap_err();
    assert_eq!(e.kind, tubdrum_core::ErrorKind::NoStableEquilibrium, "{e}");
}

#[test]
fn without_damping_and_unbalance_the_jacobi_integral_is_conserved_along_the_flow() {
    // d/dt (T₂ + V) = q̇ᵀ·(f − ∇V) − ... : with no dampers, no unbalance and constant ω, the Jacobi
    // integral T₂ − T₀ + V is constant; T₀ = ½J_p·ω² is, so T₂ + V is (T₂: kinetic energy with the
    // drum not spinning). Its rate along the exact equations, ∂E/∂q·q̇ + ∂E/∂q̇·q̈, must vanish.
    let m = asymmetric_with(9.81, 100.0, 0.0, false);
    let q = m.equilibrium.unwrap().pose + Vec6::new(0.004, -0.003, 0.002, 0.03, -0.02, 0.025);
    let v = Vec6::new(0.05, -0.02, 0.03, 0.4, -0.3, 0.2);
    let drive = Drive { theta: 0.0, omega: 70.0, omegadot: 0.0 };
    let still = Drive { omega: 0.0, ..drive };
    let energy = |q: &Vec6<f64>, v: &Vec6<f64>| kinetic_energy(&m, q, v, &still) + potential(&m, q);
    let a = acceleration(&m, &q, &v, &drive).unwrap();
    let d = 1e-6;
    let mut rate = 0.0;
    for j in 0..6 {
        let mut e = Vec6::zeros();
        e[j] = d;
        rate += (energy(&(q + e), &v) - energy(&(q - e), &v)) / (2.0 * d) * v[j];
        rate += (energy(&q, &(v + e)) - energy(&q, &(v - e))) / (2.0 * d) * a[j];
    }
    let scale = v.norm() * potential_gradient(&m, &q).norm() + 1.0;
    assert!(rate.abs() < 1e-7 * scale, "dE/dt = {rate} (scale {scale})");
}

#[test]
fn f32_static_equilibrium_is_the_f64_one_to_f32_precision() {
    // f32 firmware: the static pose is converged to the f32 rounding of the load, not stopped at a
    // tolerance that leaves newtons of unbalanced force (the pose's scale is ~0.05 m, f32 ε ≈ 1.2e-7:
    // a few 1e-8 m of rounding, bounded here by 1e-6 m / rad)
    use tubdrum_core::firmware::reference::reference_builder_hanging;
    let q64 = reference_builder_hanging::<f64>().unwrap().build().unwrap().equilibrium.unwrap().pose;
    let m32 = reference_builder_hanging::<f32>().unwrap().build().unwrap();
    let q32 = m32.equilibrium.unwrap().pose;
    for i in 0..6 {
        assert!((q32[i] as f64 - q64[i]).abs() < 1e-6, "coordinate {i}: {} vs {}", q32[i], q64[i]);
    }
    // and the f32 generalized force there is at the f32 rounding of the weight (≈ 600 N · 1e-7 · Σ terms)
    let g = potential_gradient(&m32, &q32);
    assert!(g.amax() < 1e-3, "{g}");
}
