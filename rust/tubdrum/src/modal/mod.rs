//! Modal analysis: gyroscopic modes, Campbell diagram, critical speeds, connectivity
//! (docs/theory.md, "Modal analysis and whirl").
//!
//! - Damped gyroscopic modes at speed ω: (λ²·M + λ·(G(ω) + D) + A)·φ = 0, solved in its 12×12
//!   state-space form. Reported: the modes with Im λ > 0, ascending |λ|; f_d = Im λ/2π (Hz),
//!   |λ|/2π (Hz), ζ = −Re λ/|λ|, the shape φ (φᴴ·M·φ = 1), the whirl sense, the kinetic-energy
//!   share per coordinate. Real eigenvalues (overdamped pairs, divergence) and zero eigenvalues
//!   (rigid-body motion) are listed apart; Re λ > 0 is reported as unstable, never dropped.
//! - Campbell diagram: the modes over a speed grid, branches tracked by the mass-weighted MAC
//!   between neighbouring speeds; critical speeds are roots of f_d,branch(ω) = k·ω/2π found by
//!   bracketing on the grid and Brent refinement on the tracked branch.
//! - Undamped critical speeds (cross-check): A·φ = Ω²·(M − i·(J_p/k)·(E₅₃ − E₃₅))·φ, ω = Ω/k.
//! - Connectivity: spread f_max/f_min, purity, c_ij = |Â_ij|/√(Â_ii·Â_jj), Â = M^{-1/2}·A·M^{-1/2},
//!   and the physical terms behind each significant c_ij.


mod campbell;
mod connectivity;
mod critical;
mod modes;

pub use campbell::*;
pub use connectivity::*;
pub use critical::*;
pub use modes::*;


/// |whirl index| below which a mode's orbit counts as a straight line ("none"): less than 1 % of
/// its kinetic energy is in circular whirl about Y.
pub const WHIRL_TOLERANCE: f64 = 1e-2;
/// |λ| ≤ tolerance·max|λ| counts as a zero eigenvalue (rigid-body motion). A defective zero
/// eigenvalue is only computed to about √ε·‖S‖, hence the loose value.
pub const ZERO_TOLERANCE: f64 = 1e-6;
/// |Im λ| ≤ tolerance·|λ| counts as a real eigenvalue (an overdamped mode).
pub const REAL_TOLERANCE: f64 = 1e-12;
/// Eigenvalues closer than tolerance·|λ| share one null space (a cluster gets distinct shapes).
pub const CLUSTER_TOLERANCE: f64 = 1e-8;
/// Re λ > tolerance·|λ| counts as unstable. Below it Re λ is rounding noise (an undamped
/// gyroscopic system has Re λ = 0 exactly but computes to ±1e-16·|λ|); ζ is still reported.
pub const STABILITY_TOLERANCE: f64 = 1e-10;
/// Relative tolerance of the critical-speed refinement (bracket width / ω).
pub const CRITICAL_SPEED_RTOL: f64 = 1e-12;

