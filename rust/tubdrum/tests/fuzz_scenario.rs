//! Bounded fuzz smoke of scenario parsing (issue 11): arbitrary text, and the reference file with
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

proptest! {
    #![proptest_config(ProptestConfig::with_cases(512))]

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
