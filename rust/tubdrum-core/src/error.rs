//! Errors of the core: small `Copy` values that name the item and the field at fault.
//!
//! The host crate turns an [`Item`] plus field into a scenario path such as
//! `spring[1].stiffness`, so that a bad file is reported in the file's own words.

use core::fmt;

/// The part of the machine an error refers to (with its 0-based index for list entries).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Item {
    /// `[tub]`
    Tub,
    /// `[drum]`
    Drum,
    /// `[[unbalance]]` entry.
    Unbalance(u16),
    /// `[[spring]]` entry.
    Spring(u16),
    /// `[[damper]]` entry.
    Damper(u16),
    /// `[[probe]]` entry.
    Probe(u16),
    /// An argument of an analysis call (speed, acceleration, time step, ...).
    Argument,
    /// The machine as a whole (a property of the assembled system).
    System,
    /// `[environment]` (gravity).
    Environment,
    /// `[[balancer]]` entry.
    Balancer(u16),
    /// `[[stop]]` entry.
    Stop(u16),
}

impl fmt::Display for Item {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            Item::Tub => write!(f, "tub"),
            Item::Drum => write!(f, "drum"),
            Item::Unbalance(i) => write!(f, "unbalance[{i}]"),
            Item::Spring(i) => write!(f, "spring[{i}]"),
            Item::Damper(i) => write!(f, "damper[{i}]"),
            Item::Probe(i) => write!(f, "probe[{i}]"),
            Item::Argument => write!(f, "argument"),
            Item::Environment => write!(f, "environment"),
            Item::System => write!(f, "machine"),
            Item::Balancer(i) => write!(f, "balancer[{i}]"),
            Item::Stop(i) => write!(f, "stop[{i}]"),
        }
    }
}

/// What is wrong with a value.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum ErrorKind {
    /// NaN or ±inf where a finite number is required.
    NonFinite,
    /// Must be > 0.
    NonPositive,
    /// Must be ≥ 0.
    Negative,
    /// A matrix that must be symmetric is not.
    NotSymmetric,
    /// A matrix that must be positive definite is not.
    NotPositiveDefinite,
    /// Principal moments of inertia violate J₁ ≤ J₂ + J₃ (no rigid body has them).
    TriangleInequality,
    /// The direction from attachment to anchor has zero length.
    ZeroLength,
    /// More than one way of giving an element's direction.
    AmbiguousDirection,
    /// No way of giving an element's direction.
    MissingDirection,
    /// A required field is absent.
    Missing,
    /// `splay` must be +1 or −1.
    BadSplay,
    /// A field that is not allowed together with the element's form (e.g. `stiffness` with `components`).
    NotAllowedHere,
    /// More entries than the fixed-capacity core holds; the payload is the capacity.
    TooMany(usize),
    /// A value outside its allowed range (e.g. unbalance radius beyond the drum radius).
    OutOfRange,
    /// A length beyond [`MAX_LENGTH`] m.
    LengthTooLarge,
    /// A mass, inertia, stiffness, damping or unbalance beyond [`MAX_CONSTANT`] (SI).
    ConstantTooLarge,
    /// A drum speed beyond [`MAX_SPEED`] rad/s.
    SpeedTooLarge,
    /// A linear system that is singular or too ill-conditioned to solve.
    Singular,
    /// A numerical procedure did not converge.
    NoConvergence,
    /// A field the large-motion model needs (gravity, preload, nonlinear runs) is absent.
    MissingForLargeMotion,
    /// The paper projection has no large-motion counterpart.
    PaperProjection,
    /// The potential has no stable minimum reachable from the drawn configuration.
    NoStableEquilibrium,
    /// Cardan angle β at ±90°: the angular-velocity map is singular.
    GimbalLock,
    /// A friction damper given by `components` (the slider acts along an axis).
    FrictionNeedsAxis,
    /// A field that only a friction damper has (`mount_stiffness` without `friction`).
    OnlyWithFriction,
    /// A stop's `direction` vector of zero length.
    ZeroDirection,
}

impl ErrorKind {
    /// What is allowed, in words.
    pub fn allowed(&self) -> &'static str {
        match self {
            ErrorKind::NonFinite => "must be a finite number (not NaN or infinity)",
            ErrorKind::NonPositive => "must be > 0",
            ErrorKind::Negative => "must be >= 0",
            ErrorKind::NotSymmetric => "must be a symmetric 3x3 matrix",
            ErrorKind::NotPositiveDefinite => "must be positive definite (every principal moment > 1e-9 of the largest)",
            ErrorKind::TriangleInequality => {
                "principal moments must satisfy the triangle inequalities J1 <= J2 + J3 (each moment at most the sum of the other two)"
            }
            ErrorKind::ZeroLength => "anchor must differ from attach (the direction has zero length)",
            ErrorKind::AmbiguousDirection => {
                "give the direction in exactly one way: `anchor`, or `angle_deg` (+ `splay`, `rotation_deg`), or `components`"
            }
            ErrorKind::MissingDirection => {
                "give the direction in one way: `anchor`, or `angle_deg` (+ `splay`, `rotation_deg`), or `components`"
            }
            ErrorKind::Missing => "is required",
            ErrorKind::BadSplay => "must be +1 or -1",
            ErrorKind::NotAllowedHere => "is not allowed together with the element's other fields",
            ErrorKind::TooMany(_) => "too many entries for the fixed-capacity core",
            ErrorKind::OutOfRange => "is out of its allowed range",
            ErrorKind::LengthTooLarge => "is too large: lengths must be at most 1e4 m in magnitude",
            ErrorKind::ConstantTooLarge => "is too large: masses, inertias, stiffnesses, dampings and unbalances must be at most 1e12 (SI)",
            ErrorKind::SpeedTooLarge => "is too large: speeds must be at most 1e4 rad/s (about 95 500 rpm)",
            ErrorKind::Singular => "makes the system singular or too ill-conditioned to solve",
            ErrorKind::NoConvergence => "made a numerical procedure fail to converge",
            ErrorKind::MissingForLargeMotion => {
                "is required by gravity, preload and the large-motion model (give the element's drawn length l0 > 0, m)"
            }
            ErrorKind::PaperProjection => {
                "must be \"tensor\" with gravity, preload or the large-motion model (the paper's projection is a small-motion device)"
            }
            ErrorKind::NoStableEquilibrium => {
                "leaves the tub with no stable static equilibrium under its weight and preloads (too soft, or buckling)"
            }
            ErrorKind::GimbalLock => "reached beta = +-90 deg, where the Cardan angles are singular",
            ErrorKind::FrictionNeedsAxis => {
                "is not allowed on a friction damper: the slider acts along the damper's axis (give `anchor`, or `angle_deg` and `length`)"
            }
            ErrorKind::OnlyWithFriction => "is allowed only on a friction damper (give `friction`, N, too)",
            ErrorKind::ZeroDirection => "must be \"radial\" or a non-zero vector [dx, dy, dz] from the stop point towards the wall",
        }
    }
}

/// A validation or numerical error: which item, which field, what is wrong, and the offending value.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ModelError {
    /// The part of the machine at fault.
    pub item: Item,
    /// The field name as written in a scenario file (`"stiffness"`, `"inertia"`, ...).
    pub field: &'static str,
    /// What is wrong.
    pub kind: ErrorKind,
    /// The offending value where there is one (NaN when not applicable).
    pub value: f64,
}

impl ModelError {
    /// An error on `item.field` of the given kind, with the offending value.
    pub const fn new(item: Item, field: &'static str, kind: ErrorKind, value: f64) -> Self {
        ModelError { item, field, kind, value }
    }
}

impl fmt::Display for ModelError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(f, "{}.{}: ", self.item, self.field)?;
        match self.kind {
            ErrorKind::TooMany(cap) => write!(f, "at most {cap} entries are supported")?,
            k => write!(f, "{}", k.allowed())?,
        }
        if !self.value.is_nan() || matches!(self.kind, ErrorKind::NonFinite) {
            match self.kind {
                ErrorKind::NonFinite | ErrorKind::NonPositive | ErrorKind::Negative | ErrorKind::BadSplay
                | ErrorKind::OutOfRange | ErrorKind::LengthTooLarge | ErrorKind::ConstantTooLarge | ErrorKind::SpeedTooLarge => {
                    write!(f, " (got {:?})", self.value)?
                }
                _ => {}
            }
        }
        Ok(())
    }
}

impl core::error::Error for ModelError {}

/// Largest length accepted, m: no drum machine is 10 km across, and with lengths and constants
/// bounded the assembled matrices (Σ k·r² terms) cannot overflow.
pub const MAX_LENGTH: f64 = 1.0e4;
/// Largest mass, inertia, stiffness, damping or unbalance accepted (SI units).
pub const MAX_CONSTANT: f64 = 1.0e12;
/// Largest drum speed the steady-state solve accepts, rad/s (the validated range; the Python API's
/// `tubdrum.units.MAX_SPEED`). Far above it ω⁴-sized products in the elimination lose the
/// solution's accuracy (found by fuzzing at ω ≈ 1e40) long before they overflow.
pub const MAX_SPEED: f64 = 1.0e4;

/// Result alias of the core.
pub type Result<T> = core::result::Result<T, ModelError>;

/// Checks that `v` is finite.
pub(crate) fn finite(item: Item, field: &'static str, v: f64) -> Result<f64> {
    if v.is_finite() {
        Ok(v)
    } else {
        Err(ModelError::new(item, field, ErrorKind::NonFinite, v))
    }
}

/// Checks that `v` is a finite length within ±[`MAX_LENGTH`] m.
pub(crate) fn length(item: Item, field: &'static str, v: f64) -> Result<f64> {
    finite(item, field, v)?;
    if libm::fabs(v) <= MAX_LENGTH {
        Ok(v)
    } else {
        Err(ModelError::new(item, field, ErrorKind::LengthTooLarge, v))
    }
}

fn bounded(item: Item, field: &'static str, v: f64) -> Result<f64> {
    if libm::fabs(v) <= MAX_CONSTANT {
        Ok(v)
    } else {
        Err(ModelError::new(item, field, ErrorKind::ConstantTooLarge, v))
    }
}

/// Checks that `v` is finite and > 0.
pub(crate) fn positive(item: Item, field: &'static str, v: f64) -> Result<f64> {
    finite(item, field, v)?;
    bounded(item, field, v)?;
    if v > 0.0 {
        Ok(v)
    } else {
        Err(ModelError::new(item, field, ErrorKind::NonPositive, v))
    }
}

/// Checks that `v` is finite and ≥ 0.
pub(crate) fn non_negative(item: Item, field: &'static str, v: f64) -> Result<f64> {
    finite(item, field, v)?;
    bounded(item, field, v)?;
    if v >= 0.0 {
        Ok(v)
    } else {
        Err(ModelError::new(item, field, ErrorKind::Negative, v))
    }
}

/// Checks that every component is a finite length within ±[`MAX_LENGTH`] m (points, anchors).
pub(crate) fn finite3(item: Item, field: &'static str, v: [f64; 3]) -> Result<[f64; 3]> {
    for x in v {
        length(item, field, x)?;
    }
    Ok(v)
}
