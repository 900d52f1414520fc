//! `[cabinet]` and `[[foot]]`: the cabinet as a second rigid body on feet on the floor.
//!
//! With a cabinet every suspension element joins the tub to the cabinet (its world end, the anchor
//! or attach + length·n̂, is a cabinet point), and the linear analyses have 12 coordinates
//! ([`crate::cabinet`]). The rules checked here: a cabinet needs at least three feet, not all in
//! one line in plan view; feet need a cabinet; the machine's centre of mass (tub + drum + cabinet,
//! plan view) must lie inside the feet's support polygon (else it tips over); every axial element
//! needs a finite world end on the cabinet.

use super::reader::Tbl;
use super::{CABINET_KEYS, FOOT_KEYS};
use crate::error::{Error, Result};
use toml::Table;
use tubdrum_core::error::{MAX_CONSTANT, MAX_LENGTH};

/// Largest number of feet.
pub const MAX_FEET: usize = 16;
/// Largest friction coefficient accepted: rubber on a dry floor is 0.5-1.0; above 10 a value is a
/// typing error.
pub const MAX_FRICTION_COEFFICIENT: f64 = 10.0;

/// `[cabinet]`: mass, inertia about its centre, centre in the world (drawn configuration).
#[derive(Clone, Debug, PartialEq)]
pub struct CabinetSpec {
    /// m_c, kg.
    pub mass: f64,
    /// J_c about the cabinet's centre, world axes, kg·m².
    pub inertia: [[f64; 3]; 3],
    /// The cabinet's centre of mass c in the world (origin: the tub's centre of mass, drawn), m.
    pub center: [f64; 3],
}

/// `[[foot]]`: a cabinet point on the floor with 3-axis stiffness, damping and friction.
#[derive(Clone, Debug, PartialEq)]
pub struct FootSpec {
    /// `name`, or `foot[i]`.
    pub name: String,
    /// The foot's contact point in the world (drawn configuration), m.
    pub point: [f64; 3],
    /// (k_x, k_y, k_z) > 0, world axes, N/m.
    pub stiffness: [f64; 3],
    /// (h_x, h_y, h_z) ≥ 0, world axes, N·s/m.
    pub damping: [f64; 3],
    /// μ > 0, the foot's friction coefficient on the floor.
    pub friction_coefficient: f64,
}

fn point(r: &Tbl<'_>, key: &str, what: &str) -> Result<[f64; 3]> {
    let p = r.numbers::<3>(key, what)?;
    for (i, v) in p.iter().enumerate() {
        if !(v.is_finite() && v.abs() <= MAX_LENGTH) {
            return Err(Error::scenario(format!("{}[{i}]", r.at(key)), format!("must be finite and at most {MAX_LENGTH:e} m in magnitude (got {v:?})")));
        }
    }
    Ok(p)
}

fn constants(r: &Tbl<'_>, key: &str, what: &str, zero_allowed: bool) -> Result<[f64; 3]> {
    let p = r.numbers::<3>(key, what)?;
    for (i, v) in p.iter().enumerate() {
        let ok = v.is_finite() && *v <= MAX_CONSTANT && if zero_allowed { *v >= 0.0 } else { *v > 0.0 };
        if !ok {
            let bound = if zero_allowed { ">= 0" } else { "> 0" };
            return Err(Error::scenario(format!("{}[{i}]", r.at(key)), format!("must be a finite number {bound} and at most {MAX_CONSTANT:e} (got {v:?}); {what}")));
        }
    }
    Ok(p)
}

/// Parses `[cabinet]`.
pub fn parse_cabinet(t: &Table) -> Result<CabinetSpec> {
    let r = Tbl::open(t, "cabinet", CABINET_KEYS)?;
    let mass = r.number("mass", "the cabinet's mass m_c > 0, kg")?;
    if !(mass.is_finite() && mass > 0.0 && mass <= MAX_CONSTANT) {
        return Err(Error::scenario("cabinet.mass", format!("must be a finite number > 0 and at most {MAX_CONSTANT:e} kg (got {mass:?})")));
    }
    let inertia = super::inertia(
        r.get("inertia").ok_or_else(|| {
            Error::scenario("cabinet.inertia", "missing; required: [Jxx, Jyy, Jzz] or a 3x3 list about the cabinet's centre, kg m^2")
        })?,
        "cabinet.inertia",
    )?;
    tubdrum_core::model::validate_inertia(tubdrum_core::Item::Tub, "inertia", &inertia).map_err(|e| {
        let text = e.to_string();
        let msg = text.split_once(": ").map(|(_, m)| m.to_string()).unwrap_or(text);
        Error::scenario("cabinet.inertia", msg)
    })?;
    let center = point(&r, "center", "the cabinet's centre of mass [x, y, z] in the world, m")?;
    Ok(CabinetSpec { mass, inertia, center })
}

/// Parses `[[foot]]` entry `index`.
pub fn parse_foot(t: &Table, index: usize) -> Result<FootSpec> {
    let r = Tbl::open(t, format!("foot[{index}]"), FOOT_KEYS)?;
    let name = r.string_opt("name")?.map(str::to_string).unwrap_or_else(|| format!("foot[{index}]"));
    let point = point(&r, "point", "the foot's contact point [x, y, z] in the world, m")?;
    let stiffness = constants(&r, "stiffness", "the foot's stiffness [kx, ky, kz] in world axes, N/m", false)?;
    let damping = constants(&r, "damping", "the foot's damping [hx, hy, hz] in world axes, N s/m (write 0.0 to neglect it)", true)?;
    let mu = r.number("friction_coefficient", "the foot's friction coefficient mu > 0 on the floor")?;
    if !(mu.is_finite() && mu > 0.0 && mu <= MAX_FRICTION_COEFFICIENT) {
        return Err(Error::scenario(
            r.at("friction_coefficient"),
            format!("must be a finite number > 0 and at most {MAX_FRICTION_COEFFICIENT} (got {mu:?}); rubber on a dry floor is 0.5-1.0"),
        ));
    }
    Ok(FootSpec { name, point, stiffness, damping, friction_coefficient: mu })
}

/// Plan-view (x, y) convex hull of `pts`, counter-clockwise (Andrew's monotone chain).
pub fn convex_hull(pts: &[[f64; 2]]) -> Vec<[f64; 2]> {
    let mut p: Vec<[f64; 2]> = pts.to_vec();
    p.sort_by(|a, b| a[0].total_cmp(&b[0]).then(a[1].total_cmp(&b[1])));
    p.dedup();
    if p.len() < 3 {
        return p;
    }
    let cross = |o: &[f64; 2], a: &[f64; 2], b: &[f64; 2]| (a[0] - o[0]) * (b[1] - o[1]) - (a[1] - o[1]) * (b[0] - o[0]);
    let mut hull: Vec<[f64; 2]> = Vec::with_capacity(2 * p.len());
    for pass in 0..2 {
        let start = hull.len();
        let iter: Box<dyn Iterator<Item = &[f64; 2]>> = if pass == 0 { Box::new(p.iter()) } else { Box::new(p.iter().rev()) };
        for q in iter {
            while hull.len() >= start + 2 {
                let n = hull.len();
                let (o, a) = match (hull.get(n - 2), hull.get(n - 1)) {
                    (Some(o), Some(a)) => (*o, *a),
                    _ => break,
                };
                if cross(&o, &a, q) <= 0.0 {
                    hull.pop();
                } else {
                    break;
                }
            }
            hull.push(*q);
        }
        hull.pop();
    }
    hull
}

/// Signed area of a counter-clockwise polygon, m².
pub fn polygon_area(h: &[[f64; 2]]) -> f64 {
    let n = h.len();
    (0..n)
        .filter_map(|i| Some((h.get(i)?, h.get((i + 1) % n)?)))
        .map(|(a, b)| a[0] * b[1] - a[1] * b[0])
        .sum::<f64>()
        * 0.5
}

/// The smallest signed distance (m) of `p` inside the counter-clockwise polygon `h` from its edges:
/// positive inside, negative outside.
pub fn inside_distance(h: &[[f64; 2]], p: [f64; 2]) -> f64 {
    let n = h.len();
    let mut d = f64::INFINITY;
    for i in 0..n {
        if let (Some(a), Some(b)) = (h.get(i), h.get((i + 1) % n)) {
            let (ex, ey) = (b[0] - a[0], b[1] - a[1]);
            let l = (ex * ex + ey * ey).sqrt();
            if l > 0.0 {
                d = d.min((ex * (p[1] - a[1]) - ey * (p[0] - a[0])) / l);
            }
        }
    }
    d
}

/// The rules between the tables: feet and cabinet come together, at least three feet not in one
/// line, and the machine's centre of mass (plan view) inside the support polygon.
pub fn check_layout(cabinet: Option<&CabinetSpec>, feet: &[FootSpec], tub_drum_mass: f64, tub_drum_com: [f64; 3]) -> Result<()> {
    let Some(cab) = cabinet else {
        if !feet.is_empty() {
            return Err(Error::scenario(
                "foot",
                "[[foot]] entries need a [cabinet] (mass, inertia, center): the feet carry the cabinet; without a cabinet body the suspension is anchored to the ground and there are no feet",
            ));
        }
        return Ok(());
    };
    if feet.len() < 3 {
        return Err(Error::scenario(
            "foot",
            format!(
                "{} given; a [cabinet] stands on at least three [[foot]] entries (point, stiffness, damping, friction_coefficient), not all in one line",
                match feet.len() {
                    0 => "no [[foot]] entry".to_string(),
                    n => format!("{n} feet"),
                }
            ),
        ));
    }
    if feet.len() > MAX_FEET {
        return Err(Error::scenario("foot", format!("at most {MAX_FEET} feet are allowed (got {})", feet.len())));
    }
    for (i, f) in feet.iter().enumerate() {
        if let Some(j) = feet.iter().take(i).position(|g| g.name == f.name) {
            return Err(Error::scenario(format!("foot[{i}].name"), format!("duplicate foot name {:?} (also foot[{j}]); names must be unique", f.name)));
        }
    }
    let plan: Vec<[f64; 2]> = feet.iter().map(|f| [f.point[0], f.point[1]]).collect();
    let hull = convex_hull(&plan);
    let extent = plan
        .iter()
        .flat_map(|a| plan.iter().map(move |b| ((a[0] - b[0]).powi(2) + (a[1] - b[1]).powi(2)).sqrt()))
        .fold(0.0f64, f64::max);
    let area = if hull.len() >= 3 { polygon_area(&hull) } else { 0.0 };
    if !(area > 1e-6 * extent * extent) || !(extent > 0.0) {
        return Err(Error::scenario(
            "foot[*].point",
            format!("the feet are all in one line in plan view (support area {area:.3e} m^2): the cabinet would tip about that line; place at least three feet not in one line"),
        ));
    }
    let total = tub_drum_mass + cab.mass;
    let com = [
        (tub_drum_mass * tub_drum_com[0] + cab.mass * cab.center[0]) / total,
        (tub_drum_mass * tub_drum_com[1] + cab.mass * cab.center[1]) / total,
    ];
    let d = inside_distance(&hull, com);
    if !(d > 0.0) {
        return Err(Error::scenario(
            "foot[*].point",
            format!(
                "the machine's centre of mass (tub + drum + cabinet) at x = {:.4} m, y = {:.4} m in plan view lies {:.4} m outside the feet's support polygon: the machine would tip over; move the feet or cabinet.center",
                com[0],
                com[1],
                -d
            ),
        ));
    }
    Ok(())
}
