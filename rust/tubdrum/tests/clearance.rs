//! The radial clearance's largest orbit radius (tubdrum::clearance::largest_radius) against a
//! brute-force phase grid, and its closed forms: a circle about the origin, a centred ellipse.

use tubdrum::clearance::largest_radius;

/// max over 200 001 phases of |s + a cos θ − b sin θ|.
fn brute(s: [f64; 2], a: [f64; 2], b: [f64; 2]) -> f64 {
    (0..200_001)
        .map(|i| {
            let th = 2.0 * std::f64::consts::PI * i as f64 / 200_000.0;
            let (sn, cs) = th.sin_cos();
            (s[0] + a[0] * cs - b[0] * sn).hypot(s[1] + a[1] * cs - b[1] * sn)
        })
        .fold(0.0, f64::max)
}

#[test]
fn largest_radius_is_the_orbits_farthest_point() {
    // a small deterministic generator (no dependency): offsets up to 2, amplitudes up to 1
    let mut x: u64 = 0x9E37_79B9_7F4A_7C15;
    let mut next = || {
        x ^= x << 13;
        x ^= x >> 7;
        x ^= x << 17;
        (x >> 11) as f64 / (1u64 << 53) as f64 * 2.0 - 1.0
    };
    for _ in 0..100 {
        let s = [2.0 * next(), 2.0 * next()];
        let a = [next(), next()];
        let b = [next(), next()];
        let r = largest_radius(s, a, b);
        let g = brute(s, a, b);
        // the grid is below the maximum by at most R·(Δθ)²/8 ≈ 1.5e-10 here; the refined value never
        // is
        assert!(r >= g - 1e-15 && r - g < 1e-9, "{s:?} {a:?} {b:?}: {r} against {g}");
    }
    // closed forms: a circle of radius 3 mm about the origin (forward whirl), a centred ellipse
    // with semi-axes 2 and 1 (its farthest point: the major semi-axis), and that ellipse offset
    // along its major axis by 0.5 (2.5)
    assert!((largest_radius([0.0, 0.0], [3e-3, 0.0], [0.0, -3e-3]) - 3e-3).abs() < 1e-18);
    assert!((largest_radius([0.0, 0.0], [2.0, 0.0], [0.0, 1.0]) - 2.0).abs() < 1e-15);
    assert!((largest_radius([0.5, 0.0], [2.0, 0.0], [0.0, 1.0]) - 2.5).abs() < 1e-15);
}
