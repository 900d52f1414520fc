//! Firmware example: a `#![no_std]` static library with no allocator and `panic = "abort"` that
//! links `tubdrum-core` and exposes a C ABI a controller's main loop could call.
//!
//! `tubdrum_fw_reference_response` builds the reference machine in `f32` (the usual FPU of a
//! Cortex-M4F), assembles it and returns the steady-state 0-peak displacement (m) of the front
//! edge of the tub at a drum speed, or a negative error code.
#![no_std]

use core::panic::PanicInfo;
use tubdrum_core::assembly::point_transfer;
use tubdrum_core::element::{ElementSpec, Projection};
use tubdrum_core::harmonic::HarmonicSystem;
use tubdrum_core::model::{DrumSpec, TubSpec, UnbalanceSpec};
use tubdrum_core::{Machine, MachineBuilder, Vec3};

#[panic_handler]
fn panic(_: &PanicInfo) -> ! {
    loop {}
}

fn spring(x: f64, y: f64, z: f64, k: f64, k_lat: f64, angle: f64, splay: f64) -> ElementSpec {
    ElementSpec {
        attach: [x, y, z],
        axial: Some(k),
        lateral: Some(k_lat),
        angle_deg: Some(angle),
        splay: Some(splay),
        rotation_deg: Some(0.0),
        projection: Projection::Tensor,
        ..ElementSpec::default()
    }
}

fn components(x: f64, y: f64, z: f64, c: [f64; 3]) -> ElementSpec {
    ElementSpec { attach: [x, y, z], components: Some(c), ..ElementSpec::default() }
}

/// The reference machine of `machines/reference.toml`, built without heap.
fn reference(unbalance: f64) -> Result<Machine<f32>, tubdrum_core::ModelError> {
    let tub = TubSpec { mass: 48.2, inertia: [[1.58, 0.0, 0.0], [0.0, 2.17, 0.0], [0.0, 0.0, 1.58]] };
    let drum = DrumSpec {
        mass: 12.5,
        transverse_inertia: 0.25,
        polar_inertia: 0.40,
        axis: [0.0, 0.0],
        center: 0.0,
        radius: Some(0.185),
    };
    let mut b = MachineBuilder::<f32>::new(&tub, &drum)?;
    b.add_unbalance(&UnbalanceSpec { amount: Some(unbalance), ..UnbalanceSpec::default() })?;
    b.add_spring(&spring(-0.20, -0.025882, 0.22, 6000.0, 1200.0, 75.0, -1.0))?;
    b.add_spring(&spring(0.20, -0.025882, 0.22, 6000.0, 1200.0, 75.0, 1.0))?;
    b.add_spring(&components(0.0, 0.20, 0.05, [401.924, 3000.0, 1500.0]))?;
    b.add_damper(&spring(-0.15, -0.060810, -0.25, 175.0, 0.0, 70.0, 1.0))?;
    b.add_damper(&spring(0.15, -0.060810, -0.25, 175.0, 0.0, 70.0, -1.0))?;
    b.add_damper(&components(0.0, 0.20, 0.05, [36.397, 150.0, 100.0]))?;
    Ok(b.build())
}

/// Steady-state 0-peak displacement magnitude (m) of the front edge top (0, 0.175, 0.30) m at
/// drum speed `omega` (rad/s) for an unbalance `unbalance` (kg·m). Negative on error.
#[no_mangle]
pub extern "C" fn tubdrum_fw_reference_response(omega: f32, unbalance: f32) -> f32 {
    let machine = match reference(unbalance as f64) {
        Ok(m) => m,
        Err(_) => return -1.0,
    };
    let sys = HarmonicSystem::new(&machine);
    let x = match sys.response(omega) {
        Ok(x) => x,
        Err(_) => return -2.0,
    };
    let t = point_transfer(&Vec3::new(0.0f32, 0.175, 0.30));
    let mut sum = 0.0f32;
    for r in 0..3 {
        let mut re = 0.0f32;
        let mut im = 0.0f32;
        for k in 0..6 {
            re += t[(r, k)] * x[k].re;
            im += t[(r, k)] * x[k].im;
        }
        sum += re * re + im * im;
    }
    sqrt(sum)
}

/// √x through the core's `Real` (libm under no_std).
fn sqrt<T: tubdrum_core::Real>(x: T) -> T {
    x.sqrt()
}
