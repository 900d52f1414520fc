//! One-dimensional searches that refine a curve sampled on a speed grid between grid speeds
//! (the audit's peaks, the walking margins' minima and first crossings).

use crate::error::Result;

/// Golden-section search for the minimum of `f` on [a, b] (f unimodal there). Before each of at
/// most `steps` bracket reductions it stops when `stop(a, b, f₁, f₂)` holds (the bracket and the
/// values at its two interior points). Returns those points and values, [(x₁, f₁), (x₂, f₂)],
/// x₁ < x₂; the smaller value is the minimum found.
pub fn golden_min<F, S>(mut a: f64, mut b: f64, steps: usize, f: F, stop: S) -> Result<[(f64, f64); 2]>
where
    F: Fn(f64) -> Result<f64>,
    S: Fn(f64, f64, f64, f64) -> bool,
{
    // the golden ratio's conjugate, (√5 − 1)/2
    let golden = 0.5 * (5f64.sqrt() - 1.0);
    let mut x1 = b - golden * (b - a);
    let mut x2 = a + golden * (b - a);
    let (mut f1, mut f2) = (f(x1)?, f(x2)?);
    for _ in 0..steps {
        if stop(a, b, f1, f2) {
            break;
        }
        if f1 < f2 {
            b = x2;
            x2 = x1;
            f2 = f1;
            x1 = b - golden * (b - a);
            f1 = f(x1)?;
        } else {
            a = x1;
            x1 = x2;
            f1 = f2;
            x2 = a + golden * (b - a);
            f2 = f(x2)?;
        }
    }
    Ok([(x1, f1), (x2, f2)])
}

/// The maximum of `f` on [a, b] by [`golden_min`] of −f (`stop` sees the bracket only): (x, f(x)).
pub fn golden_max<F, S>(a: f64, b: f64, steps: usize, f: F, stop: S) -> Result<(f64, f64)>
where
    F: Fn(f64) -> Result<f64>,
    S: Fn(f64, f64) -> bool,
{
    let [(x1, g1), (x2, g2)] = golden_min(a, b, steps, |x| f(x).map(|v| -v), |a, b, _, _| stop(a, b))?;
    Ok(if g1 < g2 { (x1, -g1) } else { (x2, -g2) })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn finds_the_extremes_of_a_parabola() {
        let [(x1, f1), (x2, f2)] = golden_min(0.0, 4.0, 200, |x| Ok((x - 1.3) * (x - 1.3) + 2.0), |a, b, _, _| b - a <= 1e-12).unwrap_or_default();
        let x = if f1 < f2 { x1 } else { x2 };
        assert!((x - 1.3).abs() < 1e-6 && (f1.min(f2) - 2.0).abs() < 1e-12);
        let (x, v) = golden_max(0.0, 4.0, 200, |x| Ok(5.0 - (x - 3.1) * (x - 3.1)), |a, b| b - a <= 1e-12).unwrap_or_default();
        assert!((x - 3.1).abs() < 1e-6 && (v - 5.0).abs() < 1e-12);
    }
}
