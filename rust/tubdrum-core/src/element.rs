//! Elastic and damping elements: from the way a direction is given to the 3×3 tensor in tub axes.
//!
//! docs/theory.md, "Element tensors and projections". For axial constant k along the unit direction n:
//! - `tensor` (default): K = k·n·nᵀ + k_lat·(I − n·nᵀ);
//! - `paper`: K = diag(k·cos χ·cos φ, k·cos χ·|sin φ|, k·sin χ·cos φ) — the paper's projections,
//!   kept to reproduce its figures (not a rotation of one tensor);
//! - `components`: K = diag(k_x, k_y, k_z).
//!
//! The direction comes from an anchor point, n = (anchor − attach)/|anchor − attach|, or from the
//! angles, n = (s·cos χ·cos φ, cos χ·sin φ, sin χ): χ the inclination to the horizontal, φ the
//! rotation out of the XZ plane, s = ±1 the side the element leans to.

use crate::error::{finite, finite3, non_negative, ErrorKind, Item, ModelError, Result};

/// How an element's 3×3 tensor is formed from its axial constant and direction.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Default)]
pub enum Projection {
    /// K = k·n·nᵀ + k_lat·(I − n·nᵀ): physically exact.
    #[default]
    Tensor,
    /// The paper's diagonal projections (to reproduce its figures).
    Paper,
}

/// Whether an element is elastic (spring) or dissipative (damper); decides the field names.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum ElementKind {
    /// `[[spring]]`: `stiffness`, `lateral_stiffness`, N/m.
    Spring,
    /// `[[damper]]`: `damping`, `lateral_damping`, N·s/m.
    Damper,
}

impl ElementKind {
    /// Field name of the axial constant.
    pub const fn axial_field(self) -> &'static str {
        match self {
            ElementKind::Spring => "stiffness",
            ElementKind::Damper => "damping",
        }
    }
    /// Field name of the lateral constant.
    pub const fn lateral_field(self) -> &'static str {
        match self {
            ElementKind::Spring => "lateral_stiffness",
            ElementKind::Damper => "lateral_damping",
        }
    }
    /// The error item for entry `index` of this kind.
    pub const fn item(self, index: u16) -> Item {
        match self {
            ElementKind::Spring => Item::Spring(index),
            ElementKind::Damper => Item::Damper(index),
        }
    }
}

/// An element as written in a scenario: every way of giving the direction is optional, and
/// validation checks that exactly one is used. Lengths in m, angles in degrees, constants in
/// N/m (springs) or N·s/m (dampers).
#[derive(Clone, Copy, Debug, PartialEq, Default)]
pub struct ElementSpec {
    /// Attachment point on the tub, m.
    pub attach: [f64; 3],
    /// Axial constant k (or h); absent when `components` is given.
    pub axial: Option<f64>,
    /// Lateral constant (tensor projection only), default 0.
    pub lateral: Option<f64>,
    /// Anchor point on the cabinet, m.
    pub anchor: Option<[f64; 3]>,
    /// χ, inclination to the horizontal, degrees.
    pub angle_deg: Option<f64>,
    /// s = ±1, the side the element leans to (default +1).
    pub splay: Option<f64>,
    /// φ, rotation out of the XZ plane, degrees (default 0).
    pub rotation_deg: Option<f64>,
    /// Diagonal tensor (k_x, k_y, k_z) given directly.
    pub components: Option<[f64; 3]>,
    /// Tensor or paper projection.
    pub projection: Projection,
    /// ℓ₀, the drawn length from `attach` to the world end, m (elements given by angles; for an
    /// anchor it is implied). Needed by gravity and preload (springs) and by the large-motion model.
    pub length: Option<f64>,
    /// f₀, the spring's tension in the drawn configuration, N (springs only; default 0).
    pub preload: Option<f64>,
}

/// How an element acts in the large-motion model (docs/theory.md, "Gravity and large motion").
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Form {
    /// Along the line from the tub point to its world end: axial constant, lateral shear constant.
    Axial,
    /// The paper's diagonal projection: a small-motion device with no large-motion counterpart.
    Paper,
    /// A diagonal tensor (k_x, k_y, k_z) in world axes (bellows, rubber feet).
    Components,
}

/// An element's geometry and constants, as the large-motion model needs them.
///
/// For [`Form::Axial`], `direction` is the unit vector n̂ from the tub point `attach` towards the
/// world end, so that the world end is b = attach + ℓ₀·n̂ (docs/theory.md: for an element given by angles,
/// +n when n·attach ≥ 0, else −n; for an anchor, b = anchor). n̂·n̂ᵀ equals the small-motion
/// tensor's n·nᵀ, so the sign changes nothing in the linear model.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Geometry {
    /// How the element acts.
    pub form: Form,
    /// n̂, unit (zero for `components`).
    pub direction: [f64; 3],
    /// Axial k (N/m) or h (N·s/m); 0 for `components`.
    pub axial: f64,
    /// Lateral k_lat (N/m) or h_lat (N·s/m).
    pub lateral: f64,
    /// (k_x, k_y, k_z) or (h_x, h_y, h_z) of a `components` element.
    pub components: [f64; 3],
    /// ℓ₀, m, when known (anchor: |anchor − attach|; angles: `length`).
    pub length: Option<f64>,
    /// f₀, N (springs).
    pub preload: f64,
}

/// Unit direction of an element from its anchor or angles (None for `components`).
///
/// Returns (n, cos φ) where φ is the rotation out of the XZ plane (needed by the paper projection).
fn direction(spec: &ElementSpec, item: Item) -> Result<Option<([f64; 3], f64, f64)>> {
    if let Some(anchor) = spec.anchor {
        let anchor = finite3(item, "anchor", anchor)?;
        let d = [anchor[0] - spec.attach[0], anchor[1] - spec.attach[1], anchor[2] - spec.attach[2]];
        let len = libm::sqrt(d[0] * d[0] + d[1] * d[1] + d[2] * d[2]);
        if !(len > 1e-12) || !len.is_finite() {
            return Err(ModelError::new(item, "anchor", ErrorKind::ZeroLength, len));
        }
        let n = [d[0] / len, d[1] / len, d[2] / len];
        // Paper angles recovered from n: cos χ = √(n_x² + n_y²), cos φ = |n_x| / cos χ.
        let cos_chi = libm::sqrt(n[0] * n[0] + n[1] * n[1]);
        let cos_phi = if cos_chi > 1e-15 { libm::fabs(n[0]) / cos_chi } else { 1.0 };
        return Ok(Some((n, cos_phi, libm::fabs(n[2]))));
    }
    if spec.angle_deg.is_some() || spec.splay.is_some() || spec.rotation_deg.is_some() {
        let chi_deg = match spec.angle_deg {
            Some(a) => finite(item, "angle_deg", a)?,
            None => return Err(ModelError::new(item, "angle_deg", ErrorKind::Missing, f64::NAN)),
        };
        let s = finite(item, "splay", spec.splay.unwrap_or(1.0))?;
        if s != 1.0 && s != -1.0 {
            return Err(ModelError::new(item, "splay", ErrorKind::BadSplay, s));
        }
        let phi_deg = finite(item, "rotation_deg", spec.rotation_deg.unwrap_or(0.0))?;
        let chi = chi_deg.to_radians();
        let phi = phi_deg.to_radians();
        let (sc, cc) = (libm::sin(chi), libm::cos(chi));
        let (sp, cp) = (libm::sin(phi), libm::cos(phi));
        // |sin χ|: an element inclined downward (χ < 0) projects as much stiffness on Z as one
        // inclined upward (found by fuzzing: the signed value gave the paper projection a
        // negative k_z and an indefinite A).
        return Ok(Some(([s * cc * cp, cc * sp, sc], cp, libm::fabs(sc))));
    }
    Ok(None)
}

/// Validates an element and returns its 3×3 tensor in tub axes (row-major), N/m or N·s/m.
///
/// Errors name the field: non-finite numbers, negative constants, zero-length anchor direction,
/// more than one (or no) way of giving the direction, `splay` other than ±1, and fields that do
/// not belong with the chosen form.
pub fn element_tensor(spec: &ElementSpec, kind: ElementKind, index: u16) -> Result<[[f64; 3]; 3]> {
    let item = kind.item(index);
    finite3(item, "attach", spec.attach)?;
    let uses_angles = spec.angle_deg.is_some() || spec.splay.is_some() || spec.rotation_deg.is_some();
    let ways = spec.anchor.is_some() as u8 + uses_angles as u8 + spec.components.is_some() as u8;
    if ways > 1 {
        let field = if spec.components.is_some() { "components" } else { "anchor" };
        return Err(ModelError::new(item, field, ErrorKind::AmbiguousDirection, f64::NAN));
    }
    if ways == 0 {
        return Err(ModelError::new(item, "direction", ErrorKind::MissingDirection, f64::NAN));
    }
    if let Some(comp) = spec.components {
        if spec.axial.is_some() {
            return Err(ModelError::new(item, kind.axial_field(), ErrorKind::NotAllowedHere, f64::NAN));
        }
        if spec.lateral.is_some() {
            return Err(ModelError::new(item, kind.lateral_field(), ErrorKind::NotAllowedHere, f64::NAN));
        }
        for v in comp {
            non_negative(item, "components", v)?;
        }
        return Ok([[comp[0], 0.0, 0.0], [0.0, comp[1], 0.0], [0.0, 0.0, comp[2]]]);
    }
    let k = match spec.axial {
        Some(k) => non_negative(item, kind.axial_field(), k)?,
        None => return Err(ModelError::new(item, kind.axial_field(), ErrorKind::Missing, f64::NAN)),
    };
    let k_lat = non_negative(item, kind.lateral_field(), spec.lateral.unwrap_or(0.0))?;
    let (n, cos_phi, sin_chi_abs) = match direction(spec, item)? {
        Some(d) => d,
        None => return Err(ModelError::new(item, "direction", ErrorKind::MissingDirection, f64::NAN)),
    };
    match spec.projection {
        Projection::Tensor => {
            let mut t = [[0.0; 3]; 3];
            for (i, (row, &ni)) in t.iter_mut().zip(n.iter()).enumerate() {
                for (j, (v, &nj)) in row.iter_mut().zip(n.iter()).enumerate() {
                    let nn = ni * nj;
                    let eye = if i == j { 1.0 } else { 0.0 };
                    *v = k * nn + k_lat * (eye - nn);
                }
            }
            Ok(t)
        }
        Projection::Paper => {
            if spec.lateral.is_some_and(|l| l != 0.0) {
                return Err(ModelError::new(item, kind.lateral_field(), ErrorKind::NotAllowedHere, k_lat));
            }
            // diag(k·cos χ·cos φ, k·cos χ·|sin φ|, k·sin χ·cos φ), with |n_x| = cos χ·cos φ,
            // |n_y| = cos χ·|sin φ|, as the paper projects (absolute values keep K ≥ 0).
            let kx = k * libm::fabs(n[0]);
            let ky = k * libm::fabs(n[1]);
            let kz = k * sin_chi_abs * libm::fabs(cos_phi);
            Ok([[kx, 0.0, 0.0], [0.0, ky, 0.0], [0.0, 0.0, kz]])
        }
    }
}

/// Validates an element's large-motion fields (`length`, `preload`) and returns its geometry.
///
/// `length` belongs to elements given by angles (an anchor implies it, `components` has none);
/// `preload` to axial springs.
pub fn element_geometry(spec: &ElementSpec, kind: ElementKind, index: u16) -> Result<Geometry> {
    let item = kind.item(index);
    element_tensor(spec, kind, index)?;
    if let Some(l) = spec.length {
        if spec.anchor.is_some() || spec.components.is_some() {
            return Err(ModelError::new(item, "length", ErrorKind::NotAllowedHere, l));
        }
        crate::error::length(item, "length", l)?;
        if !(l > 0.0) {
            return Err(ModelError::new(item, "length", ErrorKind::NonPositive, l));
        }
    }
    let preload = match spec.preload {
        None => 0.0,
        Some(f) => {
            if kind == ElementKind::Damper || spec.components.is_some() {
                return Err(ModelError::new(item, "preload", ErrorKind::NotAllowedHere, f));
            }
            finite(item, "preload", f)?;
            if libm::fabs(f) > crate::error::MAX_CONSTANT {
                return Err(ModelError::new(item, "preload", ErrorKind::ConstantTooLarge, f));
            }
            f
        }
    };
    if let Some(comp) = spec.components {
        return Ok(Geometry {
            form: Form::Components,
            direction: [0.0; 3],
            axial: 0.0,
            lateral: 0.0,
            components: comp,
            length: None,
            preload,
        });
    }
    let form = match spec.projection {
        Projection::Tensor => Form::Axial,
        Projection::Paper => Form::Paper,
    };
    let (n, _, _) = match direction(spec, item)? {
        Some(d) => d,
        None => return Err(ModelError::new(item, "direction", ErrorKind::MissingDirection, f64::NAN)),
    };
    let (dir, length) = match spec.anchor {
        Some(anchor) => {
            let d = [anchor[0] - spec.attach[0], anchor[1] - spec.attach[1], anchor[2] - spec.attach[2]];
            (n, Some(libm::sqrt(d[0] * d[0] + d[1] * d[1] + d[2] * d[2])))
        }
        None => {
            // the world end lies on the side of the attachment away from O
            let a = spec.attach;
            let side = if n[0] * a[0] + n[1] * a[1] + n[2] * a[2] >= 0.0 { 1.0 } else { -1.0 };
            ([side * n[0], side * n[1], side * n[2]], spec.length)
        }
    };
    Ok(Geometry {
        form,
        direction: dir,
        axial: spec.axial.unwrap_or(0.0),
        lateral: spec.lateral.unwrap_or(0.0),
        components: [0.0; 3],
        length,
        preload,
    })
}

/// A damper's friction fields as written in a scenario (`friction`, `mount_stiffness`).
///
/// docs/theory.md, "Friction dampers": a Jenkins element along the damper's axis, a Coulomb slider of
/// friction force F_f (N) in series with the mount's stiffness k_m (N/m; absent: a rigid mount),
/// with the damper's dashpot h (then optional, default 0) in parallel with that chain.
#[derive(Clone, Copy, Debug, PartialEq, Default)]
pub struct FrictionSpec {
    /// F_f ≥ 0, N.
    pub friction: f64,
    /// k_m > 0, N/m; `None`: the slider is rigidly mounted (k_m → ∞).
    pub mount_stiffness: Option<f64>,
}

/// A validated friction damper's slider: F_f (N) and k_m (N/m, `None` = rigid mount).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Friction<T> {
    /// F_f ≥ 0, N.
    pub force: T,
    /// k_m > 0, N/m; `None`: rigid mount.
    pub mount_stiffness: Option<T>,
}

/// Validates a friction damper: `friction` ≥ 0 and `mount_stiffness` > 0 (N, N/m), an axial
/// element of the tensor projection (the slider acts along the damper's axis; `components` and the
/// paper projection have none) with a known drawn length (an anchor, or `length`): the slider's
/// elongation is measured along it in the large-motion model.
///
/// Returns the spec with `damping` defaulted to 0 when absent (the dashpot beside the chain).
pub fn friction_damper(spec: &ElementSpec, fr: &FrictionSpec, index: u16) -> Result<(ElementSpec, Friction<f64>)> {
    let item = Item::Damper(index);
    let force = non_negative(item, "friction", fr.friction)?;
    let mount = match fr.mount_stiffness {
        Some(k) => Some(crate::error::positive(item, "mount_stiffness", k)?),
        None => None,
    };
    if spec.components.is_some() {
        return Err(ModelError::new(item, "components", ErrorKind::FrictionNeedsAxis, f64::NAN));
    }
    if spec.projection == Projection::Paper {
        return Err(ModelError::new(item, "projection", ErrorKind::PaperProjection, f64::NAN));
    }
    let spec = ElementSpec { axial: Some(spec.axial.unwrap_or(0.0)), ..*spec };
    let g = element_geometry(&spec, ElementKind::Damper, index)?;
    if g.length.is_none() {
        return Err(ModelError::new(item, "length", ErrorKind::MissingForLargeMotion, f64::NAN));
    }
    Ok((spec, Friction { force, mount_stiffness: mount }))
}
