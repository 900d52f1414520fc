//! The validated machine: tub, drum, unbalances, springs, dampers and probes, in fixed-capacity
//! storage (no heap), built by [`MachineBuilder`].
//!
//! Validation works on the `f64` input specs and then converts to the computing type `T`, so an
//! `f32` firmware model is validated exactly like the host's `f64` one.

use crate::element::{element_geometry, ElementKind, ElementSpec, Form, Friction, FrictionSpec};
use crate::large_motion::Equilibrium;
use crate::error::{finite, finite3, length, non_negative, positive, ErrorKind, Item, ModelError, Result, MAX_CONSTANT};
use crate::{c, Mat3, Real, Vec3};
use nalgebra::Matrix3x6;

/// Most `[[spring]]` entries the core holds.
pub const MAX_SPRINGS: usize = 16;
/// Most `[[damper]]` entries the core holds.
pub const MAX_DAMPERS: usize = 16;
/// Most `[[unbalance]]` entries the core holds.
pub const MAX_UNBALANCES: usize = 8;
/// Most `[[probe]]` entries the core holds.
pub const MAX_PROBES: usize = 16;
/// Most `[[stop]]` entries the core holds.
pub const MAX_STOPS: usize = 8;

/// `[[stop]]`: a tub point with a clearance to the cabinet in the drawn configuration
/// (docs/theory.md, "End stops and clearance").
#[derive(Clone, Copy, Debug, PartialEq, Default)]
pub struct StopSpec {
    /// The tub point a, m.
    pub attach: [f64; 3],
    /// c > 0, the gap in the drawn configuration, m.
    pub clearance: f64,
    /// A vector from the stop point towards the wall (normalised); `None`: radial, the point's
    /// displacement in the world XZ plane (the tub's front ring against the cabinet opening).
    pub direction: Option<[f64; 3]>,
    /// k_c > 0, N/m.
    pub stiffness: f64,
    /// c_c ≥ 0, N·s/m.
    pub damping: f64,
}

/// A validated end stop. With u = p(a) − a the stop point's displacement, the penetration is
/// δ = |(u_x, u_z)| − c (radial) or δ = u·n − c (along the unit normal n towards the wall); the
/// wall pushes back with k_c·δ + c_c·δ̇ while that is > 0 and δ > 0, along −(the direction of δ).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Stop<T: Real> {
    /// a, m (tub axes).
    pub attach: Vec3<T>,
    /// c > 0, m.
    pub clearance: T,
    /// n, unit, towards the wall; `None`: radial in the world XZ plane.
    pub normal: Option<Vec3<T>>,
    /// k_c, N/m.
    pub stiffness: T,
    /// c_c, N·s/m.
    pub damping: T,
}

/// `[tub]`: mass m₁ (kg) and inertia tensor J₁ about the tub's centre of mass (kg·m²).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct TubSpec {
    /// m₁ > 0, kg.
    pub mass: f64,
    /// J₁, symmetric positive definite, obeying the triangle inequalities, kg·m².
    pub inertia: [[f64; 3]; 3],
}

/// `[drum]`: the loaded, balanced drum, axisymmetric about its spin axis (parallel to Y).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct DrumSpec {
    /// m₂ ≥ 0, kg.
    pub mass: f64,
    /// J_a ≥ 0, transverse inertia about the drum's centre of mass, kg·m².
    pub transverse_inertia: f64,
    /// J_p ≥ 0, polar inertia about the spin axis, kg·m².
    pub polar_inertia: f64,
    /// (x_D, z_D): where the spin axis crosses the XZ plane, m.
    pub axis: [f64; 2],
    /// y_D: axial position of the drum's centre of mass, m.
    pub center: f64,
    /// Drum radius, m (descriptive; bounds the unbalance radius when given).
    pub radius: Option<f64>,
}

/// `[[unbalance]]`: U = m·r (kg·m) at axial position y (m) with phase φ (degrees).
#[derive(Clone, Copy, Debug, PartialEq, Default)]
pub struct UnbalanceSpec {
    /// U = m·r, kg·m; or give `mass` and `radius`.
    pub amount: Option<f64>,
    /// Unbalance mass, kg (with `radius`).
    pub mass: Option<f64>,
    /// Unbalance radius, m (with `mass`).
    pub radius: Option<f64>,
    /// y of the unbalance plane, m; default: the drum's centre y_D.
    pub axial: Option<f64>,
    /// φ, degrees.
    pub phase_deg: f64,
}

/// A validated unbalance: amount U (kg·m), plane y (m), phase φ (rad).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Unbalance<T> {
    /// U = m·r, kg·m.
    pub amount: T,
    /// yₖ, m.
    pub axial: T,
    /// φₖ, rad.
    pub phase: T,
    /// μₖ, the unbalance's point mass in the large-motion model, kg (`mass`; `None` for an
    /// `amount`-only entry).
    pub mass: Option<T>,
}

/// A validated element: attachment point rᵢ (m), its linear 3×3 tensor Kᵢ or Hᵢ and transfer
/// map, and its large-motion geometry.
///
/// Without gravity and preload the tensor is the small-motion one in tub axes and `transfer` is
/// T(rᵢ); linearised about a static equilibrium q_s they are the tangent tensor at q_s in world
/// axes (k·êêᵀ + k_lat·(I − n₀n₀ᵀ) + the tension's (f/ℓ)·(I − êêᵀ) for a spring) and ∂p(rᵢ)/∂q at
/// q_s, so that the support-force increment is always `tensor · transfer · q`.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Element<T: Real> {
    /// rᵢ, m.
    pub attach: Vec3<T>,
    /// Kᵢ (N/m) or Hᵢ (N·s/m).
    pub tensor: Mat3<T>,
    /// The map from q to the attachment point's displacement: T(rᵢ), or ∂p(rᵢ)/∂q at q_s.
    pub transfer: Matrix3x6<T>,
    /// How the element acts.
    pub form: Form,
    /// n̂: unit direction from the tub point towards the world end (zero for `components`).
    pub direction: Vec3<T>,
    /// Axial k (N/m) or h (N·s/m).
    pub axial: T,
    /// Lateral k_lat (N/m) or h_lat (N·s/m).
    pub lateral: T,
    /// (k_x, k_y, k_z) or (h_x, h_y, h_z) of a `components` element, world axes.
    pub components: Vec3<T>,
    /// ℓ₀, m, when known.
    pub length: Option<T>,
    /// f₀, the tension in the drawn configuration, N (springs).
    pub preload: T,
    /// A friction damper's slider (F_f, k_m), in series with the mount and in parallel with the
    /// dashpot `axial` (docs/theory.md, "Friction dampers"); `None` for a plain viscous damper.
    ///
    /// The linear model's default treats the slider as *slipping*: the slider is absent and
    /// only the dashpot enters D (the chain transmits no incremental force). An analysis that
    /// wants the *stuck* slider adds k_m·n̂·n̂ᵀ at the attachment to A itself.
    pub friction: Option<Friction<T>>,
}

impl<T: Real> Element<T> {
    /// The world end b = rᵢ + ℓ₀·n̂ (m), when the length is known.
    pub fn world_end(&self) -> Option<Vec3<T>> {
        self.length.map(|l| self.attach + self.direction * l)
    }
}

/// The validated machine in computing precision `T`.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Machine<T: Real> {
    /// m₁, kg.
    pub tub_mass: T,
    /// J₁ about O, kg·m².
    pub tub_inertia: Mat3<T>,
    /// m₂, kg.
    pub drum_mass: T,
    /// J_a, kg·m².
    pub drum_transverse_inertia: T,
    /// J_p, kg·m².
    pub drum_polar_inertia: T,
    /// d = (x_D, y_D, z_D): the drum's centre of mass, m.
    pub drum_center: Vec3<T>,
    unbalances: [Unbalance<T>; MAX_UNBALANCES],
    n_unbalances: usize,
    springs: [Element<T>; MAX_SPRINGS],
    n_springs: usize,
    dampers: [Element<T>; MAX_DAMPERS],
    n_dampers: usize,
    probes: [Vec3<T>; MAX_PROBES],
    n_probes: usize,
    stops: [Stop<T>; MAX_STOPS],
    n_stops: usize,
    /// g, m/s² along −Z of the world (0: the paper's model).
    pub gravity: T,
    /// The static equilibrium and the linearisation about it, when gravity or preload is present
    /// (`None`: the drawn configuration is the equilibrium and the linear model is the theory manual's).
    pub equilibrium: Option<Equilibrium<T>>,
    /// How the linear analyses take the friction dampers' sliders: slipping (the default: the
    /// slider absent, its dashpot kept) or stuck (the mount's k_m·ê·êᵀ added to A).
    pub friction_state: crate::describing::FrictionState,
}

impl<T: Real> Machine<T> {
    /// The unbalances, in file order.
    pub fn unbalances(&self) -> &[Unbalance<T>] {
        self.unbalances.get(..self.n_unbalances).unwrap_or(&[])
    }
    /// The springs (elastic elements), in file order.
    pub fn springs(&self) -> &[Element<T>] {
        self.springs.get(..self.n_springs).unwrap_or(&[])
    }
    /// The dampers, in file order.
    pub fn dampers(&self) -> &[Element<T>] {
        self.dampers.get(..self.n_dampers).unwrap_or(&[])
    }
    /// The springs, mutable (the linearisation replaces their tensors and transfer maps).
    pub(crate) fn springs_mut(&mut self) -> &mut [Element<T>] {
        self.springs.get_mut(..self.n_springs).unwrap_or(&mut [])
    }
    /// The dampers, mutable.
    pub(crate) fn dampers_mut(&mut self) -> &mut [Element<T>] {
        self.dampers.get_mut(..self.n_dampers).unwrap_or(&mut [])
    }
    /// The probe points, m, in file order.
    pub fn probes(&self) -> &[Vec3<T>] {
        self.probes.get(..self.n_probes).unwrap_or(&[])
    }
    /// The end stops, in file order.
    pub fn stops(&self) -> &[Stop<T>] {
        self.stops.get(..self.n_stops).unwrap_or(&[])
    }
    /// `true` when any damper has a friction slider.
    pub fn has_friction(&self) -> bool {
        self.dampers().iter().any(|e| e.friction.is_some())
    }
    /// `true` when the machine has end stops.
    pub fn has_stops(&self) -> bool {
        self.n_stops > 0
    }
    /// The same machine with no end stops (they change nothing in a linear response).
    pub fn without_stops(&self) -> Self {
        let mut m = *self;
        m.n_stops = 0;
        m
    }
    /// The support elements in the order results use: springs first, then dampers, file order.
    pub fn supports(&self) -> impl Iterator<Item = (ElementKind, &Element<T>)> {
        self.springs()
            .iter()
            .map(|e| (ElementKind::Spring, e))
            .chain(self.dampers().iter().map(|e| (ElementKind::Damper, e)))
    }
    /// Total mass m₁ + m₂, kg.
    pub fn total_mass(&self) -> T {
        self.tub_mass + self.drum_mass
    }
    /// Replaces every unbalance by one entry: used by influence-coefficient calculations.
    pub fn with_single_unbalance(&self, u: Unbalance<T>) -> Self {
        let mut m = *self;
        m.unbalances[0] = u;
        m.n_unbalances = 1;
        m
    }
    /// The same machine with no unbalance.
    pub fn without_unbalance(&self) -> Self {
        let mut m = *self;
        m.n_unbalances = 0;
        m
    }
    /// `true` when gravity or a spring preload is modelled: then the linear analyses linearise
    /// about the static equilibrium instead of the drawn configuration.
    pub fn has_static_load(&self) -> bool {
        self.gravity > T::zero() || self.springs().iter().any(|e| e.preload != T::zero())
    }
}

/// Validates the inertia tensor: finite, symmetric, positive definite, triangle inequalities.
pub fn validate_inertia(item: Item, field: &'static str, j: &[[f64; 3]; 3]) -> Result<()> {
    let mut scale: f64 = 0.0;
    for row in j {
        for &v in row {
            finite(item, field, v)?;
            if libm::fabs(v) > MAX_CONSTANT {
                return Err(ModelError::new(item, field, ErrorKind::ConstantTooLarge, v));
            }
            scale = scale.max(libm::fabs(v));
        }
    }
    let tol = 1e-12 * scale.max(f64::MIN_POSITIVE);
    // (j[i][k], j[k][i]) row by row
    for (row, col) in j.iter().zip(transpose3(j).iter()) {
        for (&a, &b) in row.iter().zip(col.iter()) {
            if libm::fabs(a - b) > tol {
                return Err(ModelError::new(item, field, ErrorKind::NotSymmetric, a - b));
            }
        }
    }
    let m = mat3(j);
    let eig = nalgebra::SymmetricEigen::try_new(m, 1e-15, 200)
        .ok_or(ModelError::new(item, field, ErrorKind::NotPositiveDefinite, f64::NAN))?;
    let p = eig.eigenvalues;
    // Positive definite with margin: the symmetric QR deflates off-diagonals below 1e-15 of the
    // scale, so a principal moment near 1e-298 beside a product of inertia of 2e-16 passed as
    // positive while J (and M) were indefinite (found by fuzzing). A body whose smallest
    // principal moment is below 1e-9 of its largest is a line, not a tub; and the Cholesky
    // factor must exist.
    let p_max = p.iter().fold(0.0f64, |a, &v| a.max(v));
    for &v in p.iter() {
        if !(v > 1e-9 * p_max) {
            return Err(ModelError::new(item, field, ErrorKind::NotPositiveDefinite, v));
        }
    }
    if nalgebra::Cholesky::new(m).is_none() {
        return Err(ModelError::new(item, field, ErrorKind::NotPositiveDefinite, f64::NAN));
    }
    let (p0, p1, p2) = (p.x, p.y, p.z);
    let slack = 1e-9 * (p0 + p1 + p2);
    for (a, b, cc) in [(p0, p1, p2), (p1, p2, p0), (p2, p0, p1)] {
        if a > b + cc + slack {
            return Err(ModelError::new(item, field, ErrorKind::TriangleInequality, a - (b + cc)));
        }
    }
    Ok(())
}

/// Builds a validated [`Machine`] entry by entry. Every method validates what it is given and
/// names the field at fault; nothing panics.
#[derive(Clone, Debug)]
pub struct MachineBuilder<T: Real> {
    machine: Machine<T>,
    drum_radius: Option<f64>,
    drum_center_y: f64,
    drum_mass: f64,
    unbalance_mass: f64,
}

/// The transpose of a row-major 3×3 array.
fn transpose3(j: &[[f64; 3]; 3]) -> [[f64; 3]; 3] {
    let [[a, b, c], [d, e, f], [g, h, i]] = *j;
    [[a, d, g], [b, e, h], [c, f, i]]
}

/// A row-major 3×3 array as a matrix.
fn mat3(j: &[[f64; 3]; 3]) -> nalgebra::Matrix3<f64> {
    let [[a, b, c], [d, e, f], [g, h, i]] = *j;
    nalgebra::Matrix3::new(a, b, c, d, e, f, g, h, i)
}

fn to_vec3<T: Real>(v: [f64; 3]) -> Vec3<T> {
    Vec3::new(c(v[0]), c(v[1]), c(v[2]))
}

impl<T: Real> MachineBuilder<T> {
    /// Starts a machine from its tub and drum.
    pub fn new(tub: &TubSpec, drum: &DrumSpec) -> Result<Self> {
        positive(Item::Tub, "mass", tub.mass)?;
        validate_inertia(Item::Tub, "inertia", &tub.inertia)?;
        non_negative(Item::Drum, "mass", drum.mass)?;
        non_negative(Item::Drum, "inertia.transverse", drum.transverse_inertia)?;
        non_negative(Item::Drum, "inertia.polar", drum.polar_inertia)?;
        length(Item::Drum, "axis", drum.axis[0])?;
        length(Item::Drum, "axis", drum.axis[1])?;
        length(Item::Drum, "center", drum.center)?;
        if let Some(r) = drum.radius {
            positive(Item::Drum, "radius", r)?;
        }
        let zero_elem = Element {
            attach: Vec3::zeros(),
            tensor: Mat3::zeros(),
            transfer: Matrix3x6::zeros(),
            form: Form::Components,
            direction: Vec3::zeros(),
            axial: T::zero(),
            lateral: T::zero(),
            components: Vec3::zeros(),
            length: None,
            preload: T::zero(),
            friction: None,
        };
        let zero_stop =
            Stop { attach: Vec3::zeros(), clearance: T::one(), normal: None, stiffness: T::zero(), damping: T::zero() };
        let zero_unb = Unbalance { amount: T::zero(), axial: T::zero(), phase: T::zero(), mass: None };
        let machine = Machine {
            tub_mass: c(tub.mass),
            tub_inertia: mat3(&tub.inertia).map(c),
            drum_mass: c(drum.mass),
            drum_transverse_inertia: c(drum.transverse_inertia),
            drum_polar_inertia: c(drum.polar_inertia),
            drum_center: Vec3::new(c(drum.axis[0]), c(drum.center), c(drum.axis[1])),
            unbalances: [zero_unb; MAX_UNBALANCES],
            n_unbalances: 0,
            springs: [zero_elem; MAX_SPRINGS],
            n_springs: 0,
            dampers: [zero_elem; MAX_DAMPERS],
            n_dampers: 0,
            probes: [Vec3::zeros(); MAX_PROBES],
            n_probes: 0,
            stops: [zero_stop; MAX_STOPS],
            n_stops: 0,
            gravity: T::zero(),
            equilibrium: None,
            friction_state: crate::describing::FrictionState::Slipping,
        };
        Ok(MachineBuilder {
            machine,
            drum_radius: drum.radius,
            drum_center_y: drum.center,
            drum_mass: drum.mass,
            unbalance_mass: 0.0,
        })
    }

    /// Adds an unbalance; `amount`, or `mass` and `radius` (exactly one of the two forms).
    pub fn add_unbalance(&mut self, u: &UnbalanceSpec) -> Result<&mut Self> {
        let i = self.machine.n_unbalances;
        let item = Item::Unbalance(i as u16);
        if i >= MAX_UNBALANCES {
            return Err(ModelError::new(item, "amount", ErrorKind::TooMany(MAX_UNBALANCES), f64::NAN));
        }
        let amount = match (u.amount, u.mass, u.radius) {
            (Some(a), None, None) => non_negative(item, "amount", a)?,
            (None, Some(m), Some(r)) => {
                let m = non_negative(item, "mass", m)?;
                let r = non_negative(item, "radius", r)?;
                if let Some(rd) = self.drum_radius {
                    if r > rd {
                        return Err(ModelError::new(item, "radius", ErrorKind::OutOfRange, r));
                    }
                }
                m * r
            }
            (None, Some(_), None) => return Err(ModelError::new(item, "radius", ErrorKind::Missing, f64::NAN)),
            (None, None, Some(_)) => return Err(ModelError::new(item, "mass", ErrorKind::Missing, f64::NAN)),
            (None, None, None) => return Err(ModelError::new(item, "amount", ErrorKind::Missing, f64::NAN)),
            (Some(_), _, _) => return Err(ModelError::new(item, "amount", ErrorKind::NotAllowedHere, f64::NAN)),
        };
        let axial = length(item, "axial", u.axial.unwrap_or(self.drum_center_y))?;
        let phase = finite(item, "phase_deg", u.phase_deg)?.to_radians();
        if let Some(m) = u.mass {
            self.unbalance_mass += m;
            if self.unbalance_mass > self.drum_mass * (1.0 + 1e-12) {
                // the unbalance masses are part of the drum's: Σμₖ ≤ m₂
                return Err(ModelError::new(item, "mass", ErrorKind::OutOfRange, m));
            }
        }
        if let Some(slot) = self.machine.unbalances.get_mut(i) {
            *slot = Unbalance { amount: c(amount), axial: c(axial), phase: c(phase), mass: u.mass.map(c) };
        }
        self.machine.n_unbalances += 1;
        Ok(self)
    }

    /// Adds a spring (`kind = Spring`) or a damper (`kind = Damper`).
    pub fn add_element(&mut self, spec: &ElementSpec, kind: ElementKind) -> Result<&mut Self> {
        self.add_element_with(spec, kind, None)
    }

    /// Adds a friction damper (docs/theory.md, "Friction dampers"): `damping` is then optional (the
    /// dashpot beside the slider-and-mount chain, default 0), and the damper needs an axis and a
    /// drawn length (`anchor`, or `angle_deg` with `length`).
    pub fn add_friction_damper(&mut self, spec: &ElementSpec, friction: &FrictionSpec) -> Result<&mut Self> {
        let (spec, fr) = crate::element::friction_damper(spec, friction, self.machine.n_dampers as u16)?;
        self.add_element_with(&spec, ElementKind::Damper, Some(fr))
    }

    fn add_element_with(&mut self, spec: &ElementSpec, kind: ElementKind, fr: Option<Friction<f64>>) -> Result<&mut Self> {
        let (list, n, cap) = match kind {
            ElementKind::Spring => (&mut self.machine.springs[..], &mut self.machine.n_springs, MAX_SPRINGS),
            ElementKind::Damper => (&mut self.machine.dampers[..], &mut self.machine.n_dampers, MAX_DAMPERS),
        };
        let item = kind.item(*n as u16);
        if *n >= cap {
            return Err(ModelError::new(item, "attach", ErrorKind::TooMany(cap), f64::NAN));
        }
        let t = crate::element::element_tensor(spec, kind, *n as u16)?;
        let g = element_geometry(spec, kind, *n as u16)?;
        let attach = to_vec3(spec.attach);
        if let Some(slot) = list.get_mut(*n) {
            *slot = Element {
                attach,
                tensor: mat3(&t).map(c),
                transfer: crate::assembly::point_transfer(&attach),
                form: g.form,
                direction: to_vec3(g.direction),
                axial: c(g.axial),
                lateral: c(g.lateral),
                components: to_vec3(g.components),
                length: g.length.map(c),
                preload: c(g.preload),
                friction: fr.map(|f| Friction { force: c(f.force), mount_stiffness: f.mount_stiffness.map(c) }),
            };
        }
        *n += 1;
        Ok(self)
    }

    /// Adds a spring.
    pub fn add_spring(&mut self, spec: &ElementSpec) -> Result<&mut Self> {
        self.add_element(spec, ElementKind::Spring)
    }

    /// Adds a damper.
    pub fn add_damper(&mut self, spec: &ElementSpec) -> Result<&mut Self> {
        self.add_element(spec, ElementKind::Damper)
    }

    /// Adds a probe point (m, tub axes).
    pub fn add_probe(&mut self, point: [f64; 3]) -> Result<&mut Self> {
        let i = self.machine.n_probes;
        let item = Item::Probe(i as u16);
        if i >= MAX_PROBES {
            return Err(ModelError::new(item, "point", ErrorKind::TooMany(MAX_PROBES), f64::NAN));
        }
        finite3(item, "point", point)?;
        if let Some(slot) = self.machine.probes.get_mut(i) {
            *slot = to_vec3(point);
        }
        self.machine.n_probes += 1;
        Ok(self)
    }

    /// Adds an end stop: `attach` finite, `clearance` > 0 (m), `direction` a non-zero vector
    /// (normalised here) or `None` for radial, `stiffness` > 0 (N/m), `damping` ≥ 0 (N·s/m).
    pub fn add_stop(&mut self, s: &StopSpec) -> Result<&mut Self> {
        let i = self.machine.n_stops;
        let item = Item::Stop(i as u16);
        if i >= MAX_STOPS {
            return Err(ModelError::new(item, "attach", ErrorKind::TooMany(MAX_STOPS), f64::NAN));
        }
        finite3(item, "attach", s.attach)?;
        length(item, "clearance", s.clearance)?;
        if !(s.clearance > 0.0) {
            return Err(ModelError::new(item, "clearance", ErrorKind::NonPositive, s.clearance));
        }
        positive(item, "stiffness", s.stiffness)?;
        non_negative(item, "damping", s.damping)?;
        let normal = match s.direction {
            None => None,
            Some(d) => {
                for v in d {
                    finite(item, "direction", v)?;
                }
                let n = libm::sqrt(d[0] * d[0] + d[1] * d[1] + d[2] * d[2]);
                if !(n > 1e-12) || !n.is_finite() {
                    return Err(ModelError::new(item, "direction", ErrorKind::ZeroDirection, n));
                }
                Some(to_vec3([d[0] / n, d[1] / n, d[2] / n]))
            }
        };
        if let Some(slot) = self.machine.stops.get_mut(i) {
            *slot = Stop {
                attach: to_vec3(s.attach),
                clearance: c(s.clearance),
                normal,
                stiffness: c(s.stiffness),
                damping: c(s.damping),
            };
        }
        self.machine.n_stops += 1;
        Ok(self)
    }

    /// Sets g, m/s² along −Z of the world (`[environment] gravity`; 0, the default, is the
    /// paper's model without gravity). At most 1000 m/s² (a centrifuge's test rig, not a planet).
    pub fn set_gravity(&mut self, g: f64) -> Result<&mut Self> {
        non_negative(Item::Environment, "gravity", g)?;
        if g > 1.0e3 {
            return Err(ModelError::new(Item::Environment, "gravity", ErrorKind::OutOfRange, g));
        }
        self.machine.gravity = c(g);
        Ok(self)
    }

    /// The validated machine. With gravity or a spring preload this finds the static equilibrium
    /// (docs/theory.md, "Gravity and large motion") and linearises about it; errors
    /// name a spring whose `length` is missing, a paper-projection element (no large-motion
    /// counterpart) and a layout with no stable equilibrium.
    pub fn build(&self) -> Result<Machine<T>> {
        let mut m = self.machine;
        if m.has_static_load() {
            crate::large_motion::require_static_geometry(&m)?;
            let eq = crate::large_motion::static_equilibrium(&m)?;
            crate::large_motion::apply_linearisation(&mut m, eq);
        }
        Ok(m)
    }
}
