//! Bounded fuzz smoke of scenario parsing: arbitrary text, and the reference file with
//! random splices, never panic; every accepted machine assembles to finite matrices.

use proptest::prelude::*;
use tubdrum::{Machine, REFERENCE_TOML};

fn check(text: &str) {
    if let Ok(m) = Machine::from_toml_str(text) {
        let mat = m.matrices(10.0, 1.0).unwrap();
        assert!(mat.mass.iter().chain(mat.stiffness.iter()).chain(mat.damping.iter()).all(|v| v.is_finite()));
        let _ = m.undamped_modes();
        let _ = tubdrum_core::harmonic::HarmonicSystem::new(&m.model).response(50.0);
    }
}

/// Cases per property: 512 in `make test` (a bounded smoke), `TUBDRUM_FUZZ_CASES` for campaigns
/// (`make fuzz`).
fn cases() -> u32 {
    std::env::var("TUBDRUM_FUZZ_CASES").ok().and_then(|v| v.parse().ok()).unwrap_or(512)
}

proptest! {
    #![proptest_config(ProptestConfig { cases: cases(), failure_persistence: None, ..ProptestConfig::default() })]

    #[test]
    fn arbitrary_text_never_panics(s in ".{0,400}") {
        check(&s);
    }

    #[test]
    fn spliced_reference_never_panics(pos in 0usize..REFERENCE_TOML.len(), cut in 0usize..30,
                                      insert in prop::sample::select(vec!["nan", "inf", "-1e308", "1e-320", "[", "]",
                                                                          "\"x\"", "0", "-0.0", "[[spring]]", "=", "\n", "1e400"])) {
        let mut start = pos;
        while !REFERENCE_TOML.is_char_boundary(start) { start -= 1; }
        let mut end = (start + cut).min(REFERENCE_TOML.len());
        while !REFERENCE_TOML.is_char_boundary(end) { end -= 1; }
        let text = format!("{}{}{}", &REFERENCE_TOML[..start], insert, &REFERENCE_TOML[end..]);
        check(&text);
    }
}

/// Found by the campaign (`pos = 1154, cut = 4, insert = "-1e308"`): a finite but huge coordinate
/// passed validation and the assembled Σ k·r² overflowed to ±inf. Lengths are now bounded.
#[test]
fn regression_huge_coordinate_overflowed_the_matrices() {
    let text = REFERENCE_TOML.replacen("attach = [-0.20,", "attach = [-1e308,", 1);
    assert_ne!(text, REFERENCE_TOML);
    let e = Machine::from_toml_str(&text).unwrap_err().to_string();
    assert!(e.starts_with("spring[0].attach: is too large"), "{e}");
    let text = REFERENCE_TOML.replacen("stiffness = 6000.0", "stiffness = 1e300", 1);
    let e = Machine::from_toml_str(&text).unwrap_err().to_string();
    assert!(e.starts_with("spring[0].stiffness: is too large"), "{e}");
}
