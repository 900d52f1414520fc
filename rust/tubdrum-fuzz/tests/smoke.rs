//! Bounded fuzz smoke on the stable toolchain: every target over the checked-in corpus
//! (`corpus/<target>/`, the regression inputs) and over seeded random inputs. A panic is reported
//! with the target, the seed and the input's bytes in hex, so it can be replayed and added to the
//! corpus. `TUBDRUM_FUZZ_CASES` sets the random cases per target (default 20 000: about a second).

use std::panic;
use std::path::PathBuf;
use tubdrum_fuzz::input::Rng;
use tubdrum_fuzz::TARGETS;

fn cases() -> u64 {
    std::env::var("TUBDRUM_FUZZ_CASES").ok().and_then(|v| v.parse().ok()).unwrap_or(20000)
}

fn hex(data: &[u8]) -> String {
    data.iter().map(|b| format!("{b:02x}")).collect()
}

fn run(name: &str, target: fn(&[u8]), data: &[u8], origin: &str) -> Result<(), String> {
    panic::catch_unwind(|| target(data)).map_err(|e| {
        let msg = e.downcast_ref::<String>().cloned().or_else(|| e.downcast_ref::<&str>().map(|s| s.to_string()));
        format!("{name} ({origin}): {}\n  input: {}", msg.unwrap_or_default(), hex(data))
    })
}

#[test]
fn corpus_replays_clean() {
    let root = PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("corpus");
    let mut failures = Vec::new();
    let mut n = 0;
    for (name, target) in TARGETS {
        let Ok(dir) = std::fs::read_dir(root.join(name)) else { continue };
        for entry in dir.flatten() {
            let data = std::fs::read(entry.path()).unwrap();
            n += 1;
            if let Err(e) = run(name, target, &data, &entry.path().display().to_string()) {
                failures.push(e);
            }
        }
    }
    assert!(n > 0, "no corpus found under {}", root.display());
    assert!(failures.is_empty(), "{} of {n} corpus inputs failed:\n{}", failures.len(), failures.join("\n"));
}

#[test]
fn random_inputs_never_break_a_promise() {
    let cases = cases();
    let mut failures = Vec::new();
    for (t, (name, target)) in TARGETS.iter().enumerate() {
        let mut rng = Rng::new(0x7D_u64 << 32 | t as u64);
        for case in 0..cases {
            let len = (rng.next_u64() % 600) as usize;
            let data = rng.bytes(len);
            if let Err(e) = run(name, *target, &data, &format!("case {case}")) {
                failures.push(e);
                if failures.len() > 20 {
                    break;
                }
            }
        }
    }
    assert!(failures.is_empty(), "{} failures:\n{}", failures.len(), failures.join("\n"));
}
