//! The balancer's coupled equations (tubdrum_core::balancer) against the large-motion model,
//! energy conservation and the closed forms of a rigidly supported drum.

use tubdrum_core::balancer::{acceleration, kinetic_energy, potential_energy, BalancerSpec, Balancers, MAX_PARTICLES};
use tubdrum_core::element::ElementSpec;
use tubdrum_core::large_motion::{self, Drive};
use tubdrum_core::model::{DrumSpec, TubSpec, UnbalanceSpec};
use tubdrum_core::{Machine, MachineBuilder, Vec6};

/// A small test machine: isotropic bellows at (0, ±0.2, 0), two vertical ones at (±0.25, 0, 0)
/// (twist about Y), optional isotropic dampers; the drum's axis through O.
fn machine(k: f64, h: f64, unbalance: f64, gravity: f64) -> Machine<f64> {
    let tub = TubSpec { mass: 50.0, inertia: [[2.0, 0.0, 0.0], [0.0, 2.5, 0.0], [0.0, 0.0, 2.0]] };
    let drum = DrumSpec { mass: 10.0, transverse_inertia: 0.2, polar_inertia: 0.3, axis: [0.0, 0.0], center: 0.0, radius: Some(0.3) };
    let mut b = MachineBuilder::<f64>::new(&tub, &drum).unwrap();
    if unbalance > 0.0 {
        b.add_unbalance(&UnbalanceSpec { amount: Some(unbalance), phase_deg: 30.0, ..Default::default() }).unwrap();
    }
    for y in [-0.2, 0.2] {
        b.add_spring(&ElementSpec { attach: [0.0, y, 0.0], components: Some([k, k, k]), ..Default::default() }).unwrap();
        if h > 0.0 {
            b.add_damper(&ElementSpec { attach: [0.0, y, 0.0], components: Some([h, h, h]), ..Default::default() }).unwrap();
        }
    }
    for x in [-0.25, 0.25] {
        b.add_spring(&ElementSpec { attach: [x, 0.0, 0.0], components: Some([0.0, 0.0, 0.2 * k]), ..Default::default() }).unwrap();
    }
    b.set_gravity(gravity).unwrap();
    b.build().unwrap()
}

fn balls(n: usize, mass: f64, drag: f64) -> Balancers<f64> {
    let mut b = Balancers::new();
    b.add(&BalancerSpec::balls(mass, 0.25, drag, n, 0.02), 0.0).unwrap();
    b
}

/// z = [q (6), q̇ (6), ψ (n), ψ̇ (n)]; constant drum speed ω from θ(0) = 0.
fn deriv(m: &Machine<f64>, b: &Balancers<f64>, t: f64, omega: f64, z: &[f64]) -> Vec<f64> {
    let n = b.n_particles();
    let q = Vec6::from_column_slice(&z[0..6]);
    let v = Vec6::from_column_slice(&z[6..12]);
    let drive = Drive { theta: omega * t, omega, omegadot: 0.0 };
    let mut pdd = [0.0; MAX_PARTICLES];
    let a = acceleration(m, b, &q, &v, &z[12..12 + n], &z[12 + n..12 + 2 * n], &drive, &mut pdd).unwrap();
    let mut out = Vec::with_capacity(z.len());
    out.extend_from_slice(&z[6..12]);
    out.extend_from_slice(a.as_slice());
    out.extend_from_slice(&z[12 + n..12 + 2 * n]);
    out.extend_from_slice(&pdd[..n]);
    out
}

fn rk4(m: &Machine<f64>, b: &Balancers<f64>, omega: f64, z: &mut Vec<f64>, t: &mut f64, h: f64) {
    let add = |z: &[f64], k: &[f64], s: f64| z.iter().zip(k).map(|(a, b)| a + s * b).collect::<Vec<_>>();
    let k1 = deriv(m, b, *t, omega, z);
    let k2 = deriv(m, b, *t + h / 2.0, omega, &add(z, &k1, h / 2.0));
    let k3 = deriv(m, b, *t + h / 2.0, omega, &add(z, &k2, h / 2.0));
    let k4 = deriv(m, b, *t + h, omega, &add(z, &k3, h));
    for i in 0..z.len() {
        z[i] += h / 6.0 * (k1[i] + 2.0 * k2[i] + 2.0 * k3[i] + k4[i]);
    }
    *t += h;
}

fn lcg(seed: &mut u64) -> f64 {
    *seed = seed.wrapping_mul(6364136223846793005).wrapping_add(1442695040888963407);
    ((*seed >> 11) as f64 / (1u64 << 53) as f64) * 2.0 - 1.0
}

/// With no device the coupled equations are the large-motion model's, to round-off.
#[test]
fn without_devices_equals_large_motion() {
    let mut seed = 7u64;
    for g in [0.0, 9.81] {
        let m = machine(2.0e4, 150.0, 0.02, g);
        let b = Balancers::<f64>::new();
        for _ in 0..20 {
            let q = Vec6::from_fn(|i, _| if i < 3 { 0.01 } else { 0.05 } * lcg(&mut seed));
            let v = Vec6::from_fn(|_, _| 0.3 * lcg(&mut seed));
            let drive = Drive { theta: 3.0 * lcg(&mut seed), omega: 100.0 * lcg(&mut seed).abs(), omegadot: 20.0 * lcg(&mut seed) };
            let a0 = large_motion::acceleration(&m, &q, &v, &drive).unwrap();
            let a1 = acceleration(&m, &b, &q, &v, &[], &[], &drive, &mut []).unwrap();
            assert!((a0 - a1).amax() <= 1e-10 * a0.amax().max(1.0), "{a0} vs {a1}");
        }
    }
}

/// A drum at rest (ω = 0) without dampers or drag is a conservative system: tub, drum, a static
/// unbalance and two balls rolling freely in the race under gravity keep their total energy
/// (RK4, h = 1e-4 s, error O(h⁴)); a wrong term in the coupled mass matrix or in the balls'
/// inertial forces breaks it at the 1e-3 level.
#[test]
fn energy_is_conserved_with_the_drum_at_rest() {
    for g in [0.0, 9.81] {
        let m = machine(2.0e4, 0.0, 0.02, g);
        // two one-ball races in different planes (no contact: a collision's damping would dissipate)
        let mut b = Balancers::new();
        b.add(&BalancerSpec::balls(0.6, 0.25, 0.0, 1, 0.02), 0.0).unwrap();
        b.add(&BalancerSpec { axial: Some(0.12), ..BalancerSpec::balls(0.4, 0.2, 0.0, 1, 0.02) }, 0.0).unwrap();
        let q_s = m.equilibrium.map(|e| e.pose).unwrap_or_else(Vec6::zeros);
        let mut z = vec![0.0; 16];
        z[..6].copy_from_slice(q_s.as_slice());
        z[6..12].copy_from_slice(&[0.05, -0.02, 0.04, 0.2, -0.1, 0.15]);
        z[12] = 0.3;
        z[13] = 2.5; // 126° apart: no contact
        z[14] = 4.0;
        z[15] = 3.0;
        let energy = |z: &[f64]| {
            let q = Vec6::from_column_slice(&z[0..6]);
            let v = Vec6::from_column_slice(&z[6..12]);
            let d = Drive { theta: 0.0, omega: 0.0, omegadot: 0.0 };
            large_motion::kinetic_energy(&m, &q, &v, &d)
                + large_motion::potential_energy(&m, &q, 0.0)
                + kinetic_energy(&m, &b, &q, &v, &z[12..14], &z[14..16], &d)
                + potential_energy(&m, &b, &q, &z[12..14], 0.0)
        };
        let e0 = energy(&z);
        let (mut t, mut drift) = (0.0, 0.0f64);
        for _ in 0..5000 {
            rk4(&m, &b, 0.0, &mut z, &mut t, 1e-4);
            drift = drift.max((energy(&z) - e0).abs());
        }
        // the balls must really have moved relative to the drum and exchanged energy with the tub
        assert!((z[12] - 0.3).abs() > 0.5, "ball 0 barely moved: {}", z[12]);
        let ke_balls = kinetic_energy(&m, &b, &Vec6::from_column_slice(&z[0..6]), &Vec6::from_column_slice(&z[6..12]), &z[12..14], &z[14..16], &Drive { theta: 0.0, omega: 0.0, omegadot: 0.0 });
        assert!(ke_balls > 0.0);
        assert!(drift < 1e-8 * e0.abs().max(1.0), "g = {g}: energy drift {drift:e} of {e0}");
    }
}

/// On a rigidly supported drum (springs of 1e11 N/m) at constant speed without gravity, balls put
/// anywhere stay there, and balls started at a relative rate ψ̇₀ come to the drum's speed by the
/// drag alone: ψ̇(t) = ψ̇₀·exp(−t/τ), τ = m_b·R²/drag, ψ(t) = ψ₀ + ψ̇₀·τ·(1 − exp(−t/τ)).
#[test]
fn rigid_drum_balls_stay_put_and_drag_brings_them_to_speed() {
    // 1e11 N/m with ζ ≈ 0.5: released at rest under the balls' own 1× force m_b·R·ω² = 800 N the tub
    // rings at ω_n = 5.8e4 rad/s with x ≈ F/k = 8e-9 m and ω_n²·x ≈ 27 m/s², which moves a ball by
    // ≈ 1e-6 rad before it dies out; and the two balls interact through the tub's 1× motion (equal and
    // opposite rate errors of 1.4e-5·ψ̇₀, 1e-5 rad after 0.5 s; both scale as 1/k: ×10 at 1e10 N/m,
    // measured): the tolerances below
    // acceleration ω²·x moves a ball's rate by ω·x/R ≈ 3e-6 rad/s: the tolerances below
    let m = machine(1.0e11, 1.7e6, 0.0, 0.0);
    let (mb, r, drag) = (0.5, 0.25, 0.02);
    let b = balls(2, 2.0 * mb, drag);
    let tau = mb * r * r / drag;
    let omega = 80.0;
    // put: no relative rate
    let mut z = vec![0.0; 16];
    z[12] = 0.4;
    z[13] = 2.9;
    let mut t = 0.0;
    for _ in 0..20000 {
        rk4(&m, &b, omega, &mut z, &mut t, 1e-5);
    }
    assert!((z[12] - 0.4).abs() < 1e-5 && (z[13] - 2.9).abs() < 1e-5, "balls moved: {:?}", &z[12..14]);
    // started: ψ̇₀ = 5 and 3 rad/s (they do not meet in 0.5 s: gap 2.5 rad, relative travel
    // 2·τ·(1 − exp(−0.5/τ)) = 0.86 rad)
    let mut z = vec![0.0; 16];
    z[12] = 0.4;
    z[13] = 2.9;
    z[14] = 5.0;
    z[15] = 3.0;
    let mut t = 0.0;
    for _ in 0..50000 {
        rk4(&m, &b, omega, &mut z, &mut t, 1e-5);
    }
    let decay = (-t / tau).exp();
    for (j, (p0, v0)) in [(0.4, 5.0), (2.9, 3.0)].into_iter().enumerate() {
        let v = v0 * decay;
        let p = p0 + v0 * tau * (1.0 - decay);
        assert!((z[14 + j] - v).abs() < 1e-4 * v0.abs(), "ball {j}: rate {} vs closed form {v}", z[14 + j]);
        assert!((z[12 + j] - p).abs() < 5e-5, "ball {j}: angle {} vs closed form {p}", z[12 + j]);
    }
    assert!(decay < 0.9 && decay > 0.1, "the run must see the decay (exp(−t/τ) = {decay})");
}

/// Balls pushed against each other do not pass through: the gap closes by less than the
/// penalty's undamped impact depth v_rel/(Ω_c·√2) (reduced inertia m_b·R²/2 on k_c = m_b·R²·Ω_c²),
/// the front ball leaves faster, and the contact, internal to the pair, keeps ψ̇₀ + ψ̇₁.
#[test]
fn balls_do_not_pass_through_each_other() {
    let m = machine(1.0e11, 1.7e6, 0.0, 0.0);
    let b = balls(2, 1.0, 0.0);
    let gap = b.rings()[0].gap;
    let mut z = vec![0.0; 16];
    z[12] = 0.0;
    z[13] = 0.3;
    z[14] = 2.0;
    let mut t = 0.0;
    let mut worst = f64::INFINITY;
    for _ in 0..30000 {
        rk4(&m, &b, 50.0, &mut z, &mut t, 1e-5);
        worst = worst.min(z[13] - z[12] - gap);
    }
    assert!(worst < 0.0, "they must have touched");
    let depth = 2.0 / (2.0 * std::f64::consts::PI * tubdrum_core::balancer::CONTACT_HZ * 2f64.sqrt());
    assert!(worst > -depth, "penetration {worst} rad (bound {depth})");
    assert!(z[15] > z[14], "after the collision the front ball is faster: {} vs {}", z[15], z[14]);
    assert!((z[14] + z[15] - 2.0).abs() < 1e-5, "the contact conserves the relative momentum: {}", z[14] + z[15]);
}

/// Validation names the field.
#[test]
fn validation_names_the_field() {
    let mut b = Balancers::<f64>::new();
    let e = b.add(&BalancerSpec::balls(-1.0, 0.25, 0.01, 2, 0.02), 0.0).unwrap_err();
    assert_eq!(e.to_string(), "balancer[0].mass: must be > 0 (got -1.0)");
    let e = b.add(&BalancerSpec::balls(1.0, 0.25, 0.01, 9, 0.02), 0.0).unwrap_err();
    assert!(e.to_string().starts_with("balancer[0].count"), "{e}");
    // 40 balls of 5 cm do not fit on a 0.25 m race (2π·0.25 = 1.57 m): use the most the core holds
    let e = b.add(&BalancerSpec::balls(1.0, 0.05, 0.01, 8, 0.045), 0.0).unwrap_err();
    assert!(e.to_string().starts_with("balancer[0].ball_diameter"), "{e}");
    let e = b.add(&BalancerSpec { fill: Some(1.5), ..BalancerSpec::liquid(1.0, 0.25, 0.1) }, 0.0).unwrap_err();
    assert!(e.to_string().starts_with("balancer[0].fill"), "{e}");
    let e = b.add(&BalancerSpec { fill: Some(0.5), ..BalancerSpec::balls(1.0, 0.25, 0.01, 2, 0.02) }, 0.0).unwrap_err();
    assert!(e.to_string().starts_with("balancer[0].fill"), "{e}");
    b.add(&BalancerSpec::balls(1.0, 0.25, 0.01, 2, 0.02), 0.0).unwrap();
    b.add(&BalancerSpec { chambers: Some(2), ..BalancerSpec::liquid(1.0, 0.25, 0.1) }, 0.0).unwrap();
    assert_eq!(b.n_particles(), 2 + 16);
    assert_eq!(b.rings().len(), 3);
    let e = b.add(&BalancerSpec::balls(1.0, 0.25, 0.01, 2, 0.02), 0.0).unwrap_err();
    assert!(e.to_string().starts_with("balancer[2].kind"), "{e}");
}
