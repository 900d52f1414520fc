//! Fuzz targets of tubdrum.
//!
//! Each target takes arbitrary bytes and must never panic except through its own `assert!`s, which
//! state what tubdrum promises: an input is either refused with an error, or its results are
//! finite and satisfy an independent check (symmetry and definiteness of the assembled matrices,
//! the residual of the steady-state solve, the trace of the state matrix for the eigenvalues).
//!
//! The same functions are driven two ways:
//! - by libFuzzer through cargo-fuzz (`rust/tubdrum-fuzz/fuzz`, `make fuzz-libfuzzer`), coverage
//!   guided, for campaigns;
//! - by `tests/smoke.rs` on the stable toolchain with seeded random bytes and the checked-in
//!   corpus (`corpus/<target>/`), bounded, inside `make test`.

pub mod input;
pub mod machine;

use input::Input;
use machine::{decode_machine, decode_profile};
use tubdrum_core::harmonic::{HarmonicSystem, SteadyStateKernel};
use tubdrum_core::modal::QuadraticPencil;
use tubdrum_core::stepper::{Scheme, State, Stepper};
use tubdrum_core::{CVec6, Complex, Mat6, Vec6};

/// A fuzz target: bytes in, a panic when a promise is broken.
pub type Target = fn(&[u8]);

/// Every target, by name (the cargo-fuzz binaries and the corpus folders use the same names).
pub const TARGETS: [(&str, Target); 6] = [
    ("model", model),
    ("harmonic", harmonic),
    ("modal", modal),
    ("stepper", stepper),
    ("scenario_text", scenario_text),
    ("scenario_splice", scenario_splice),
];

fn all_finite(m: &Mat6<f64>) -> bool {
    m.iter().all(|v| v.is_finite())
}

fn cvec_finite(x: &CVec6<f64>) -> bool {
    x.iter().all(|v| v.re.is_finite() && v.im.is_finite())
}

/// Speed from bytes: inside the validated range [0, 1e4] rad/s most of the time, anything else
/// sometimes (the analyses must refuse it).
fn speed(inp: &mut Input) -> f64 {
    inp.number(0.0, 400.0)
}

/// Model validation and assembly: an accepted machine has finite M, A, D, G(ω), K_ω̇ and Q(t),
/// with M symmetric positive definite, A and D symmetric positive semi-definite to rounding, G
/// skew.
pub fn model(data: &[u8]) {
    let mut inp = Input::new(data);
    let Some(m) = decode_machine(&mut inp) else { return };
    let (mm, a, d) = (m.mass_matrix(), m.stiffness_matrix(), m.damping_matrix());
    assert!(all_finite(&mm) && all_finite(&a) && all_finite(&d), "accepted machine assembled non-finite M, A or D");
    assert_eq!(mm, mm.transpose(), "M not symmetric");
    assert_eq!(a, a.transpose(), "A not symmetric");
    assert_eq!(d, d.transpose(), "D not symmetric");
    assert!(nalgebra::Cholesky::new(mm).is_some(), "accepted machine has M not positive definite: {mm}");
    // Assembly rounding: each element adds Tᵀ·K·T with entries up to ‖K‖·(1 + |r|)², so the
    // sum carries an absolute error of order ε·Σ‖K‖·(1 + |r|)², large relative to max|A| when
    // big lever arms cancel (a spring 10 km out, pointing along its arm).
    let rounding = |els: &[tubdrum_core::model::Element<f64>]| {
        els.iter().map(|e| e.tensor.amax() * (1.0 + e.attach.amax()).powi(2)).sum::<f64>() * 64.0 * f64::EPSILON
    };
    for (name, s, round) in [("A", a, rounding(m.springs())), ("D", d, rounding(m.dampers()))] {
        // positive semi-definite to rounding: S/max|S| + 1e-9·I has a Cholesky factor
        // (nalgebra's symmetric QR is not used here: it returns NaN on matrices whose entries
        // span 1e-190 … 1, which accepted layouts produce, e.g. an attachment at y = 1e-98 m)
        let scale = s.amax().max(f64::MIN_POSITIVE);
        if scale < 1e-280 {
            // constants near the subnormal range (k ≈ 1e-308 N/m): the assembled entries carry
            // only a few significant bits, so no rounding-level check applies; such a matrix is
            // zero for every analysis (the undamped modes come out rigid)
            continue;
        }
        let shifted = s / scale + Mat6::identity() * (1e-9 + round / scale);
        assert!(nalgebra::Cholesky::new(shifted).is_some(), "{name} indefinite beyond rounding: {name}/max|{name}| = {:e}", s / scale);
    }
    // The undamped modes (A·φ = λ·M·φ): refused, or finite frequencies and M-orthonormal shapes.
    if let Ok(um) = tubdrum_core::modal::undamped_modes(&mm, &a) {
        assert!(um.frequencies_hz.iter().all(|f| f.is_finite() && *f >= 0.0), "undamped frequencies {}", um.frequencies_hz);
        assert!(um.shapes.iter().all(|v| v.is_finite()), "non-finite undamped shapes");
        // rounding grows with the conditioning of M (a 1e12 kg drum on a 100 kg tub is accepted):
        // 36·max|M|·max|M⁻¹| bounds cond₂(M) from above
        let cond = nalgebra::Cholesky::new(mm).map_or(f64::INFINITY, |c| 36.0 * mm.amax() * c.inverse().amax());
        let ortho = um.shapes.transpose() * mm * um.shapes - Mat6::identity();
        let tol = 1e-13 * cond + 1e-12;
        assert!(ortho.amax() <= tol, "shapes not M-orthonormal: max |ΦᵀMΦ − I| = {:e} > {tol:e} (cond(M) ≲ {cond:e})", ortho.amax());
    }
    let w = speed(&mut inp);
    if !(w.is_finite() && w.abs() <= 1e4) {
        return;
    }
    let g = m.gyroscopic(w);
    assert!(all_finite(&g) && g == -g.transpose(), "G(ω) not finite and skew at ω = {w}");
    assert!(all_finite(&m.k_omegadot()));
    let theta = inp.number(-10.0, 10.0);
    let wdot = inp.number(-100.0, 100.0);
    if theta.is_finite() && theta.abs() < 1e6 && wdot.is_finite() && wdot.abs() < 1e6 {
        let f = m.forcing(theta, w, wdot);
        assert!(f.iter().all(|v| v.is_finite()), "Q(θ = {theta}, ω = {w}, ω̇ = {wdot}) not finite");
    }
}

/// The steady-state solve: the batched kernel either refuses a speed or returns a finite X with a
/// small backward error ‖Z(ω)·X − F(ω)‖ ≤ tol·(‖Z‖·‖X‖ + ‖F‖), checked with Z built here from M,
/// A, D, J_p (the kernel itself factors a reordered, split form).
pub fn harmonic(data: &[u8]) {
    let mut inp = Input::new(data);
    let Some(m) = decode_machine(&mut inp) else { return };
    let n = inp.count(24);
    let speeds: Vec<f64> = (0..n).map(|_| speed(&mut inp)).collect();
    let kernel = SteadyStateKernel::new(&m);
    let sys = HarmonicSystem::new(&m);
    let zero = CVec6::from_element(Complex::new(0.0, 0.0));
    let mut out = vec![zero; n];
    if kernel.solve_into(&speeds, &mut out).is_err() {
        return;
    }
    for (&w, x) in speeds.iter().zip(&out) {
        assert!(cvec_finite(x), "kernel returned non-finite X at ω = {w}");
        let (re, im) = sys.dynamic_stiffness(w);
        let f = sys.forcing_shape * Complex::new(w * w, 0.0);
        let zx: CVec6<f64> = re.map(|v| Complex::new(v, 0.0)) * x + im.map(|v| Complex::new(0.0, v)) * x;
        let resid = (zx - f).iter().map(|c| c.norm()).fold(0.0, f64::max);
        let znorm = re.amax().max(im.amax());
        let xnorm = x.iter().map(|c| c.norm()).fold(0.0, f64::max);
        let fnorm = f.iter().map(|c| c.norm()).fold(0.0, f64::max);
        // (+ the smallest normal number: a subnormal forcing gives X = 0 by underflow, which is
        // the right answer to every representable digit)
        let bound = 1e-9 * (6.0 * znorm * xnorm + fnorm) + f64::MIN_POSITIVE;
        assert!(
            resid <= bound || resid == 0.0,
            "steady-state residual {resid:e} > {bound:e} at ω = {w} (‖Z‖ {znorm:e}, ‖X‖ {xnorm:e}, ‖F‖ {fnorm:e})"
        );
    }
}

/// The gyroscopic eigenvalues: refused, or twelve finite values in conjugate pairs whose sum is
/// the trace of the state matrix (an invariant of the similarity transforms the QR uses).
pub fn modal(data: &[u8]) {
    let mut inp = Input::new(data);
    let Some(m) = decode_machine(&mut inp) else { return };
    let Ok(pencil) = QuadraticPencil::of_machine(&m) else { return };
    let w = speed(&mut inp);
    let Ok(lambda) = pencil.eigenvalues(w) else { return };
    assert!(lambda.iter().all(|l| l.re.is_finite() && l.im.is_finite()), "non-finite eigenvalue at ω = {w}");
    let rows = pencil.state_rows(w);
    let trace: f64 = (0..rows.len()).map(|i| rows.get(i).and_then(|r| r.get(i)).copied().unwrap_or(0.0)).sum();
    let norm = rows.iter().flatten().fold(0.0f64, |acc, v| acc.max(v.abs()));
    let sum_re: f64 = lambda.iter().map(|l| l.re).sum();
    let sum_im: f64 = lambda.iter().map(|l| l.im).sum();
    let tol = 1e-9 * 144.0 * norm.max(f64::MIN_POSITIVE);
    assert!((sum_re - trace).abs() <= tol, "Σλ = {sum_re:e} but trace = {trace:e} (‖A‖ {norm:e}) at ω = {w}");
    assert!(sum_im.abs() <= tol, "Σ Im λ = {sum_im:e}: eigenvalues not in conjugate pairs");
}

/// Fixed-step stepping (Newmark or generalized-α) under a profile from bytes: the stepper refuses
/// the step or the profile, or every state it returns is finite and its clock is t₀ + k·h.
pub fn stepper(data: &[u8]) {
    let mut inp = Input::new(data);
    let Some(m) = decode_machine(&mut inp) else { return };
    let Some(profile) = decode_profile(&mut inp) else { return };
    let scheme = if inp.flag() {
        Scheme::newmark_average()
    } else {
        match Scheme::generalized_alpha(inp.number(0.0, 1.0)) {
            Ok(s) => s,
            Err(_) => return,
        }
    };
    let h = inp.number(1e-5, 5e-3);
    let Ok(mut st) = Stepper::new(&m, &profile, scheme, h) else { return };
    let q0 = Vec6::from_fn(|_, _| inp.number(-1e-2, 1e-2));
    if !q0.iter().all(|v| v.is_finite() && v.abs() < 1.0) {
        return;
    }
    let Ok(mut s) = st.initial_state(0.0, q0, Vec6::zeros()) else { return };
    let steps = 1 + inp.count(200);
    for k in 1..=steps {
        if st.step(&mut s).is_err() {
            return;
        }
        let State { t, q, qdot, qddot } = s;
        assert!(
            q.iter().chain(qdot.iter()).chain(qddot.iter()).all(|v| v.is_finite()),
            "stepper returned Ok with a non-finite state at step {k} (h = {h:e})"
        );
        let expect = k as f64 * h;
        assert!((t - expect).abs() <= 1e-9 * expect.max(1.0), "clock t = {t} after {k} steps of {h}");
    }
}

/// Host-level checks of an accepted scenario: matrices, modes, a short unbalance response and a
/// gyroscopic solve are refused or finite.
fn host_checks(machine: &tubdrum::Machine) {
    let Ok(mat) = machine.matrices(10.0, 1.0) else { return };
    assert!(all_finite(&mat.mass) && all_finite(&mat.stiffness) && all_finite(&mat.damping), "host matrices not finite");
    if let Ok(modes) = machine.undamped_modes() {
        assert!(modes.frequencies_hz.iter().all(|f| f.is_finite()), "non-finite undamped frequency");
    }
    if let Ok(r) = tubdrum::harmonic::unbalance_response(machine, &[0.0, 30.0, 60.0, 125.6], None) {
        assert!(r.q.iter().all(cvec_finite), "unbalance_response Ok with non-finite q");
    }
    if let Ok(g) = tubdrum::modal::gyroscopic_modes(machine, 50.0) {
        assert!(g.modes.iter().all(|md| md.frequency_hz().is_finite() && md.damping_ratio().is_finite()));
    }
}

/// Scenario parsing from arbitrary text: an error (with a field path) or a machine that passes
/// [`host_checks`].
pub fn scenario_text(data: &[u8]) {
    let text = String::from_utf8_lossy(data);
    match tubdrum::Machine::from_toml_str(&text) {
        Ok(machine) => host_checks(&machine),
        Err(e) => assert!(!e.to_string().is_empty(), "an error without a message"),
    }
}

/// Tokens that break scenario files: numbers past every range, wrong types, table syntax.
const SPLICES: [&str; 20] = [
    "nan", "inf", "-inf", "-1e308", "1e-320", "1e400", "[", "]", "\"x\"", "0", "-0.0", "[[spring]]", "[[damper]]",
    "=", "\n", "true", "{}", "[1, 2]", "1e13", "[[unbalance]]\namount = 1e300\n",
];

/// The reference scenario with up to four splices chosen by the bytes (position, length cut,
/// token or raw bytes inserted): most inputs stay close to a valid file, so validation and the
/// analyses behind it are reached.
pub fn scenario_splice(data: &[u8]) {
    let mut inp = Input::new(data);
    let mut text = tubdrum::REFERENCE_TOML.to_string();
    for _ in 0..1 + inp.count(3) {
        let pos = (usize::from(inp.byte()) << 8 | usize::from(inp.byte())) % (text.len() + 1);
        let cut = inp.count(40);
        let tok_i = inp.byte();
        let token = match SPLICES.get(usize::from(tok_i) % 24) {
            Some(t) => (*t).to_string(),
            None => {
                let v = inp.number(-1e3, 1e3);
                format!("{v:?}")
            }
        };
        let mut start = pos.min(text.len());
        while !text.is_char_boundary(start) {
            start -= 1;
        }
        let mut end = (start + cut).min(text.len());
        while !text.is_char_boundary(end) {
            end -= 1;
        }
        text.replace_range(start..end, &token);
    }
    if !inp.is_empty() && inp.flag() {
        text.push_str(&inp.rest_as_text());
    }
    scenario_text(text.as_bytes());
}
