//! Eigenvalues of a small dense real matrix (the 12×12 state matrix of the quadratic problem):
//! Householder reduction to upper Hessenberg form, then the Francis implicit double-shift QR
//! iteration with deflation, eigenvalues only (no Q, no Schur vectors), no heap.
//!
//! The iteration follows LAPACK's `dlahqr` with `wantt = wantz = false`: only the active window
//! is transformed, the Ahues–Kressner deflation test, two-consecutive-small-subdiagonal starts,
//! exceptional shifts every 10 iterations without deflation, and 2×2 blocks split by the `dlanv2`
//! standardisation (so complex pairs come out as exact conjugates and a nearly real pair is
//! resolved stably). Every loop is bounded: at most [`max_iterations`] QR sweeps per deflation,
//! after which [`ErrorKind::NoConvergence`] is returned. Non-finite input is rejected before
//! any work ([`ErrorKind::NonFinite`]); the routine never panics.
//!
//! Cost for N = 12: about (10/3)·N³ flops for the reduction and 2–4 sweeps per eigenvalue pair
//! on a shrinking window, typically 2–3 µs in f64, against ~10 µs for nalgebra's `Schur`
//! (which always accumulates Q).

// Dense numeric kernel on fixed [[T; N]; N] arrays: every index is a loop counter or an
// active-window bound with l ≤ k ≤ iu < N (k ± 1, k + 2 only where the window holds them), never a
// value; non-finite input is refused first, and NaN arising later can only pick branches.
#![allow(clippy::indexing_slicing)]

use crate::error::{ErrorKind, Item, ModelError, Result};
use crate::{c, Complex, Real};

/// Most QR sweeps spent on one deflation of an N×N matrix before giving up: 30·max(10, N), as
/// LAPACK's `dlahqr`.
pub const fn max_iterations(n: usize) -> usize {
    30 * if n > 10 { n } else { 10 }
}

/// Exceptional shift every `KEXSH` sweeps without a deflation.
const KEXSH: usize = 10;

fn no_convergence() -> ModelError {
    ModelError::new(Item::System, "state_matrix", ErrorKind::NoConvergence, f64::NAN)
}

/// Machine constants of T: (unit roundoff·base, smallest normal number).
#[inline(always)]
fn constants<T: Real>() -> (T, T) {
    let eps = T::default_epsilon();
    // `default_epsilon` is the machine epsilon (2.2e-16 for f64, 1.2e-7 for f32).
    let safmin = if eps < c::<T>(1e-10) { c::<T>(f64::MIN_POSITIVE) } else { c::<T>(f32::MIN_POSITIVE as f64) };
    (eps, safmin)
}

#[inline(always)]
fn sign<T: Real>(a: T, b: T) -> T {
    // Fortran SIGN(a, b): |a| with the sign of b (b = −0 counts as negative, as in LAPACK).
    if b.is_sign_negative() {
        -a.abs()
    } else {
        a.abs()
    }
}

/// Reduces `a` in place to upper Hessenberg form by Householder reflections (Q is discarded;
/// entries below the subdiagonal are set to zero).
pub fn hessenberg<T: Real, const N: usize>(a: &mut [[T; N]; N]) {
    let zero = T::zero();
    for k in 0..N.saturating_sub(2) {
        // Reflector for x = a[k+1.., k].
        let mut scale = zero;
        for row in a.iter().skip(k + 1) {
            scale += row[k].abs();
        }
        if scale == zero {
            continue;
        }
        let mut v = [zero; N];
        let mut h = zero;
        for i in (k + 1)..N {
            v[i] = a[i][k] / scale;
            h += v[i] * v[i];
        }
        let alpha = v[k + 1];
        let g = -sign(h.sqrt(), alpha);
        // H = I − v·vᵀ/β with v = x − g·e₁ (scaled), β = h − alpha·g.
        let beta = h - alpha * g;
        v[k + 1] = alpha - g;
        if beta == zero {
            continue;
        }
        let inv_beta = T::one() / beta;
        // Left: rows k+1.., columns k.. (column k becomes (g·scale, 0, …)).
        for j in (k + 1)..N {
            let mut s = zero;
            for i in (k + 1)..N {
                s += v[i] * a[i][j];
            }
            let f = s * inv_beta;
            for i in (k + 1)..N {
                a[i][j] -= f * v[i];
            }
        }
        a[k + 1][k] = g * scale;
        for row in a.iter_mut().skip(k + 2) {
            row[k] = zero;
        }
        // Right: all rows, columns k+1...
        for row in a.iter_mut() {
            let mut s = zero;
            for j in (k + 1)..N {
                s += row[j] * v[j];
            }
            let f = s * inv_beta;
            for j in (k + 1)..N {
                row[j] -= f * v[j];
            }
        }
    }
}

/// The eigenvalues of the standardised real 2×2 block [[a, b], [cc, d]] (LAPACK `dlanv2`,
/// eigenvalue part): ((rt1r, rt1i), (rt2r, rt2i)); a complex pair has rt2 = conj(rt1).
fn lanv2<T: Real>(mut a: T, mut b: T, mut cc: T, mut d: T) -> (Complex<T>, Complex<T>) {
    let zero = T::zero();
    let one = T::one();
    let half = c::<T>(0.5);
    let (eps, safmin) = constants::<T>();
    let multpl = c::<T>(4.0);
    // Power-of-two-ish rescaling bounds for the (rare) extreme case.
    let safmn2 = (safmin / eps).sqrt();
    let safmx2 = one / safmn2;
    if cc == zero {
    } else if b == zero {
        core::mem::swap(&mut a, &mut d);
        b = -cc;
        cc = zero;
    } else if (a - d) == zero && sign(one, b) != sign(one, cc) {
    } else {
        let temp = a - d;
        let mut p = half * temp;
        let bcmax = b.abs().max(cc.abs());
        let bcmis = b.abs().min(cc.abs()) * sign(one, b) * sign(one, cc);
        let scale = p.abs().max(bcmax);
        let mut z = (p / scale) * p + (bcmax / scale) * bcmis;
        if z >= multpl * eps {
            // Real eigenvalues.
            z = p + sign(scale.sqrt() * z.sqrt(), p);
            a = d + z;
            d -= (bcmax / z) * bcmis;
            b -= cc;
            cc = zero;
        } else {
            // Complex or nearly equal real eigenvalues: make the diagonal equal.
            let mut sigma = b + cc;
            let mut temp = temp;
            for _ in 0..20 {
                let scale = temp.abs().max(sigma.abs());
                if scale >= safmx2 {
                    sigma *= safmn2;
                    temp *= safmn2;
                } else if scale <= safmn2 {
                    sigma *= safmx2;
                    temp *= safmx2;
                } else {
                    break;
                }
            }
            p = half * temp;
            let tau = hypot2(sigma, temp);
            let cs = (half * (one + sigma.abs() / tau)).sqrt();
            let sn = -(p / (tau * cs)) * sign(one, sigma);
            let aa = a * cs + b * sn;
            let bb = -a * sn + b * cs;
            let cc1 = cc * cs + d * sn;
            let dd = -cc * sn + d * cs;
            b = bb * cs + dd * sn;
            cc = -aa * sn + cc1 * cs;
            let temp = half * ((aa * cs + cc1 * sn) + (-bb * sn + dd * cs));
            a = temp;
            d = temp;
            if cc != zero {
                if b != zero {
                    if sign(one, b) == sign(one, cc) {
                        // Real eigenvalues.
                        let sab = b.abs().sqrt();
                        let sac = cc.abs().sqrt();
                        let p = sign(sab * sac, cc);
                        a = temp + p;
                        d = temp - p;
                        b -= cc;
                        cc = zero;
                    }
                } else {
                    b = -cc;
                    cc = zero;
                }
            }
        }
    }
    if cc == zero {
        (Complex::new(a, zero), Complex::new(d, zero))
    } else {
        let im = b.abs().sqrt() * cc.abs().sqrt();
        (Complex::new(a, im), Complex::new(d, -im))
    }
}

/// √(a² + b²) without the cost of a library `hypot` (a software routine on many targets): the
/// direct formula when the squares can neither overflow nor underflow, else scaled.
#[inline(always)]
fn hypot2<T: Real>(a: T, b: T) -> T {
    let (aa, bb) = (a.abs(), b.abs());
    let big = if aa > bb { aa } else { bb };
    // 2^±480 for f64 is well inside the range; for f32 the bounds are 2^±60.
    let (lo, hi) = if T::default_epsilon() < c::<T>(1e-10) { (c::<T>(1e-140), c::<T>(1e140)) } else { (c::<T>(1e-17), c::<T>(1e17)) };
    if big > lo && big < hi {
        (a * a + b * b).sqrt()
    } else if big == T::zero() || !big.is_finite() {
        aa + bb
    } else {
        let sa = aa / big;
        let sb = bb / big;
        big * (sa * sa + sb * sb).sqrt()
    }
}

/// Householder reflector of (alpha, x) (LAPACK `dlarfg` for n ≤ 3): returns (beta, tau, v) with
/// (I − tau·[1; v]·[1; v]ᵀ)·[alpha; x] = [beta; 0]. On the critical path of the bulge chase,
/// so one square root and one division where the squares are safely in range.
#[inline(always)]
fn larfg3<T: Real>(alpha: T, x1: T, x2: T) -> (T, T, T, T) {
    let zero = T::zero();
    if x1 == zero && x2 == zero {
        return (alpha, zero, zero, zero);
    }
    let mut big = alpha.abs().max(x1.abs()).max(x2.abs());
    let f64_like = T::default_epsilon() < c::<T>(1e-10);
    let (lo, hi, up) = if f64_like { (c::<T>(1e-70), c::<T>(1e70), c::<T>(1e70)) } else { (c::<T>(1e-9), c::<T>(1e9), c::<T>(1e9)) };
    // tau and v are invariant under scaling the vector; only beta scales. Bring the entries into
    // range (at most 8 steps: denormals, huge values; non-finite input stays non-finite and is
    // reported by the caller).
    let (mut a, mut b, mut cc, mut back) = (alpha, x1, x2, T::one());
    for _ in 0..8 {
        if big < lo {
            a *= up;
            b *= up;
            cc *= up;
            big *= up;
            back /= up;
        } else if big >= hi {
            a /= up;
            b /= up;
            cc /= up;
            big /= up;
            back *= up;
        } else {
            break;
        }
    }
    let beta = -sign((a * a + b * b + cc * cc).sqrt(), a);
    let d = a - beta;
    // tau = (beta − a)/beta and 1/(a − beta) from one reciprocal.
    let r = T::one() / (beta * d);
    let f = beta * r;
    (beta * back, -(d * d) * r, b * f, cc * f)
}

/// The eigenvalues of the upper Hessenberg matrix `h` (destroyed), in the order they deflate
/// from the bottom (index i holds the eigenvalue that settled in position i). Complex pairs are
/// exact conjugates, positive imaginary part first. At most [`max_iterations`]`(N)` sweeps per
/// deflation, else [`ErrorKind::NoConvergence`].
pub fn hessenberg_eigenvalues<T: Real, const N: usize>(h: &mut [[T; N]; N]) -> Result<[Complex<T>; N]> {
    hessenberg_eigenvalues_counted(h).map(|(w, _)| w)
}

/// [`hessenberg_eigenvalues`] that also returns the number of double-shift QR sweeps done.
pub fn hessenberg_eigenvalues_counted<T: Real, const N: usize>(h: &mut [[T; N]; N]) -> Result<([Complex<T>; N], usize)> {
    let mut sweeps = 0usize;
    let zero = T::zero();
    let czero = Complex::new(zero, zero);
    let mut w = [czero; N];
    if N == 0 {
        return Ok((w, 0));
    }
    if N == 1 {
        if !h[0][0].is_finite() {
            return Err(ModelError::new(Item::System, "state_matrix", ErrorKind::NonFinite, f64::NAN));
        }
        w[0] = Complex::new(h[0][0], zero);
        return Ok((w, 0));
    }
    let (eps, safmin) = constants::<T>();
    let ulp = eps;
    let smlnum = safmin * (c::<T>(N as f64) / ulp);
    let dat1 = c::<T>(0.75);
    let dat2 = c::<T>(-0.4375);
    // Clear out the trash below the subdiagonal.
    for j in 0..N.saturating_sub(2) {
        h[j + 2][j] = zero;
        if j + 3 < N {
            h[j + 3][j] = zero;
        }
    }
    let mut hmax = zero;
    for row in h.iter() {
        for v in row.iter() {
            if !v.is_finite() {
                return Err(ModelError::new(Item::System, "state_matrix", ErrorKind::NonFinite, f64::NAN));
            }
            hmax = hmax.max(v.abs());
        }
    }
    let tiny = ulp * ulp * hmax;
    let itmax = max_iterations(N);
    let mut kdefl = 0usize;
    // i: last row of the active block (inclusive), 0-based; the loop ends when i < 0.
    let mut i = N as isize - 1;
    while i >= 0 {
        let iu = i as usize;
        let mut l = 0usize;
        let mut converged = false;
        for _its in 0..=itmax {
            // Look for a single small subdiagonal element.
            let mut k = iu;
            while k > l {
                let hk = h[k][k - 1].abs();
                // Negligible in absolute terms: a perturbation of ulp²·‖H‖ is far below the
                // rounding already committed. (The relative tests below alone would wait for
                // underflow when the diagonal is ~0, as for undamped gyroscopic matrices.)
                if hk <= smlnum || hk <= tiny {
                    break;
                }
                let mut tst = h[k - 1][k - 1].abs() + h[k][k].abs();
                if tst == zero {
                    if k >= 2 {
                        tst += h[k - 1][k - 2].abs();
                    }
                    if k + 1 < N {
                        tst += h[k + 1][k].abs();
                    }
                }
                if hk <= ulp * tst {
                    let ab = hk.max(h[k - 1][k].abs());
                    let ba = hk.min(h[k - 1][k].abs());
                    let aa = h[k][k].abs().max((h[k - 1][k - 1] - h[k][k]).abs());
                    let bb = h[k][k].abs().min((h[k - 1][k - 1] - h[k][k]).abs());
                    let s = aa + ab;
                    if ba * (ab / s) <= smlnum.max(ulp * (bb * (aa / s))) {
                        break;
                    }
                }
                k -= 1;
            }
            l = k;
            if l > 0 {
                h[l][l - 1] = zero;
            }
            if l + 1 >= iu {
                converged = true;
                break;
            }
            kdefl += 1;
            sweeps += 1;
            // Shifts.
            let (mut h11, mut h12, mut h21, mut h22);
            if kdefl % (2 * KEXSH) == 0 {
                let s = h[iu][iu - 1].abs() + h[iu - 1][iu - 2].abs();
                h11 = dat1 * s + h[iu][iu];
                h12 = dat2 * s;
                h21 = s;
                h22 = h11;
            } else if kdefl % KEXSH == 0 {
                let s = h[l + 1][l].abs() + h[l + 2][l + 1].abs();
                h11 = dat1 * s + h[l][l];
                h12 = dat2 * s;
                h21 = s;
                h22 = h11;
            } else {
                h11 = h[iu - 1][iu - 1];
                h21 = h[iu][iu - 1];
                h12 = h[iu - 1][iu];
                h22 = h[iu][iu];
            }
            let s = h11.abs() + h12.abs() + h21.abs() + h22.abs();
            let (rt1r, rt1i, rt2r, rt2i);
            if s == zero {
                rt1r = zero;
                rt1i = zero;
                rt2r = zero;
                rt2i = zero;
            } else {
                h11 /= s;
                h21 /= s;
                h12 /= s;
                h22 /= s;
                let tr = (h11 + h22) * c::<T>(0.5);
                let det = (h11 - tr) * (h22 - tr) - h12 * h21;
                let rtdisc = det.abs().sqrt();
                if det >= zero {
                    rt1r = tr * s;
                    rt2r = rt1r;
                    rt1i = rtdisc * s;
                    rt2i = -rt1i;
                } else {
                    let a = tr + rtdisc;
                    let b = tr - rtdisc;
                    let r = if (a - h22).abs() <= (b - h22).abs() { a * s } else { b * s };
                    rt1r = r;
                    rt2r = r;
                    rt1i = zero;
                    rt2i = zero;
                }
            }
            // Look for two consecutive small subdiagonal elements.
            let mut m = iu - 2;
            let mut v = [zero; 3];
            loop {
                let h21s = h[m + 1][m];
                let s = (h[m][m] - rt2r).abs() + rt2i.abs() + h21s.abs();
                let h21s = h21s / s;
                v[0] = h21s * h[m][m + 1] + (h[m][m] - rt1r) * ((h[m][m] - rt2r) / s) - rt1i * (rt2i / s);
                v[1] = h21s * (h[m][m] + h[m + 1][m + 1] - rt1r - rt2r);
                v[2] = h21s * h[m + 2][m + 1];
                let s = v[0].abs() + v[1].abs() + v[2].abs();
                v[0] /= s;
                v[1] /= s;
                v[2] /= s;
                if m == l {
                    break;
                }
                let h00 = h[m][m - 1].abs() * (v[1].abs() + v[2].abs());
                let h01 = ulp * v[0].abs() * (h[m - 1][m - 1].abs() + h[m][m].abs() + h[m + 1][m + 1].abs());
                if h00 <= h01 {
                    break;
                }
                m -= 1;
            }
            // Double-shift QR sweep on the active window l..=iu.
            for k in m..iu {
                let nr = if iu - k + 1 < 3 { iu - k + 1 } else { 3 };
                if k > m {
                    v[0] = h[k][k - 1];
                    v[1] = h[k + 1][k - 1];
                    v[2] = if nr == 3 { h[k + 2][k - 1] } else { zero };
                }
                let (beta, t1, v2, v3) = larfg3(v[0], v[1], if nr == 3 { v[2] } else { zero });
                if k > m {
                    h[k][k - 1] = beta;
                    h[k + 1][k - 1] = zero;
                    if k + 1 < iu {
                        h[k + 2][k - 1] = zero;
                    }
                } else if m > l {
                    h[k][k - 1] *= T::one() - t1;
                }
                let t2 = t1 * v2;
                if nr == 3 {
                    let t3 = t1 * v3;
                    for j in k..=iu {
                        let sum = h[k][j] + v2 * h[k + 1][j] + v3 * h[k + 2][j];
                        h[k][j] -= sum * t1;
                        h[k + 1][j] -= sum * t2;
                        h[k + 2][j] -= sum * t3;
                    }
                    let jmax = if k + 3 < iu { k + 3 } else { iu };
                    for row in h.iter_mut().take(jmax + 1).skip(l) {
                        let sum = row[k] + v2 * row[k + 1] + v3 * row[k + 2];
                        row[k] -= sum * t1;
                        row[k + 1] -= sum * t2;
                        row[k + 2] -= sum * t3;
                    }
                } else {
                    for j in k..=iu {
                        let sum = h[k][j] + v2 * h[k + 1][j];
                        h[k][j] -= sum * t1;
                        h[k + 1][j] -= sum * t2;
                    }
                    for row in h.iter_mut().take(iu + 1).skip(l) {
                        let sum = row[k] + v2 * row[k + 1];
                        row[k] -= sum * t1;
                        row[k + 1] -= sum * t2;
                    }
                }
            }
        }
        if !converged {
            return Err(no_convergence());
        }
        if l == iu {
            w[iu] = Complex::new(h[iu][iu], zero);
        } else {
            // l == iu − 1: a 2×2 block.
            let (e1, e2) = lanv2(h[iu - 1][iu - 1], h[iu - 1][iu], h[iu][iu - 1], h[iu][iu]);
            w[iu - 1] = e1;
            w[iu] = e2;
        }
        for e in w[l..=iu].iter() {
            if !(e.re.is_finite() && e.im.is_finite()) {
                return Err(ModelError::new(Item::System, "state_matrix", ErrorKind::NonFinite, f64::NAN));
            }
        }
        kdefl = 0;
        i = l as isize - 1;
    }
    Ok((w, sweeps))
}

/// The N eigenvalues of the real N×N matrix `a` (row-major rows), unordered (the order in which
/// they deflate). Complex pairs are exact conjugates. Non-finite input is
/// [`ErrorKind::NonFinite`]; no convergence within [`max_iterations`] is
/// [`ErrorKind::NoConvergence`]. No balancing: scale the matrix beforehand if its rows and
/// columns differ by orders of magnitude (the balanced state matrix of
/// [`crate::modal::QuadraticPencil`] already is).
pub fn eigenvalues<T: Real, const N: usize>(a: &[[T; N]; N]) -> Result<[Complex<T>; N]> {
    for row in a.iter() {
        for v in row.iter() {
            if !v.is_finite() {
                return Err(ModelError::new(Item::System, "state_matrix", ErrorKind::NonFinite, f64::NAN));
            }
        }
    }
    let mut h = *a;
    hessenberg(&mut h);
    hessenberg_eigenvalues(&mut h)
}

/// [`eigenvalues`] of a nalgebra fixed-size matrix.
pub fn eigenvalues_of<T: Real, const N: usize>(a: &nalgebra::SMatrix<T, N, N>) -> Result<[Complex<T>; N]> {
    let zero = T::zero();
    let mut rows = [[zero; N]; N];
    for (i, row) in rows.iter_mut().enumerate() {
        for (j, v) in row.iter_mut().enumerate() {
            *v = a[(i, j)];
        }
    }
    eigenvalues(&rows)
}
