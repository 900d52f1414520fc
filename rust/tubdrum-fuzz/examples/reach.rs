//! How far random inputs get: the share of inputs that pass each stage of each target (a guide to
//! the decoder's bias, not a test). `cargo run --release -p tubdrum-fuzz --example reach`
use tubdrum_fuzz::input::{Input, Rng};
use tubdrum_fuzz::machine::{decode_machine, decode_profile};

fn main() {
    let n = 20000;
    let mut rng = Rng::new(1);
    let (mut machines, mut profiles, mut texts) = (0, 0, 0);
    for _ in 0..n {
        let len = (rng.next_u64() % 600) as usize;
        let data = rng.bytes(len);
        let mut inp = Input::new(&data);
        if decode_machine(&mut inp).is_some() {
            machines += 1;
            if decode_profile(&mut inp).is_some() {
                profiles += 1;
            }
        }
        let mut inp = Input::new(&data);
        let _ = inp.byte();
        let mut text = tubdrum::REFERENCE_TOML.to_string();
        let pos = (usize::from(inp.byte()) << 8 | usize::from(inp.byte())) % (text.len() + 1);
        let mut p = pos;
        while !text.is_char_boundary(p) { p -= 1; }
        text.insert_str(p, "0");
        if tubdrum::Machine::from_toml_str(&text).is_ok() {
            texts += 1;
        }
    }
    println!("of {n} random inputs: machine accepted {machines}, + profile {profiles}; one-splice reference accepted {texts}");
}
