//! Assembly properties (docs/theory.md "Equations of motion"): symmetry, definiteness, the paper's a_ij
//! formulas term by term, invariance under moving the reference point, symmetric layouts.

use nalgebra::{Matrix3, Matrix6, Vector3};
use proptest::prelude::*;
use tubdrum_core::assembly::{point_transfer, skew};
use tubdrum_core::element::{ElementSpec, Projection};
use tubdrum_core::model::{DrumSpec, TubSpec, UnbalanceSpec};
use tubdrum_core::{Machine, MachineBuilder};

fn tub() -> TubSpec {
    TubSpec { mass: 50.0, inertia: [[1.5, 0.0, 0.0], [0.0, 2.0, 0.0], [0.0, 0.0, 1.7]] }
}

fn drum(d: [f64; 3]) -> DrumSpec {
    DrumSpec { mass: 10.0, transverse_inertia: 0.2, polar_inertia: 0.4, axis: [d[0], d[2]], center: d[1], radius: None }
}

fn components(attach: [f64; 3], c: [f64; 3]) -> ElementSpec {
    ElementSpec { attach, components: Some(c), ..Default::default() }
}

fn build(springs: &[ElementSpec], dampers: &[ElementSpec], d: [f64; 3]) -> Machine<f64> {
    let mut b = MachineBuilder::<f64>::new(&tub(), &drum(d)).unwrap();
    for s in springs {
        b.add_spring(s).unwrap();
    }
    for s in dampers {
        b.add_damper(s).unwrap();
    }
    b.add_unbalance(&UnbalanceSpec { amount: Some(0.1), ..Default::default() }).unwrap();
    b.build().unwrap()
}

fn rel_close(a: f64, b: f64, tol: f64) -> bool {
    (a - b).abs() <= tol * (1.0 + a.abs().max(b.abs()))
}

/// The paper's a_ij for diagonal element tensors diag(C_x, C_y, C_z) at r = (x, y, z) (docs/theory.md).
fn paper_aij(elems: &[([f64; 3], [f64; 3])]) -> Matrix6<f64> {
    let mut a = Matrix6::zeros();
    for &([x, y, z], [cx, cy, cz]) in elems {
        a[(0, 0)] += cx;
        a[(1, 1)] += cy;
        a[(2, 2)] += cz;
        a[(3, 3)] += cz * y * y + cy * z * z;
        a[(4, 4)] += cx * z * z + cz * x * x;
        a[(5, 5)] += cx * y * y + cy * x * x;
        a[(0, 4)] += cx * z;
        a[(0, 5)] += -cx * y;
        a[(1, 3)] += -cy * z;
        a[(1, 5)] += cy * x;
        a[(2, 3)] += cz * y;
        a[(2, 4)] += -cz * x;
        a[(3, 4)] += -cz * x * y;
        a[(3, 5)] += -cy * x * z;
        a[(4, 5)] += -cx * y * z;
    }
    for i in 0..6 {
        for j in 0..i {
            a[(i, j)] = a[(j, i)];
        }
    }
    a
}

#[test]
fn a_and_d_equal_paper_aij_term_by_term() {
    let elems = [
        ([0.21, -0.03, 0.22], [120.0, 340.0, 5600.0]),
        ([-0.18, 0.05, 0.19], [150.0, 300.0, 6100.0]),
        ([0.02, 0.20, 0.05], [401.9, 3000.0, 1500.0]),
        ([-0.12, -0.07, -0.26], [60.0, 20.0, 170.0]),
    ];
    let specs: Vec<_> = elems.iter().map(|&(r, c)| components(r, c)).collect();
    let m = build(&specs, &specs, [0.01, 0.02, -0.01]);
    let expect = paper_aij(&elems);
    for (name, got) in [("A", m.stiffness_matrix()), ("D", m.damping_matrix())] {
        for i in 0..6 {
            for j in 0..6 {
                assert!(
                    rel_close(got[(i, j)], expect[(i, j)], 1e-13),
                    "{name}[{i},{j}] = {} but the paper's a_ij gives {}",
                    got[(i, j)],
                    expect[(i, j)]
                );
            }
        }
    }
}

#[test]
fn symmetric_layout_gives_diagonal_a_and_d() {
    // eight identical isolators at (±a, ±b, ±c): every static and centrifugal moment cancels
    let mut specs = Vec::new();
    for sx in [-1.0, 1.0] {
        for sy in [-1.0, 1.0] {
            for sz in [-1.0, 1.0] {
                specs.push(components([0.2 * sx, 0.15 * sy, 0.1 * sz], [300.0, 250.0, 800.0]));
            }
        }
    }
    let m = build(&specs, &specs, [0.0; 3]);
    for a in [m.stiffness_matrix(), m.damping_matrix()] {
        for i in 0..6 {
            for j in 0..6 {
                if i != j {
                    assert!(a[(i, j)].abs() < 1e-12 * a.amax(), "off-diagonal [{i},{j}] = {}", a[(i, j)]);
                }
            }
        }
    }
}

#[test]
fn gyroscopic_and_run_up_terms_are_where_model_md_puts_them() {
    let m = build(&[components([0.0, 0.0, 0.3], [1.0, 1.0, 1.0])], &[], [0.0; 3]);
    let g = m.gyroscopic(3.0);
    assert_eq!(g[(3, 5)], -0.4 * 3.0);
    assert_eq!(g[(5, 3)], 0.4 * 3.0);
    assert_eq!(g.iter().filter(|v| **v != 0.0).count(), 2);
    let k = m.k_omegadot();
    assert_eq!(k[(3, 5)], -0.4);
    assert_eq!(k.iter().filter(|v| **v != 0.0).count(), 1);
}

#[test]
fn mass_matrix_blocks_follow_model_md() {
    let d = [0.03, -0.05, 0.02];
    let m = build(&[components([0.0, 0.0, 0.3], [1.0, 1.0, 1.0])], &[], d);
    let mm = m.mass_matrix();
    let (m2, dv) = (10.0, Vector3::new(d[0], d[1], d[2]));
    let s = skew(&dv);
    let expect_rot = Matrix3::new(1.5, 0.0, 0.0, 0.0, 2.0, 0.0, 0.0, 0.0, 1.7)
        + Matrix3::from_diagonal(&Vector3::new(0.2, 0.4, 0.2))
        + s.transpose() * s * m2;
    for i in 0..3 {
        for j in 0..3 {
            assert!(rel_close(mm[(i, j)], if i == j { 60.0 } else { 0.0 }, 1e-15));
            assert!(rel_close(mm[(i, j + 3)], m2 * s[(j, i)], 1e-15));
            assert!(rel_close(mm[(i + 3, j + 3)], expect_rot[(i, j)], 1e-14));
        }
    }
    // J_a1 includes m2 (y_D² + z_D²) (the paper's parallel-axis terms)
    assert!(rel_close(mm[(3, 3)], 1.5 + 0.2 + m2 * (d[1] * d[1] + d[2] * d[2]), 1e-14));
}

fn arb_vec3(r: f64) -> impl Strategy<Value = [f64; 3]> {
    [-r..r, -r..r, -r..r]
}

fn arb_element() -> impl Strategy<Value = ElementSpec> {
    (arb_vec3(0.4), arb_vec3(1.0), 0.0..9000.0f64, 0.0..2000.0f64, 0u8..3, 0.0..90.0f64, -20.0..20.0f64, any::<bool>())
        .prop_map(|(attach, dir, k, k_lat, form, chi, phi, left)| match form {
            0 => ElementSpec {
                attach,
                axial: Some(k),
                lateral: Some(k_lat),
                anchor: Some([attach[0] + dir[0], attach[1] + dir[1], attach[2] + dir[2] + 1.5]),
                ..Default::default()
            },
            1 => ElementSpec {
                attach,
                axial: Some(k),
                angle_deg: Some(chi),
                splay: Some(if left { -1.0 } else { 1.0 }),
                rotation_deg: Some(phi),
                projection: if left { Projection::Paper } else { Projection::Tensor },
                ..Default::default()
            },
            _ => components(attach, [k, k_lat, k * 0.5]),
        })
}

fn arb_machine() -> impl Strategy<Value = Machine<f64>> {
    (
        10.0..100.0f64,
        [1.0..2.0f64, 1.0..2.0f64, 1.0..2.0f64],
        arb_vec3(1.0),
        0.0..30.0f64,
        arb_vec3(0.1),
        proptest::collection::vec(arb_element(), 1..8),
        proptest::collection::vec(arb_element(), 0..6),
    )
        .prop_map(|(m1, p, axis, m2, d, springs, dampers)| {
            // full inertia tensor R·diag(p)·Rᵀ (triangle inequalities hold for p in [1, 2])
            let rot = nalgebra::Rotation3::from_scaled_axis(Vector3::new(axis[0], axis[1], axis[2]));
            let j = rot.matrix() * Matrix3::from_diagonal(&Vector3::new(p[0], p[1], p[2])) * rot.matrix().transpose();
            let j = (j + j.transpose()) * 0.5;
            let tub = TubSpec { mass: m1, inertia: [[j[(0, 0)], j[(0, 1)], j[(0, 2)]], [j[(1, 0)], j[(1, 1)], j[(1, 2)]], [j[(2, 0)], j[(2, 1)], j[(2, 2)]]] };
            let drum = DrumSpec { mass: m2, transverse_inertia: 0.3, polar_inertia: 0.5, axis: [d[0], d[2]], center: d[1], radius: None };
            let mut b = MachineBuilder::<f64>::new(&tub, &drum).unwrap();
            for s in &springs {
                b.add_spring(s).unwrap();
            }
            for s in &dampers {
                b.add_damper(s).unwrap();
            }
            b.build().unwrap()
        })
}

fn min_eig(a: &Matrix6<f64>) -> f64 {
    nalgebra::SymmetricEigen::new(*a).eigenvalues.min()
}

fn cases() -> u32 {
    std::env::var("TUBDRUM_FUZZ_CASES").ok().and_then(|v| v.parse().ok()).unwrap_or(256)
}

proptest! {
    #![proptest_config(ProptestConfig { cases: cases(), failure_persistence: None, ..ProptestConfig::default() })]

    #[test]
    fn matrices_have_their_symmetries(m in arb_machine(), w in -500.0..500.0f64) {
        let (mm, a, d, g) = (m.mass_matrix(), m.stiffness_matrix(), m.damping_matrix(), m.gyroscopic(w));
        prop_assert_eq!(mm, mm.transpose());
        prop_assert_eq!(a, a.transpose());
        prop_assert_eq!(d, d.transpose());
        prop_assert_eq!(g, -g.transpose());
        prop_assert!(nalgebra::Cholesky::new(mm).is_some(), "M not positive definite");
        prop_assert!(min_eig(&a) >= -1e-9 * a.amax().max(1.0));
        prop_assert!(min_eig(&d) >= -1e-9 * d.amax().max(1.0));
    }

    #[test]
    fn moving_the_reference_point_transforms_a_and_d(m in arb_machine(), p in arb_vec3(0.3)) {
        // Re-expressed about point P (attachments r − P), coordinates q' = S·q with
        // S = [[I, −[P]×], [0, I]] (u' = u + ψ × P): A' = S⁻ᵀ·A·S⁻¹.
        let pv = Vector3::new(p[0], p[1], p[2]);
        let mut s_inv = Matrix6::identity();
        s_inv.fixed_view_mut::<3, 3>(0, 3).copy_from(&skew(&pv));
        for (orig, list) in [(m.stiffness_matrix(), m.springs()), (m.damping_matrix(), m.dampers())] {
            let mut moved = Matrix6::zeros();
            for e in list {
                let t = point_transfer(&(e.attach - pv));
                moved += t.transpose() * e.tensor * t;
            }
            let expect = s_inv.transpose() * orig * s_inv;
            let scale = orig.amax().max(1.0);
            prop_assert!((moved - expect).amax() <= 1e-10 * scale, "max diff {}", (moved - expect).amax());
        }
    }

    #[test]
    fn point_transfer_is_rigid_body_kinematics(r in arb_vec3(1.0), q in [-1.0..1.0f64, -1.0..1.0, -1.0..1.0, -0.1..0.1, -0.1..0.1, -0.1..0.1]) {
        let rv = Vector3::new(r[0], r[1], r[2]);
        let u = Vector3::new(q[0], q[1], q[2]);
        let psi = Vector3::new(q[3], q[4], q[5]);
        let qv = nalgebra::Vector6::from_row_slice(&q);
        let moved = point_transfer(&rv) * qv;
        prop_assert!((moved - (u + psi.cross(&rv))).amax() < 1e-14);
    }

    #[test]
    fn steady_forcing_is_the_phasor_of_q_t(m in arb_machine(), w in 1.0..200.0f64, th in 0.0..6.3f64) {
        let mut b = m;
        // attach two unbalances through a fresh builder is not exposed; use the machine's forcing
        // with its (possibly empty) unbalance list extended via with_single_unbalance.
        b = b.with_single_unbalance(tubdrum_core::model::Unbalance { amount: 0.2, axial: 0.05, phase: 0.7, mass: None });
        let f = b.forcing_amplitude(w);
        let q = b.forcing(th, w, 0.0);
        let rot = nalgebra::Complex::new(th.cos(), th.sin());
        for k in 0..6 {
            prop_assert!(((f[k] * rot).re - q[k]).abs() <= 1e-10 * (1.0 + q.amax()));
        }
    }
}
