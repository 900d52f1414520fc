//! Replays one input given in hex on the command line and prints the decoded machine:
//! `cargo run --release -p tubdrum-fuzz --example replay -- <target> <hex>`
use tubdrum_fuzz::input::Input;
use tubdrum_fuzz::machine::decode_machine;

fn main() {
    let args: Vec<String> = std::env::args().collect();
    let (Some(name), Some(hex)) = (args.get(1), args.get(2)) else {
        eprintln!("usage: replay <target> <hex>");
        std::process::exit(2);
    };
    let data: Vec<u8> = (0..hex.len() / 2).filter_map(|i| u8::from_str_radix(hex.get(2 * i..2 * i + 2)?, 16).ok()).collect();
    let mut inp = Input::new(&data);
    if let Some(m) = decode_machine(&mut inp) {
        println!("tub mass {} J {}drum m {} Ja {} Jp {} d {}", m.tub_mass, m.tub_inertia, m.drum_mass, m.drum_transverse_inertia, m.drum_polar_inertia, m.drum_center.transpose());
        println!("A = {:e}", m.stiffness_matrix());
        println!("D = {:e}", m.damping_matrix());
        match tubdrum_core::modal::undamped_modes(&m.mass_matrix(), &m.stiffness_matrix()) {
            Ok(u) => println!("undamped modes: {} Hz", u.frequencies_hz.transpose()),
            Err(e) => println!("undamped modes refused: {e}"),
        }
        for (i, e) in m.springs().iter().enumerate() {
            println!("spring[{i}] at {} K {}", e.attach.transpose(), e.tensor);
        }
        for (i, e) in m.dampers().iter().enumerate() {
            println!("damper[{i}] at {} H {}", e.attach.transpose(), e.tensor);
        }
    }
    let Some((_, target)) = tubdrum_fuzz::TARGETS.iter().find(|(n, _)| n == name) else {
        eprintln!("unknown target {name}");
        std::process::exit(2);
    };
    target(&data);
    println!("{name}: no promise broken");
}
