//! The paper's layout rules as values: each rule's measured value, its limit, the verdict, and
//! the matrix or forcing terms its miss produces (what the explanation quotes). The geometry they
//! measure is [`super::geometry`]; the Python API only formats these.
//!
//! | id | requirement | value |
//! |---|---|---|
//! | 1 | the tub's centre of mass O lies on the spin axis | √(x_D² + z_D²), m |
//! | 2 | the spin axis Y is a principal axis of the tub's inertia J₁ | angle to the nearest axis, deg |
//! | 3 | the balanced drum's centre of mass is at O | \|y_D\|, m |
//! | 4a | the centre of stiffness is at O | l_c = \|c_A\|, m (∞ without a centre) |
//! | 4b | the principal stiffness axes ∥ the principal inertia axes | largest angle, deg |
//! | 5a | the centre of damping is at O | \|c_D\|, m (∞ without a centre; n/a without dampers) |
//! | 5b | the principal damping axes ∥ the principal inertia axes | largest angle, deg (n/a without dampers) |

use super::Geometry;
use crate::error::{Error, Result};
use crate::machine::Machine;

/// The rules' limits (distances in m, angles in degrees), each finite and ≥ 0.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Limits {
    /// Rule 1, m.
    pub axis_offset_m: f64,
    /// Rule 2, degrees.
    pub principal_axis_deg: f64,
    /// Rule 3, m.
    pub drum_offset_m: f64,
    /// Rule 4a, m.
    pub stiffness_center_m: f64,
    /// Rule 4b, degrees.
    pub stiffness_axes_deg: f64,
    /// Rule 5a, m.
    pub damping_center_m: f64,
    /// Rule 5b, degrees.
    pub damping_axes_deg: f64,
}

/// The limit names, in rule order.
pub const LIMIT_NAMES: [&str; 7] = [
    "axis_offset_m",
    "principal_axis_deg",
    "drum_offset_m",
    "stiffness_center_m",
    "stiffness_axes_deg",
    "damping_center_m",
    "damping_axes_deg",
];

impl Default for Limits {
    /// Engineering defaults (the paper gives none): a few millimetres for what the factory
    /// controls (axis, drum), 10 mm for the suspension's centre (about 5 % of the spring base of a
    /// 60 cm front loader), 2° for axes; looser for damping, whose mismatch the paper found
    /// insignificant.
    fn default() -> Self {
        Limits {
            axis_offset_m: 0.005,
            principal_axis_deg: 2.0,
            drum_offset_m: 0.010,
            stiffness_center_m: 0.010,
            stiffness_axes_deg: 2.0,
            damping_center_m: 0.020,
            damping_axes_deg: 5.0,
        }
    }
}

impl Limits {
    /// The defaults with `given` (name, value) pairs replacing them; an unknown name (with the
    /// nearest known one suggested) or a value that is not finite and ≥ 0 is an error naming it.
    pub fn with(given: &[(String, f64)]) -> Result<Self> {
        let mut l = Limits::default();
        for (k, v) in given {
            if !(v.is_finite() && *v >= 0.0) {
                return Err(Error::argument(k.as_str(), format!("a limit must be a finite number >= 0 (got {v:?})")));
            }
            let slot = match k.as_str() {
                "axis_offset_m" => &mut l.axis_offset_m,
                "principal_axis_deg" => &mut l.principal_axis_deg,
                "drum_offset_m" => &mut l.drum_offset_m,
                "stiffness_center_m" => &mut l.stiffness_center_m,
                "stiffness_axes_deg" => &mut l.stiffness_axes_deg,
                "damping_center_m" => &mut l.damping_center_m,
                "damping_axes_deg" => &mut l.damping_axes_deg,
                other => {
                    let near = LIMIT_NAMES.iter().min_by_key(|n| strsim_distance(other, n)).copied().unwrap_or("");
                    let hint = if strsim_distance(other, near) <= 3 { format!(" (did you mean {near:?}?)") } else { String::new() };
                    return Err(Error::argument(other, format!("unknown limit{hint}. Known limits: {}.", LIMIT_NAMES.join(", "))));
                }
            };
            *slot = *v;
        }
        Ok(l)
    }
}

/// Levenshtein distance (for the suggestion of a misspelt limit name).
fn strsim_distance(a: &str, b: &str) -> usize {
    let b: Vec<char> = b.chars().collect();
    let mut prev: Vec<usize> = (0..=b.len()).collect();
    for (i, ca) in a.chars().enumerate() {
        let mut cur = vec![i + 1; b.len() + 1];
        for (j, cb) in b.iter().enumerate() {
            let sub = prev.get(j).copied().unwrap_or(0) + usize::from(ca != *cb);
            let del = prev.get(j + 1).copied().unwrap_or(0) + 1;
            let ins = cur.get(j).copied().unwrap_or(0) + 1;
            if let Some(c) = cur.get_mut(j + 1) {
                *c = sub.min(del).min(ins);
            }
        }
        prev = cur;
    }
    prev.last().copied().unwrap_or(0)
}

/// A matrix or forcing term that a rule's miss produces.
#[derive(Clone, Debug, PartialEq)]
pub struct Term {
    /// e.g. `a15` or `M_βx = m₂·z_D`.
    pub symbol: String,
    /// SI value.
    pub value: f64,
    /// Unit of `value`.
    pub unit: &'static str,
    /// What it couples, e.g. `x with β`.
    pub couples: String,
}

/// One rule checked on a machine.
#[derive(Clone, Debug, PartialEq)]
pub struct RuleCheck {
    /// "1", "2", "3", "4a", "4b", "5a", "5b".
    pub id: &'static str,
    /// What the rule requires.
    pub name: &'static str,
    /// Unit of `value` and `limit`: "m" or "deg".
    pub unit: &'static str,
    /// The limit's name (see [`LIMIT_NAMES`]).
    pub limit_name: &'static str,
    /// The measured value (∞ where the quantity is undefined, e.g. no centre; NaN where the rule
    /// does not apply).
    pub value: f64,
    /// The limit.
    pub limit: f64,
    /// False when the rule does not apply (the damping rules of a machine without dampers).
    pub applies: bool,
    /// value ≤ limit (true where the rule does not apply).
    pub passed: bool,
    /// The terms the miss produces, significant ones only.
    pub terms: Vec<Term>,
}

const Q: [&str; 6] = ["x", "y", "z", "α", "β", "γ"];
/// Static moments of the stiffness/damping (translation with rotation) and the translational
/// products, (row, column) 0-based.
const STATIC_MOMENTS: [(usize, usize); 9] = [(0, 4), (0, 5), (1, 3), (1, 5), (2, 3), (2, 4), (0, 3), (1, 4), (2, 5)];
const TRANSLATIONAL: [(usize, usize); 3] = [(0, 1), (0, 2), (1, 2)];
/// The centrifugal moments of stiffness (rotation with rotation).
const CENTRIFUGAL: [(usize, usize); 3] = [(3, 4), (3, 5), (4, 5)];

/// The centrifugal moments of stiffness a₄₅, a₄₆, a₅₆ (N·m) that remain significant: no rule
/// removes them (mirror-symmetric layouts do), so the audit notes them apart.
pub fn centrifugal_moments(machine: &Machine) -> Vec<Term> {
    significant(&machine.model.stiffness_matrix(), &CENTRIFUGAL, 'a', "N·m")
}

fn max3(v: &[f64; 3]) -> f64 {
    v.iter().fold(f64::NEG_INFINITY, |a, &b| a.max(b))
}

/// |c| as numpy's norm of a 3-vector computes it (the audit's historical figures).
fn norm3(c: &tubdrum_core::Vec3<f64>) -> f64 {
    (c.x * c.x + c.y * c.y + c.z * c.z).sqrt()
}

/// The entries of `mat` at `pairs` above 1e-9 of its largest entry.
fn significant(mat: &tubdrum_core::Mat6<f64>, pairs: &[(usize, usize)], letter: char, unit: &'static str) -> Vec<Term> {
    let scale = mat.iter().fold(0.0f64, |a, &b| a.max(b.abs())).max(1e-300);
    pairs
        .iter()
        .filter_map(|&(i, j)| {
            let v = mat.get((i, j)).copied()?;
            (v.abs() > 1e-9 * scale).then(|| Term {
                symbol: format!("{letter}{}{}", i + 1, j + 1),
                value: v,
                unit,
                couples: format!("{} with {}", Q.get(i).unwrap_or(&"?"), Q.get(j).unwrap_or(&"?")),
            })
        })
        .collect()
}

fn term(symbol: &str, value: f64, unit: &'static str, couples: &str) -> Term {
    Term { symbol: symbol.into(), value, unit, couples: couples.into() }
}

/// The seven rules of `machine` with its `geometry`, against `limits`.
pub fn rules(machine: &Machine, geo: &Geometry, limits: &Limits) -> Vec<RuleCheck> {
    let m = &machine.model;
    let m2 = m.drum_mass;
    let (xd, yd, zd) = (geo.drum_center.x, geo.drum_center.y, geo.drum_center.z);
    let top = machine.scenario.operation.speed_rpm[1] * std::f64::consts::PI / 30.0;
    let unb = m.unbalances();
    let (a, d) = (m.stiffness_matrix(), m.damping_matrix());
    let damping = geo.damping.as_ref();

    let mut out = Vec::with_capacity(7);
    let mut push = |id, name, unit, limit_name, value: f64, limit: f64, terms: Vec<Term>| {
        let applies = !value.is_nan();
        out.push(RuleCheck { id, name, unit, limit_name, value, limit, applies, passed: !applies || value <= limit, terms });
    };

    // 1: the spin axis off O couples β with x, z and α, γ with y; the unbalance twists about Y
    let mut t1 = Vec::new();
    if xd != 0.0 || zd != 0.0 {
        for t in [
            term("M_βx = m₂·z_D", m2 * zd, "kg·m", "β with x"),
            term("M_αy = −m₂·z_D", -m2 * zd, "kg·m", "α with y"),
            term("M_βz = −m₂·x_D", -m2 * xd, "kg·m", "β with z"),
            term("M_γy = m₂·x_D", m2 * xd, "kg·m", "γ with y"),
        ] {
            if t.value != 0.0 {
                t1.push(t);
            }
        }
        let qb = unb.iter().map(|u| u.amount).sum::<f64>() * top * top * xd.hypot(zd);
        if qb != 0.0 {
            t1.push(term(
                "|Q_β| ≤ ΣU·ω²·√(x_D²+z_D²) at top speed",
                qb,
                "N·m",
                "the unbalance with the drum's own axis (torsion about Y)",
            ));
        }
    }
    push("1", "spin axis through the tub's centre of mass", "m", "axis_offset_m", geo.axis_offset, limits.axis_offset_m, t1);

    // 2: products of inertia with Y
    let j = m.tub_inertia;
    let mut t2 = Vec::new();
    for (i, k, sym, name) in [(0usize, 1usize, "J_xy (in M_αβ/M_βγ)", "β with α"), (1, 2, "J_yz (in M_αβ/M_βγ)", "β with γ")] {
        let v = j.get((i, k)).copied().unwrap_or(0.0);
        if v != 0.0 {
            t2.push(term(sym, v, "kg·m²", name));
        }
    }
    push("2", "spin axis is a principal axis of the tub's inertia", "deg", "principal_axis_deg", geo.spin_axis_angle_deg, limits.principal_axis_deg, t2);

    // 3: the drum off O along Y couples α with z and γ with x; a moment unbalance
    let mut t3 = Vec::new();
    if yd != 0.0 {
        t3.push(term("M_αz = m₂·y_D", m2 * yd, "kg·m", "α with z"));
        t3.push(term("M_γx = −m₂·y_D", -m2 * yd, "kg·m", "γ with x"));
    }
    for (k, u) in unb.iter().enumerate() {
        if u.axial != 0.0 && u.amount != 0.0 {
            t3.push(Term {
                symbol: format!("Q_α, Q_γ of unbalance[{k}] = U·ω²·y at top speed"),
                value: u.amount * top * top * u.axial,
                unit: "N·m",
                couples: "the unbalance with the tilts α and γ (moment unbalance)".into(),
            });
        }
    }
    push("3", "drum's centre of mass at the tub's centre of mass", "m", "drum_offset_m", geo.drum_offset, limits.drum_offset_m, t3);

    let l_c = geo.stiffness.center.as_ref().map_or(f64::INFINITY, norm3);
    push("4a", "centre of stiffness at the centre of mass", "m", "stiffness_center_m", l_c, limits.stiffness_center_m, significant(&a, &STATIC_MOMENTS, 'a', "N"));
    push(
        "4b",
        "principal stiffness axes along the principal inertia axes",
        "deg",
        "stiffness_axes_deg",
        max3(&geo.stiffness.principal.angles_deg),
        limits.stiffness_axes_deg,
        significant(&a, &TRANSLATIONAL, 'a', "N/m"),
    );
    let l_d = damping.map_or(f64::NAN, |g| g.center.as_ref().map_or(f64::INFINITY, norm3));
    push("5a", "centre of damping at the centre of mass", "m", "damping_center_m", l_d, limits.damping_center_m, significant(&d, &STATIC_MOMENTS, 'd', "N·s"));
    push(
        "5b",
        "principal damping axes along the principal inertia axes",
        "deg",
        "damping_axes_deg",
        damping.map_or(f64::NAN, |g| max3(&g.principal.angles_deg)),
        limits.damping_axes_deg,
        significant(&d, &TRANSLATIONAL, 'd', "N·s/m"),
    );
    out
}

#[cfg(test)]
#[allow(clippy::unwrap_used)]
mod tests {
    use super::*;

    #[test]
    fn limits_replace_defaults_and_refuse_bad_names_and_values() {
        let l = Limits::with(&[("drum_offset_m".into(), 0.02)]).unwrap();
        assert_eq!(l.drum_offset_m, 0.02);
        assert_eq!(l.axis_offset_m, Limits::default().axis_offset_m);
        let e = Limits::with(&[("stiffnes_center_m".into(), 0.1)]).unwrap_err().to_string();
        assert!(e.contains("stiffness_center_m"), "{e}");
        for bad in [-1.0, f64::NAN, f64::INFINITY] {
            assert!(Limits::with(&[("damping_axes_deg".into(), bad)]).is_err());
        }
    }
}
