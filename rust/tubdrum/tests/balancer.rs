//! Ball balancers in time (tubdrum::balancer::simulate): the classical results of docs/theory.md,
//! "Self-balancing devices", each against a closed form.

use tubdrum::balancer::{simulate, BalancedTransient};
use tubdrum::transient::{Model, Options};
use tubdrum::{Cancel, Machine};
use tubdrum_core::profile::{Interpolation, Profile};

/// A small machine whose excited criticals are 18–20 rad/s (x, z translation; the unbalance sits at
/// O, so the tilts are barely excited), ζ ≈ 0.1; a static unbalance U = 0.02 kg·m at 30°.
fn toml(balancer: &str, gravity: f64) -> String {
    format!(
        r#"
[tub]
mass = 50.0
inertia = [2.0, 2.5, 2.0]
[drum]
mass = 10.0
inertia = {{ transverse = 0.2, polar = 0.3 }}
axis = [0.0, 0.0]
center = 0.0
[[unbalance]]
amount = 0.02
phase_deg = 30.0
[[spring]]
attach = [0.0, -0.2, 0.0]
components = [1.0e4, 1.0e4, 1.0e4]
[[spring]]
attach = [0.0, 0.2, 0.0]
components = [1.0e4, 1.0e4, 1.0e4]
[[spring]]
attach = [-0.25, 0.0, 0.0]
components = [0.0, 0.0, 2000.0]
[[spring]]
attach = [0.25, 0.0, 0.0]
components = [0.0, 0.0, 2000.0]
[[damper]]
attach = [0.0, -0.2, 0.0]
components = [100.0, 100.0, 100.0]
[[damper]]
attach = [0.0, 0.2, 0.0]
components = [100.0, 100.0, 100.0]
[[probe]]
name = "front edge"
point = [0.0, 0.3, 0.3]
[environment]
gravity = {gravity}
{balancer}
"#
    )
}

const TWO_BALLS: &str = r#"
[[balancer]]
kind = "ball"
mass = 0.2
radius = 0.25
drag = 0.002
count = 2
ball_diameter = 0.02
"#;

fn run(m: &Machine, speed: f64, t_end: f64) -> BalancedTransient {
    let p = Profile::table(&[(0.0, speed)], Interpolation::Linear).unwrap();
    let te: Vec<f64> = (0..=2000).map(|i| t_end * i as f64 / 2000.0).collect();
    let opts = Options { model: Model::Nonlinear, t_eval: Some(te), rtol: 1e-7, ..Default::default() };
    let t0 = std::time::Instant::now();
    let r = simulate(m, &p, t_end, &opts, None, Cancel::NEVER).unwrap();
    eprintln!("  {speed} rad/s, {t_end} s: {:?} in {:.3} s", r.transient.stats, t0.elapsed().as_secs_f64());
    r
}

/// The largest front-edge displacement |p(a) − p_s(a)| over the last `frac` of the run, m.
fn amplitude(r: &BalancedTransient, frac: f64) -> f64 {
    let a = [0.0, 0.3, 0.3];
    let k = r.transient.t.len();
    let q_s = r.static_pose;
    let ps = tubdrum_core::large_motion::point_position(&tubdrum_core::Vec6::from_row_slice(&q_s), &a.into());
    let mut amp: f64 = 0.0;
    for i in ((k as f64 * (1.0 - frac)) as usize)..k {
        let q = tubdrum_core::Vec6::from_row_slice(&r.transient.pose[6 * i..6 * i + 6]);
        amp = amp.max((tubdrum_core::large_motion::point_position(&q, &a.into()) - ps).norm());
    }
    amp
}

fn wrap(x: f64) -> f64 {
    let t = std::f64::consts::TAU;
    ((x % t) + t) % t
}

/// Above the excited criticals (60 rad/s, 3× the highest) two balls in the unbalance's plane
/// settle where their resultant cancels U: ψ = φ + π ± arccos(U/(2·m_b·R_b)) = 210° ± 66.42°,
/// and the front edge's amplitude drops by more than 10×.
#[test]
fn above_resonance_two_balls_cancel_the_unbalance() {
    let m = Machine::from_toml_str(&toml(TWO_BALLS, 0.0)).unwrap();
    let bare = Machine::from_toml_str(&toml("", 0.0)).unwrap();
    let r = run(&m, 60.0, 40.0);
    let r0 = run(&bare, 60.0, 40.0);
    let n = r.n_particles;
    assert_eq!(n, 2);
    let last = &r.angles[r.angles.len() - n..];
    let alpha = (0.02f64 / (2.0 * 0.1 * 0.25)).acos();
    let phi = 30f64.to_radians();
    let mut want = [wrap(phi + std::f64::consts::PI - alpha), wrap(phi + std::f64::consts::PI + alpha)];
    let mut got = [wrap(last[0]), wrap(last[1])];
    want.sort_by(f64::total_cmp);
    got.sort_by(f64::total_cmp);
    for (g, w) in got.iter().zip(&want) {
        eprintln!("settled {:.3} deg, closed form {:.3} deg", g.to_degrees(), w.to_degrees());
        assert!((g - w).abs() < 0.5f64.to_radians(), "settled at {:.3} deg, closed form {:.3} deg", g.to_degrees(), w.to_degrees());
    }
    let (a, a0) = (amplitude(&r, 0.1), amplitude(&r0, 0.1));
    eprintln!("front-edge amplitude {a:e} m with the balls, {a0:e} m without: ratio {:.1}", a0 / a);
    assert!(a0 / a > 10.0, "amplitude ratio {}", a0 / a);
}

/// Below the first critical (9 rad/s, half of it) the balls gather on the heavy side and make it
/// worse. Where exactly: with ψ̇ = 0 a ball rests where the tub's orbit leaves it no tangential
/// acceleration, i.e. at the direction of the tub's displacement, which lags the combined
/// unbalance U·e^{iφ} + C·e^{iψ} (C = 2·m_b·R_b) by the oscillator's phase
/// λ = atan(2ζr/(1 − r²)): tan λ·(U·cos δ + C) = −U·sin δ, δ = ψ − φ. The x and z directions give
/// λ = 6.78° and 5.38° (k = 2e4 and 2.4e4 N/m, c = 200 N·s/m, 60.2 kg), so δ lies between the two
/// roots (−24.0° … −18.9°); the balls touch (|Σ e^{iψ}| ≈ 2).
#[test]
fn below_resonance_balls_gather_on_the_heavy_side() {
    let m = Machine::from_toml_str(&toml(TWO_BALLS, 0.0)).unwrap();
    let bare = Machine::from_toml_str(&toml("", 0.0)).unwrap();
    let r = run(&m, 9.0, 60.0);
    let r0 = run(&bare, 9.0, 60.0);
    let n = r.n_particles;
    let last = &r.angles[r.angles.len() - n..];
    let (re, im) = (last.iter().map(|p| p.cos()).sum::<f64>(), last.iter().map(|p| p.sin()).sum::<f64>());
    let delta = wrap(im.atan2(re) - 30f64.to_radians() + std::f64::consts::PI) - std::f64::consts::PI;
    let (u, cap) = (0.02, 2.0 * 0.1 * 0.25);
    let root = |k: f64, c: f64| {
        let (mass, w) = (60.2f64, 9.0);
        let wn = (k / mass).sqrt();
        let (rr, zeta) = (w / wn, c / (2.0 * (k * mass).sqrt()));
        let lam = (2.0 * zeta * rr / (1.0 - rr * rr)).atan();
        // bisection on f(δ) = tan λ·(U cos δ + C) + U sin δ over δ ∈ [−π/2, 0]
        let f = |d: f64| lam.tan() * (u * d.cos() + cap) + u * d.sin();
        let (mut a, mut b) = (-std::f64::consts::FRAC_PI_2, 0.0);
        for _ in 0..60 {
            let mid = 0.5 * (a + b);
            if f(mid) > 0.0 {
                b = mid;
            } else {
                a = mid;
            }
        }
        0.5 * (a + b)
    };
    let (dx, dz) = (root(2.0e4, 200.0), root(2.4e4, 200.0));
    eprintln!(
        "resultant at delta = {:.2} deg from the unbalance (closed-form band {:.2} .. {:.2} deg), |sum e^(i psi)| = {:.3}",
        delta.to_degrees(),
        dx.to_degrees(),
        dz.to_degrees(),
        re.hypot(im)
    );
    let (lo, hi) = (dx.min(dz) - 1f64.to_radians(), dx.max(dz) + 1f64.to_radians());
    assert!(delta > lo && delta < hi, "delta {:.2} deg outside {:.2} .. {:.2}", delta.to_degrees(), lo.to_degrees(), hi.to_degrees());
    assert!(re.hypot(im) > 1.99, "the balls must be together: |Σ e^(iψ)| = {}", re.hypot(im));
    let (a, a0) = (amplitude(&r, 0.1), amplitude(&r0, 0.1));
    eprintln!("front-edge amplitude {a:e} m with the balls, {a0:e} m without");
    assert!(a > 1.5 * a0, "worse with the balls: {a} vs {a0}");
}

/// With gravity a ball slower than √(g/R_b) loses its grip near the top and does not circulate:
/// at 0.64·√(g/R_b) with a drag that would carry it round on a bilateral race (c·ω = 2 N·m ≫
/// m_b·g·R_b = 0.25 N·m) its absolute angle θ + ψ stays within a turn while the drum turns 6
/// times; at 1.6·√(g/R_b) it goes round with the drum.
#[test]
fn with_gravity_balls_below_sqrt_g_over_r_do_not_circulate() {
    let one = r#"
[[balancer]]
kind = "ball"
mass = 0.1
radius = 0.25
drag = 0.5
count = 1
ball_diameter = 0.02
"#;
    let m = Machine::from_toml_str(&toml(one, 9.81)).unwrap();
    let crit = (9.81f64 / 0.25).sqrt();
    for (factor, circulates) in [(0.64, false), (1.6, true)] {
        let w = factor * crit;
        let r = run(&m, w, 10.0);
        let k = r.transient.t.len();
        let absolute: Vec<f64> = (0..k).map(|i| r.transient.theta[i] + r.angles[i]).collect();
        let span = absolute.iter().fold(f64::NEG_INFINITY, |a, &b| a.max(b)) - absolute.iter().fold(f64::INFINITY, |a, &b| a.min(b));
        eprintln!("{factor} sqrt(g/R): the ball's absolute angle spans {span:.2} rad, the drum turned {:.1} rad", r.transient.theta[k - 1]);
        if circulates {
            assert!(span > 0.9 * r.transient.theta[k - 1], "at {factor}·√(g/R) the ball must go round (span {span})");
        } else {
            assert!(span < std::f64::consts::TAU, "at {factor}·√(g/R) the ball must not circulate (span {span})");
        }
    }
}

/// Scenario errors name the balancer's field.
#[test]
fn scenario_errors_name_the_field() {
    let bad = |b: &str| Machine::from_toml_str(&toml(b, 0.0)).unwrap_err().to_string();
    let e = bad("[[balancer]]\nkind = \"ball\"\nmass = 0.2\nradius = 0.25\ndrag = 0.0\ncount = 2\n");
    assert!(e.contains("balancer[0].ball_diameter"), "{e}");
    let e = bad("[[balancer]]\nkind = \"balls\"\nmass = 0.2\nradius = 0.25\ndrag = 0.0\n");
    assert!(e.contains("balancer[0].kind"), "{e}");
    let e = bad("[[balancer]]\nkind = \"ball\"\nmass = 0.2\nradius = 0.25\ndrag = 0.0\ncount = 2.5\nball_diameter = 0.02\n");
    assert!(e.contains("balancer[0].count"), "{e}");
    let e = bad("[[balancer]]\nkind = \"ball\"\nmas = 0.2\nradius = 0.25\ndrag = 0.0\n");
    assert!(e.contains("balancer[0]") && e.contains("mass"), "{e}");
    let e = bad("[[balancer]]\nkind = \"liquid\"\nmass = 1.0\nradius = 0.25\ndrag = 0.1\nchambers = 2\nchamber_axial = [0.1]\n");
    assert!(e.contains("balancer[0].chamber_axial"), "{e}");
    let ok = Machine::from_toml_str(&toml("[[balancer]]\nkind = \"liquid\"\nmass = 1.0\nradius = 0.25\ndrag = 0.1\nchamber_axial = [0.1, -0.1]\n", 0.0)).unwrap();
    assert_eq!(ok.balancers().unwrap().rings().len(), 2);
}
