//! Steady-state unbalance response: the batched kernel against the pivoted reference solve, the
//! closed forms of docs/theory.md (cases 3 and 4), linearity, support forces, errors.
use tubdrum::harmonic::{unbalance_response, point_amplitude};
use tubdrum::Machine;
use tubdrum_core::harmonic::{HarmonicSystem, SteadyStateKernel};
use tubdrum_core::model::UnbalanceSpec;
use tubdrum_core::{Complex, CVec6, Vec3};

fn rel_err(a: &CVec6<f64>, b: &CVec6<f64>) -> f64 {
    let num: f64 = a.iter().zip(b.iter()).map(|(x, y)| (x - y).norm_sqr()).sum::<f64>().sqrt();
    let den: f64 = b.iter().map(|y| y.norm_sqr()).sum::<f64>().sqrt();
    num / den.max(f64::MIN_POSITIVE)
}

/// Componentwise backward error max_i |Z·X − F|_i / (|Z|·|X| + |F|)_i (Oettli–Prager): independent
/// of how X was computed; O(ε) for a backward-stable solve.
fn residual(sys: &HarmonicSystem<f64>, w: f64, x: &CVec6<f64>) -> f64 {
    let (re, im) = sys.dynamic_stiffness(w);
    let f = sys.forcing_shape * Complex::new(w * w, 0.0);
    let mut worst: f64 = 0.0;
    for i in 0..6 {
        let mut s = Complex::new(0.0, 0.0);
        let mut scale = f[i].norm();
        for k in 0..6 {
            let z = Complex::new(re[(i, k)], im[(i, k)]);
            s += z * x[k];
            scale += z.norm() * x[k].norm();
        }
        worst = worst.max((s - f[i]).norm() / scale.max(f64::MIN_POSITIVE));
    }
    worst
}

const REF_VARIANTS: &[&str] = &[
    "",
    "drum.center = 0.09",
    "spring[0].rotation_deg = 3.0\nspring[1].rotation_deg = 3.0",
    "drum.axis = [0.02, -0.03]",
];

fn reference_variants() -> Vec<Machine> {
    let base = Machine::reference().unwrap();
    REF_VARIANTS
        .iter()
        .map(|c| {
            let mut changes = Vec::new();
            for line in c.lines() {
                let (p, v) = line.split_once(" = ").unwrap();
                let val: toml::Value = format!("v = {v}").parse::<toml::Table>().unwrap()["v"].clone();
                changes.push((p.to_string(), val));
            }
            base.with_changes(&changes).unwrap()
        })
        .collect()
}

#[test]
fn kernel_matches_pivoted_solve_and_has_small_residual() {
    for m in reference_variants() {
        let kernel = SteadyStateKernel::new(&m.model);
        let sys = HarmonicSystem::new(&m.model);
        let speeds: Vec<f64> = (0..3000).map(|i| 0.05 + i as f64 * 0.05).collect();
        let mut out = vec![CVec6::from_element(Complex::new(0.0, 0.0)); speeds.len()];
        kernel.solve_into(&speeds, &mut out).unwrap();
        let mut worst: f64 = 0.0;
        for (w, x) in speeds.iter().zip(&out) {
            let r = sys.response(*w).unwrap();
            assert!(rel_err(x, &r) < 1e-10, "w = {w}: {}", rel_err(x, &r));
            // backward stable: the residual is at the level of the pivoted solve's
            let (rk, rp) = (residual(&sys, *w, x), residual(&sys, *w, &r));
            worst = worst.max(rk / rp.max(1e-16));
            assert!(rk < 1e-13, "w = {w}: residual {rk} vs pivoted {rp}");
        }
        let fallbacks = kernel.fallback_count(&speeds);
        println!("worst residual ratio kernel/pivoted: {worst}; {fallbacks} of {} speeds pivoted", speeds.len());
        assert!(fallbacks < speeds.len() / 20, "the fast path should be the common case");
    }
}

#[test]
fn results_do_not_depend_on_how_speeds_are_grouped() {
    let m = Machine::reference().unwrap();
    let kernel = SteadyStateKernel::new(&m.model);
    let speeds: Vec<f64> = (0..37).map(|i| 1.0 + i as f64 * 3.3).collect();
    let all = unbalance_response(&m, &speeds, None).unwrap().q;
    for (i, w) in speeds.iter().enumerate() {
        // bitwise: one speed alone (padded lanes) equals the same speed inside a batch
        assert_eq!(kernel.response(*w).unwrap(), all[i]);
    }
}

#[test]
fn flat_in_place_solve_equals_the_response_bit_for_bit() {
    // the binding writes q straight into its NumPy array through unbalance_response_into: the
    // values must be those of unbalance_response (every speed, chunk boundaries included), with
    // and without replaced unbalances, and the errors the same
    let m = Machine::reference().unwrap();
    let speeds: Vec<f64> = (0..2500).map(|i| i as f64 * 0.052).collect();
    let u = [UnbalanceSpec { amount: Some(0.2), mass: None, radius: None, axial: Some(0.05), phase_deg: 30.0 }];
    for unb in [None, Some(&u[..])] {
        let r = unbalance_response(&m, &speeds, unb).unwrap().q;
        let mut flat = vec![Complex::new(f64::NAN, f64::NAN); 6 * speeds.len()];
        tubdrum::harmonic::unbalance_response_into(&m, &speeds, unb, &mut flat, tubdrum::Cancel::NEVER).unwrap();
        for (i, x) in r.iter().enumerate() {
            for k in 0..6 {
                let (a, b) = (flat[6 * i + k], x[k]);
                assert!(a.re.to_bits() == b.re.to_bits() && a.im.to_bits() == b.im.to_bits(), "speed {i}, dof {k}");
            }
        }
    }
    let mut short = vec![Complex::new(0.0, 0.0); 6 * speeds.len() - 1];
    assert!(tubdrum::harmonic::unbalance_response_into(&m, &speeds, None, &mut short, tubdrum::Cancel::NEVER).is_err());
    let mut one = vec![Complex::new(0.0, 0.0); 6];
    for bad in [f64::NAN, -1.0, f64::INFINITY] {
        let e = tubdrum::harmonic::unbalance_response_into(&m, &[bad], None, &mut one, tubdrum::Cancel::NEVER).unwrap_err();
        assert!(e.to_string().contains("speeds"), "{e}");
    }
}

/// A symmetric decoupled layout (docs/theory.md case 3): four identical diagonal springs and dampers at
/// (±a, 0, ±c) in the XZ plane, d = 0, J_p = 0. The vertical motion is then one DOF:
/// z = U·ω² / (k_z − m·ω² + i·ω·h_z), m = m₁ + m₂, k_z = 4·c_z, h_z = 4·h_z1.
fn decoupled(polar: f64, damping: f64) -> Machine {
    let mut s = String::from(
        "[tub]\nmass = 40.0\ninertia = [1.5, 2.0, 1.7]\n[drum]\nmass = 10.0\n",
    );
    s += &format!("inertia = {{ transverse = 0.2, polar = {polar} }}\n");
    s += "[[unbalance]]\namount = 0.2\n";
    for (x, z) in [(0.2, 0.15), (-0.2, 0.15), (0.2, -0.15), (-0.2, -0.15)] {
        s += &format!("[[spring]]\nattach = [{x}, 0.0, {z}]\ncomponents = [3000.0, 2500.0, 8000.0]\n");
        if damping > 0.0 {
            s += &format!("[[damper]]\nattach = [{x}, 0.0, {z}]\ncomponents = [{damping}, {damping}, {damping}]\n");
        }
    }
    Machine::from_toml_str(&s).unwrap()
}

#[test]
fn one_dof_closed_form_on_decoupled_layout() {
    let m = decoupled(0.0, 40.0);
    let (mass, kz, hz, kx, hx, u) = (50.0, 4.0 * 8000.0, 4.0 * 40.0, 4.0 * 3000.0, 4.0 * 40.0, 0.2);
    let speeds: Vec<f64> = (1..400).map(|i| i as f64 * 0.25).collect();
    let r = unbalance_response(&m, &speeds, None).unwrap();
    for (w, x) in speeds.iter().zip(&r.q) {
        let w2 = w * w;
        // F = U·ω²·(1, 0, i): x = U ω² / (k_x − mω² + iωh_x), z = i·U ω² / (k_z − mω² + iωh_z)
        let ex = Complex::new(u * w2, 0.0) / Complex::new(kx - mass * w2, w * hx);
        let ez = Complex::new(0.0, u * w2) / Complex::new(kz - mass * w2, w * hz);
        assert!((x[0] - ex).norm() <= 1e-12 * ex.norm(), "x at {w}");
        assert!((x[2] - ez).norm() <= 1e-12 * ez.norm(), "z at {w}");
        for k in [1, 3, 4, 5] {
            assert!(x[k].norm() <= 1e-12 * ez.norm(), "coordinate {k} should stay at rest at {w}");
        }
    }
}

#[test]
fn supercritical_limit_is_u_over_total_mass() {
    // d = 0, one static unbalance at y = 0; with gyroscopics too (J_p > 0 only couples tilts).
    let m = decoupled(0.4, 40.0);
    let u = 0.2;
    let limit = u / 50.0;
    // (speeds within the validated range, at most MAX_SPEED = 1e4 rad/s; ω_n = 25 rad/s)
    let r = unbalance_response(&m, &[1e3, 1e4], None).unwrap();
    for x in &r.q {
        let amp = x[0].norm();
        assert!((amp - limit).abs() < 1e-3 * limit, "{amp} vs {limit}");
        assert!((x[2].norm() - limit).abs() < 1e-3 * limit);
    }
    // and it approaches from above with error O((ω_n/ω)²)
    let e3 = (r.q[0][0].norm() - limit).abs();
    let e4 = (r.q[1][0].norm() - limit).abs();
    assert!(e4 < e3 / 50.0);
}

#[test]
fn exact_undamped_resonance_is_a_numerical_error_not_a_number() {
    let m = decoupled(0.0, 0.0);
    let wz = (4.0f64 * 8000.0 / 50.0).sqrt();
    let e = unbalance_response(&m, &[1.0, wz, 50.0], None).unwrap_err();
    assert!(matches!(e, tubdrum::Error::Numerical(_)), "{e:?}");
    assert!(e.to_string().contains("singular"), "{e}");
}

#[test]
fn bad_speeds_are_argument_errors() {
    let m = Machine::reference().unwrap();
    for bad in [vec![], vec![1.0, f64::NAN], vec![-1.0], vec![f64::INFINITY]] {
        let e = unbalance_response(&m, &bad, None).unwrap_err();
        assert!(matches!(e, tubdrum::Error::Argument { ref name, .. } if name == "speeds"), "{e:?}");
    }
}

#[test]
fn speed_zero_gives_zero_even_without_springs() {
    let m = Machine::from_toml_str("[tub]\nmass = 10.0\ninertia = [1.0, 1.0, 1.0]\n[drum]\nmass = 1.0\ninertia = { transverse = 0.0, polar = 0.0 }\n[[unbalance]]\namount = 0.1\n")
        .unwrap();
    let r = unbalance_response(&m, &[0.0], None).unwrap();
    assert!(r.q[0].iter().all(|v| *v == Complex::new(0.0, 0.0)));
}

#[test]
fn linearity_doubling_and_superposition() {
    let m = Machine::reference().unwrap().with_changes(&[("drum.center".into(), toml::Value::Float(0.06))]).unwrap();
    let speeds: Vec<f64> = (1..200).map(|i| i as f64 * 0.7).collect();
    let u1 = UnbalanceSpec { amount: Some(0.1), axial: Some(0.05), phase_deg: 30.0, ..Default::default() };
    let u2 = UnbalanceSpec { amount: Some(0.07), axial: Some(-0.08), phase_deg: 200.0, ..Default::default() };
    let u1x2 = UnbalanceSpec { amount: Some(0.2), ..u1 };
    let r1 = unbalance_response(&m, &speeds, Some(&[u1])).unwrap();
    let r2 = unbalance_response(&m, &speeds, Some(&[u2])).unwrap();
    let r12 = unbalance_response(&m, &speeds, Some(&[u1, u2])).unwrap();
    let r1x2 = unbalance_response(&m, &speeds, Some(&[u1x2])).unwrap();
    for k in 0..speeds.len() {
        let sum = r1.q[k] + r2.q[k];
        assert!(rel_err(&r12.q[k], &sum) < 1e-12);
        assert!(rel_err(&r1x2.q[k], &(r1.q[k] * Complex::new(2.0, 0.0))) < 1e-12);
    }
}

#[test]
fn support_forces_balance_the_tub_in_the_quasi_static_limit() {
    // As ω → 0 inertia and damping vanish: the transmitted force equals the applied force F.
    let m = Machine::reference().unwrap();
    let w = 1e-3;
    let r = unbalance_response(&m, &[w], None).unwrap();
    let (f, mom) = r.transmitted();
    let applied = m.model.forcing_amplitude(w);
    for i in 0..3 {
        assert!((f[0][i] - applied[i]).norm() < 1e-4 * applied[0].norm(), "force {i}");
        assert!((mom[0][i] - applied[i + 3]).norm() < 1e-4 * applied[0].norm(), "moment {i}");
    }
    // and each force is K·T(r)·X (springs) / iω·H·T(r)·X (dampers) of its own attachment point
    let forces = r.support_forces();
    let (ns, nd) = (m.model.springs().len(), m.model.dampers().len());
    assert_eq!(forces.len(), ns + nd);
    let s0 = &m.model.springs()[0];
    let u = point_amplitude(&r.q[0], &s0.attach);
    let expect = s0.tensor.map(|v| Complex::new(v, 0.0)) * u;
    assert!((forces[0] - expect).norm() < 1e-12 * expect.norm());
    let _ = Vec3::<f64>::zeros();
}

#[test]
fn a_zero_pivot_falls_back_to_the_pivoted_solve() {
    // Undamped reference machine at the speed where Z[x,x] = a11 − ω²·m11 vanishes: the
    // unpivoted elimination cannot use that pivot, the system itself is regular (x couples to β).
    let m = Machine::reference()
        .unwrap()
        .with_changes(&[
            ("damper[0].damping".into(), toml::Value::Float(0.0)),
            ("damper[1].damping".into(), toml::Value::Float(0.0)),
            ("damper[2].components".into(), toml::Value::Array(vec![toml::Value::Float(0.0); 3])),
        ])
        .unwrap();
    let (a, ms) = (m.model.stiffness_matrix(), m.model.mass_matrix());
    let w = (a[(0, 0)] / ms[(0, 0)]).sqrt();
    let kernel = SteadyStateKernel::new(&m.model);
    assert_eq!(kernel.fallback_count(&[w]), 1);
    assert_eq!(kernel.fallback_count(&[0.5 * w]), 0);
    let x = kernel.response(w).unwrap();
    let sys = HarmonicSystem::new(&m.model);
    assert_eq!(x, sys.response(w).unwrap());
    assert!(residual(&sys, w, &x) < 1e-13);
}

#[test]
fn the_kernel_runs_in_f32_for_firmware() {
    let m = Machine::reference().unwrap();
    let m32 = m.scenario.build_model::<f32>().unwrap();
    let k32 = SteadyStateKernel::<f32>::new(&m32);
    let k64 = SteadyStateKernel::<f64>::new(&m.model);
    for w in [5.0f32, 8.0, 15.0, 60.0, 125.0] {
        let x32 = k32.response(w).unwrap();
        let x64 = k64.response(w as f64).unwrap();
        let scale: f64 = x64.iter().map(|v| v.norm()).fold(0.0, f64::max);
        for i in 0..6 {
            let d = Complex::new(x32[i].re as f64, x32[i].im as f64) - x64[i];
            assert!(d.norm() < 1e-4 * scale, "w = {w}, dof {i}: {d}");
        }
    }
}
