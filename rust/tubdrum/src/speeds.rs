//! Drum speeds and speed grids, validated once: each analysis states the contract it needs by the
//! type it asks for, and every check and message lives here.
//!
//! - [`Speed`]: one drum speed ω, rad/s: finite, ≥ 0 (the drum spins about +Y) and at most
//!   [`MAX_SPEED`] (far above it ω⁴-sized products lose the suspension's digits).
//! - [`Speeds`]: a non-empty list of [`Speed`]s in any order (steady-state responses, sweeps).
//! - [`SpeedGrid`]: [`Speeds`] strictly ascending (Campbell tracking, peak search); with
//!   [`SpeedGrid::positive`] every speed is also > 0 (per-speed ratios such as a transmissibility).

use crate::error::{Error, Result};
pub use tubdrum_core::error::MAX_SPEED;

/// One validated drum speed, rad/s.
#[derive(Clone, Copy, Debug, PartialEq, PartialOrd)]
pub struct Speed(f64);

impl Speed {
    /// ω (rad/s) checked: finite, ≥ 0, ≤ [`MAX_SPEED`]; the error names `name`.
    pub fn new(name: &str, omega: f64) -> Result<Self> {
        if !omega.is_finite() {
            return Err(Error::argument(name, format!("must be a finite number of rad/s (got {omega:?})")));
        }
        if omega < 0.0 {
            return Err(Error::argument(name, format!("must be >= 0 rad/s: the drum spins about +Y (got {omega:?})")));
        }
        if omega > MAX_SPEED {
            return Err(Error::argument(
                name,
                format!("must be at most {MAX_SPEED:e} rad/s ({:.0} rpm), the validated range (got {omega:?})", MAX_SPEED * 30.0 / std::f64::consts::PI),
            ));
        }
        Ok(Speed(omega))
    }

    /// ω, rad/s.
    pub fn get(self) -> f64 {
        self.0
    }
}

/// A validated, non-empty list of drum speeds (rad/s), any order.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Speeds<'a>(&'a [f64]);

impl<'a> Speeds<'a> {
    /// Every entry a [`Speed`] (errors name `name[i]`), at least one.
    pub fn new(name: &str, speeds: &'a [f64]) -> Result<Self> {
        if speeds.is_empty() {
            return Err(Error::argument(name, "must hold at least one speed (rad/s)"));
        }
        for (i, &w) in speeds.iter().enumerate() {
            Speed::new(&format!("{name}[{i}]"), w)?;
        }
        Ok(Speeds(speeds))
    }

    /// The speeds, rad/s.
    pub fn as_slice(&self) -> &'a [f64] {
        self.0
    }
}

/// A validated speed grid: [`Speeds`], strictly ascending.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct SpeedGrid<'a>(&'a [f64]);

impl<'a> SpeedGrid<'a> {
    /// [`Speeds::new`] and strictly ascending.
    pub fn new(name: &str, speeds: &'a [f64]) -> Result<Self> {
        let s = Speeds::new(name, speeds)?.as_slice();
        for (i, pair) in s.windows(2).enumerate() {
            if let [a, b] = pair {
                if b <= a {
                    return Err(Error::argument(
                        name,
                        format!("must be strictly ascending ({name}[{}] = {b} is not above {name}[{i}] = {a})", i + 1),
                    ));
                }
            }
        }
        Ok(SpeedGrid(s))
    }

    /// [`SpeedGrid::new`] with every speed > 0.
    pub fn positive(name: &str, speeds: &'a [f64]) -> Result<Self> {
        let g = SpeedGrid::new(name, speeds)?;
        if let Some(&w) = g.0.first() {
            if !(w > 0.0) {
                return Err(Error::argument(format!("{name}[0]"), format!("must be > 0 rad/s here (got {w:?})")));
            }
        }
        Ok(g)
    }

    /// The speeds, rad/s, ascending.
    pub fn as_slice(&self) -> &'a [f64] {
        self.0
    }
}

#[cfg(test)]
#[allow(clippy::unwrap_used)]
mod tests {
    use super::*;

    #[test]
    fn contracts() {
        assert!(Speed::new("w", 0.0).is_ok() && Speed::new("w", MAX_SPEED).is_ok());
        for bad in [f64::NAN, f64::INFINITY, -1e-300, MAX_SPEED * (1.0 + 1e-15) + 1e-9] {
            assert!(Speed::new("w", bad).is_err(), "{bad}");
        }
        assert!(Speeds::new("s", &[]).is_err());
        assert!(Speeds::new("s", &[3.0, 1.0]).is_ok());
        let e = Speeds::new("s", &[1.0, f64::NAN]).unwrap_err().to_string();
        assert!(e.contains("s[1]"), "{e}");
        assert!(SpeedGrid::new("s", &[3.0, 1.0]).is_err());
        assert!(SpeedGrid::new("s", &[1.0, 1.0]).is_err());
        assert!(SpeedGrid::new("s", &[0.0, 1.0]).is_ok());
        assert!(SpeedGrid::positive("s", &[0.0, 1.0]).is_err());
        assert!(SpeedGrid::positive("s", &[0.5, 1.0]).is_ok());
    }
}
