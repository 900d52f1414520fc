//! A core machine and a speed profile from fuzzer bytes, through the same validating builder the
//! scenario loader uses. Values are biased toward plausible washing-machine ranges (see
//! [`Input::number`]) so that many inputs pass validation; the rest probe it.

use crate::input::Input;
use tubdrum_core::element::{ElementSpec, Projection};
use tubdrum_core::model::{DrumSpec, TubSpec, UnbalanceSpec, MAX_DAMPERS, MAX_SPRINGS, MAX_UNBALANCES};
use tubdrum_core::profile::{Interpolation, Profile, MAX_KNOTS};
use tubdrum_core::{Machine, MachineBuilder};

fn element(inp: &mut Input, lo: f64, hi: f64) -> ElementSpec {
    let attach = inp.vec3(-0.5, 0.5);
    let projection = if inp.byte() < 32 { Projection::Paper } else { Projection::Tensor };
    let mut spec = ElementSpec { attach, projection, ..Default::default() };
    // The form of the direction; on a mistake a field of another form is added too.
    match inp.byte() % 4 {
        0 => {
            spec.axial = inp.required(lo, hi);
            spec.lateral = inp.optional(0.0, hi * 0.3);
            spec.anchor = Some(inp.vec3(-1.0, 1.0));
            spec.angle_deg = inp.stray(-90.0, 90.0);
        }
        1 | 2 => {
            spec.axial = inp.required(lo, hi);
            spec.lateral = inp.optional(0.0, hi * 0.3);
            spec.angle_deg = inp.required(-90.0, 90.0);
            spec.splay = if inp.mistake() { Some(inp.number(-2.0, 2.0)) } else { Some(if inp.flag() { 1.0 } else { -1.0 }) };
            spec.rotation_deg = inp.optional(-45.0, 45.0);
            if inp.mistake() {
                spec.components = Some(inp.vec3(lo, hi));
            }
        }
        _ => {
            spec.components = Some(inp.vec3(lo, hi));
            spec.axial = inp.stray(lo, hi);
            spec.lateral = inp.stray(lo, hi);
        }
    }
    spec
}

/// A machine from bytes, or None when the builder refuses it (it must refuse by error, never by
/// panic: the caller's panics are the findings).
pub fn decode_machine(inp: &mut Input) -> Option<Machine<f64>> {
    let mass = inp.number(1.0, 100.0);
    // J₁ symmetric: three diagonal moments and three products of inertia
    let (jxx, jyy, jzz) = (inp.number(0.1, 5.0), inp.number(0.1, 5.0), inp.number(0.1, 5.0));
    let (jxy, jxz, jyz) = (inp.number(-0.3, 0.3), inp.number(-0.3, 0.3), inp.number(-0.3, 0.3));
    let inertia = [[jxx, jxy, jxz], [jxy, jyy, jyz], [jxz, jyz, jzz]];
    let tub = TubSpec { mass, inertia };
    let drum = DrumSpec {
        mass: inp.number(0.0, 40.0),
        transverse_inertia: inp.number(0.0, 1.0),
        polar_inertia: inp.number(0.0, 1.5),
        axis: [inp.number(-0.2, 0.2), inp.number(-0.2, 0.2)],
        center: inp.number(-0.3, 0.3),
        radius: inp.optional(0.3, 0.4),
    };
    let mut b = MachineBuilder::<f64>::new(&tub, &drum).ok()?;
    for _ in 0..inp.count(MAX_UNBALANCES + 1) {
        let u = if inp.flag() {
            UnbalanceSpec {
                amount: inp.required(0.0, 0.2),
                mass: inp.stray(0.0, 1.0),
                axial: inp.optional(-0.3, 0.3),
                phase_deg: inp.number(-180.0, 180.0),
                ..Default::default()
            }
        } else {
            UnbalanceSpec {
                mass: inp.required(0.0, 1.0),
                radius: inp.required(0.0, 0.1),
                amount: inp.stray(0.0, 0.2),
                axial: inp.optional(-0.3, 0.3),
                phase_deg: inp.number(-180.0, 180.0),
            }
        };
        b.add_unbalance(&u).ok()?;
    }
    for _ in 0..1 + inp.count(MAX_SPRINGS) {
        let s = element(inp, 0.0, 2e4);
        b.add_spring(&s).ok()?;
    }
    for _ in 0..inp.count(MAX_DAMPERS + 1) {
        let s = element(inp, 0.0, 500.0);
        b.add_damper(&s).ok()?;
    }
    for _ in 0..inp.count(3) {
        b.add_probe(inp.vec3(-0.5, 0.5)).ok()?;
    }
    b.build().ok()
}

/// A speed profile from bytes: constant, ramp, smooth ramp, or a table of up to MAX_KNOTS + 1
/// knots (one too many is a case too).
pub fn decode_profile(inp: &mut Input) -> Option<Profile<f64>> {
    let r = match inp.byte() % 4 {
        0 => Profile::constant(inp.number(0.0, 150.0)),
        1 => Profile::ramp(inp.number(0.01, 2.0), inp.number(0.0, 150.0), inp.number(0.0, 150.0)),
        2 => Profile::smooth_ramp(inp.number(0.01, 2.0), inp.number(0.0, 150.0), inp.number(0.0, 150.0)),
        _ => {
            let n = inp.count(MAX_KNOTS + 1);
            let mut t = 0.0;
            let mut points = Vec::with_capacity(n);
            for _ in 0..n {
                points.push((t, inp.number(0.0, 150.0)));
                t += inp.number(-0.01, 0.2);
            }
            let interp = if inp.flag() { Interpolation::Linear } else { Interpolation::Smooth };
            Profile::table(&points, interp)
        }
    };
    r.ok()
}
