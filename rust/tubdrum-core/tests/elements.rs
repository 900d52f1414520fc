//! Element tensors (docs/theory.md "Element tensors and projections") and core validation errors.

use tubdrum_core::element::{element_tensor, ElementKind, ElementSpec, Projection};
use tubdrum_core::model::{validate_inertia, DrumSpec, TubSpec, UnbalanceSpec};
use tubdrum_core::{ErrorKind, Item, MachineBuilder};

fn angled(k: f64, k_lat: f64, chi: f64, splay: f64, phi: f64, projection: Projection) -> ElementSpec {
    ElementSpec {
        attach: [0.1, -0.02, 0.2],
        axial: Some(k),
        lateral: Some(k_lat),
        angle_deg: Some(chi),
        splay: Some(splay),
        rotation_deg: Some(phi),
        projection,
        ..Default::default()
    }
}

#[test]
fn tensor_projection_is_axial_plus_lateral() {
    let (k, kl) = (6000.0, 1200.0);
    let t = element_tensor(&angled(k, kl, 75.0, -1.0, 4.0, Projection::Tensor), ElementKind::Spring, 0).unwrap();
    let (c, p) = (75f64.to_radians(), 4f64.to_radians());
    let n = [-c.cos() * p.cos(), c.cos() * p.sin(), c.sin()];
    for i in 0..3 {
        for j in 0..3 {
            let e = k * n[i] * n[j] + kl * (if i == j { 1.0 } else { 0.0 } - n[i] * n[j]);
            assert!((t[i][j] - e).abs() < 1e-9, "[{i}][{j}] {} vs {e}", t[i][j]);
        }
    }
    // K·n = k·n and the trace is k + 2·k_lat (a rotation of diag(k_lat, k_lat, k))
    let tr = t[0][0] + t[1][1] + t[2][2];
    assert!((tr - (k + 2.0 * kl)).abs() < 1e-9);
}

#[test]
fn anchor_and_angles_give_the_same_tensor() {
    let (chi, phi) = (70f64.to_radians(), 3f64.to_radians());
    let attach = [0.15, -0.06, -0.25];
    let n = [chi.cos() * phi.cos(), chi.cos() * phi.sin(), chi.sin()];
    let anchor = [attach[0] + 0.4 * n[0], attach[1] + 0.4 * n[1], attach[2] + 0.4 * n[2]];
    let a = ElementSpec { attach, axial: Some(175.0), anchor: Some(anchor), ..Default::default() };
    let b = ElementSpec { attach, ..angled(175.0, 0.0, 70.0, 1.0, 3.0, Projection::Tensor) };
    let (ta, tb) = (element_tensor(&a, ElementKind::Damper, 0).unwrap(), element_tensor(&b, ElementKind::Damper, 0).unwrap());
    for i in 0..3 {
        for j in 0..3 {
            assert!((ta[i][j] - tb[i][j]).abs() < 1e-10);
        }
    }
    // and the paper projection agrees whichever way the direction was given
    let pa = element_tensor(&ElementSpec { projection: Projection::Paper, ..a }, ElementKind::Damper, 0).unwrap();
    let pb = element_tensor(&ElementSpec { lateral: None, projection: Projection::Paper, ..b }, ElementKind::Damper, 0).unwrap();
    for i in 0..3 {
        assert!((pa[i][i] - pb[i][i]).abs() < 1e-10);
    }
}

#[test]
fn paper_projection_is_the_papers_diagonal() {
    let (k, chi, phi) = (6000.0, 75f64.to_radians(), 3f64.to_radians());
    let t = element_tensor(&angled(k, 0.0, 75.0, 1.0, 3.0, Projection::Paper), ElementKind::Spring, 0).unwrap();
    let expect = [k * chi.cos() * phi.cos(), k * chi.cos() * phi.sin().abs(), k * chi.sin() * phi.cos()];
    for i in 0..3 {
        assert!((t[i][i] - expect[i]).abs() < 1e-9);
        for j in 0..3 {
            if i != j {
                assert_eq!(t[i][j], 0.0);
            }
        }
    }
    // The paper's claim C = √(Cx² + Cy² + Cz²) fails for φ ≠ 0 (docs/theory.md): check it does.
    let norm = (expect[0].powi(2) + expect[1].powi(2) + expect[2].powi(2)).sqrt();
    assert!((norm - k).abs() > 1e-3 * k * (1.0 - phi.cos()));
}

#[test]
fn element_errors_name_the_field() {
    let ok = angled(100.0, 0.0, 45.0, 1.0, 0.0, Projection::Tensor);
    let cases: Vec<(ElementSpec, &str, ErrorKind)> = vec![
        (ElementSpec { axial: Some(-1.0), ..ok }, "stiffness", ErrorKind::Negative),
        (ElementSpec { axial: Some(f64::NAN), ..ok }, "stiffness", ErrorKind::NonFinite),
        (ElementSpec { lateral: Some(-1.0), ..ok }, "lateral_stiffness", ErrorKind::Negative),
        (ElementSpec { splay: Some(0.0), ..ok }, "splay", ErrorKind::BadSplay),
        (ElementSpec { anchor: Some([0.0; 3]), ..ok }, "anchor", ErrorKind::AmbiguousDirection),
        (ElementSpec { attach: [f64::INFINITY, 0.0, 0.0], ..ok }, "attach", ErrorKind::NonFinite),
        (
            ElementSpec { angle_deg: None, splay: None, rotation_deg: None, anchor: Some(ok.attach), ..ok },
            "anchor",
            ErrorKind::ZeroLength,
        ),
        (ElementSpec { angle_deg: None, splay: None, rotation_deg: None, ..ok }, "direction", ErrorKind::MissingDirection),
        (ElementSpec { projection: Projection::Paper, lateral: Some(5.0), ..ok }, "lateral_stiffness", ErrorKind::NotAllowedHere),
    ];
    for (spec, field, kind) in cases {
        let e = element_tensor(&spec, ElementKind::Spring, 3).unwrap_err();
        assert_eq!((e.item, e.field, e.kind), (Item::Spring(3), field, kind), "{e}");
        assert!(e.to_string().starts_with(&format!("spring[3].{field}")), "{e}");
    }
}

#[test]
fn inertia_validation() {
    let good = [[1.58, 0.0, 0.0], [0.0, 2.17, 0.0], [0.0, 0.0, 1.58]];
    assert!(validate_inertia(Item::Tub, "inertia", &good).is_ok());
    let tri = [[1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, 2.5]];
    assert_eq!(validate_inertia(Item::Tub, "inertia", &tri).unwrap_err().kind, ErrorKind::TriangleInequality);
    let asym = [[1.0, 0.1, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, 1.0]];
    assert_eq!(validate_inertia(Item::Tub, "inertia", &asym).unwrap_err().kind, ErrorKind::NotSymmetric);
    let indef = [[1.0, 2.0, 0.0], [2.0, 1.0, 0.0], [0.0, 0.0, 1.0]];
    assert_eq!(validate_inertia(Item::Tub, "inertia", &indef).unwrap_err().kind, ErrorKind::NotPositiveDefinite);
}

#[test]
fn builder_validates_bodies_and_capacity() {
    let tub = TubSpec { mass: 10.0, inertia: [[1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, 1.0]] };
    let drum = DrumSpec { mass: 0.0, transverse_inertia: 0.0, polar_inertia: 0.0, axis: [0.0; 2], center: 0.0, radius: Some(0.2) };
    assert!(MachineBuilder::<f64>::new(&TubSpec { mass: 0.0, ..tub }, &drum).is_err());
    assert!(MachineBuilder::<f64>::new(&tub, &DrumSpec { mass: -1.0, ..drum }).is_err());
    assert!(MachineBuilder::<f32>::new(&tub, &drum).is_ok(), "drum mass 0 is allowed");
    let mut b = MachineBuilder::<f64>::new(&tub, &drum).unwrap();
    let e = b.add_unbalance(&UnbalanceSpec { mass: Some(1.0), radius: Some(0.3), ..Default::default() }).unwrap_err();
    assert_eq!((e.field, e.kind), ("radius", ErrorKind::OutOfRange));
    let spring = ElementSpec { attach: [0.0; 3], components: Some([1.0; 3]), ..Default::default() };
    for _ in 0..tubdrum_core::model::MAX_SPRINGS {
        b.add_spring(&spring).unwrap();
    }
    let e = b.add_spring(&spring).unwrap_err();
    assert!(matches!(e.kind, ErrorKind::TooMany(_)), "{e}");
}

/// Found by the `model` fuzz target: an element given by angles and inclined downward (χ < 0)
/// got a negative k_z = k·sin χ·cos φ in the paper projection, so A (and D) were indefinite. The
/// projection takes |sin χ|, as the anchor form already did: an element pointing down its own
/// line is the same element.
#[test]
fn regression_downward_element_has_nonnegative_paper_projection() {
    let up = element_tensor(&angled(6000.0, 0.0, 75.0, 1.0, 3.0, Projection::Paper), ElementKind::Spring, 0).unwrap();
    let down = element_tensor(&angled(6000.0, 0.0, -75.0, 1.0, 3.0, Projection::Paper), ElementKind::Spring, 0).unwrap();
    assert_eq!(up, down);
    assert!(down[2][2] > 0.0);
    // the anchor form of the same downward line agrees
    let (chi, phi) = ((-75f64).to_radians(), 3f64.to_radians());
    let attach = [0.1, -0.02, 0.2];
    let n = [chi.cos() * phi.cos(), chi.cos() * phi.sin(), chi.sin()];
    let anchor = [attach[0] + 0.3 * n[0], attach[1] + 0.3 * n[1], attach[2] + 0.3 * n[2]];
    let a = ElementSpec { attach, axial: Some(6000.0), anchor: Some(anchor), projection: Projection::Paper, ..Default::default() };
    let ta = element_tensor(&a, ElementKind::Spring, 0).unwrap();
    for i in 0..3 {
        assert!((ta[i][i] - down[i][i]).abs() < 1e-9, "[{i}] anchor {} vs angles {}", ta[i][i], down[i][i]);
    }
}
