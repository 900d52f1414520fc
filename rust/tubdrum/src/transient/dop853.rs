//! Dormand–Prince 8(5,3) (DOP853: Hairer, Nørsett & Wanner, *Solving ODEs I*, §II.10, and the
//! authors' `dop853` code) on the first-order system z = [q; q̇], ż = [q̇; q̈(t, q, q̇)]: a
//! higher-order alternative to [`super::dopri`] for tight tolerances (`method="dop853"`).
//!
//! - Order 8: twelve stages per step, the last (f at the new point) reused as the next step's first.
//! - Error control: Hairer's combined estimate err = |h|·‖e₅‖² / √((‖e₅‖² + 0.01·‖e₃‖²)·n), with
//!   eᵢ = (Σⱼ Eⱼ·kⱼ)ᵢ / scᵢ, scᵢ = atolᵢ + rtol·max(|z₀ᵢ|, |z₁ᵢ|) (the same scale as dopri5); a step
//!   is accepted when err ≤ 1. Next step h/fac, fac = err^(1/8)/0.9 clamped to [1/6, 3] (dop853's
//!   defaults: no PI term).
//! - Dense output: the 7th-order continuous extension (three extra stages, computed only in steps
//!   that hold an output time), so values at `t_eval` keep the method's accuracy.
//! - The profile's knots are step boundaries, as in [`super::dopri`].

use super::dopri::Control;
use super::rhs::SecondOrder;
use super::Stats;
use crate::error::{Error, Result};
use nalgebra::SVector;
use tubdrum_core::Vec6;

type Z = SVector<f64, 12>;

// Hairer's DOP853 tableau (Hairer, Nørsett & Wanner, Solving ODEs I, §II.10; the coefficients of
// the authors' dop853 code): nodes C, stages A (rows 0–11 the step, row 12 = B, rows 13–15 the
// extra stages of the dense output), error weights E5 and E3, dense-output rows D.
const C1: f64 = 0.05260015195876773;
const C2: f64 = 0.0789002279381516;
const C3: f64 = 0.1183503419072274;
const C4: f64 = 0.2816496580927726;
const C5: f64 = 0.3333333333333333;
const C6: f64 = 0.25;
const C7: f64 = 0.3076923076923077;
const C8: f64 = 0.6512820512820513;
const C9: f64 = 0.6;
const C10: f64 = 0.8571428571428571;
const C11: f64 = 1.0;
const C13: f64 = 0.1;
const C14: f64 = 0.2;
const C15: f64 = 0.7777777777777778;
const A1_0: f64 = 0.05260015195876773;
const A2_0: f64 = 0.0197250569845379;
const A2_1: f64 = 0.0591751709536137;
const A3_0: f64 = 0.02958758547680685;
const A3_2: f64 = 0.08876275643042054;
const A4_0: f64 = 0.2413651341592667;
const A4_2: f64 = -0.8845494793282861;
const A4_3: f64 = 0.924834003261792;
const A5_0: f64 = 0.037037037037037035;
const A5_3: f64 = 0.17082860872947386;
const A5_4: f64 = 0.12546768756682242;
const A6_0: f64 = 0.037109375;
const A6_3: f64 = 0.17025221101954405;
const A6_4: f64 = 0.06021653898045596;
const A6_5: f64 = -0.017578125;
const A7_0: f64 = 0.03709200011850479;
const A7_3: f64 = 0.17038392571223998;
const A7_4: f64 = 0.10726203044637328;
const A7_5: f64 = -0.015319437748624402;
const A7_6: f64 = 0.008273789163814023;
const A8_0: f64 = 0.6241109587160757;
const A8_3: f64 = -3.3608926294469414;
const A8_4: f64 = -0.868219346841726;
const A8_5: f64 = 27.59209969944671;
const A8_6: f64 = 20.154067550477894;
const A8_7: f64 = -43.48988418106996;
const A9_0: f64 = 0.47766253643826434;
const A9_3: f64 = -2.4881146199716677;
const A9_4: f64 = -0.590290826836843;
const A9_5: f64 = 21.230051448181193;
const A9_6: f64 = 15.279233632882423;
const A9_7: f64 = -33.28821096898486;
const A9_8: f64 = -0.020331201708508627;
const A10_0: f64 = -0.9371424300859873;
const A10_3: f64 = 5.186372428844064;
const A10_4: f64 = 1.0914373489967295;
const A10_5: f64 = -8.149787010746927;
const A10_6: f64 = -18.52006565999696;
const A10_7: f64 = 22.739487099350505;
const A10_8: f64 = 2.4936055526796523;
const A10_9: f64 = -3.0467644718982196;
const A11_0: f64 = 2.273310147516538;
const A11_3: f64 = -10.53449546673725;
const A11_4: f64 = -2.0008720582248625;
const A11_5: f64 = -17.9589318631188;
const A11_6: f64 = 27.94888452941996;
const A11_7: f64 = -2.8589982771350235;
const A11_8: f64 = -8.87285693353063;
const A11_9: f64 = 12.360567175794303;
const A11_10: f64 = 0.6433927460157636;
const A12_0: f64 = 0.054293734116568765;
const A12_5: f64 = 4.450312892752409;
const A12_6: f64 = 1.8915178993145003;
const A12_7: f64 = -5.801203960010585;
const A12_8: f64 = 0.3111643669578199;
const A12_9: f64 = -0.1521609496625161;
const A12_10: f64 = 0.20136540080403034;
const A12_11: f64 = 0.04471061572777259;
const A13_0: f64 = 0.056167502283047954;
const A13_6: f64 = 0.25350021021662483;
const A13_7: f64 = -0.2462390374708025;
const A13_8: f64 = -0.12419142326381637;
const A13_9: f64 = 0.15329179827876568;
const A13_10: f64 = 0.00820105229563469;
const A13_11: f64 = 0.007567897660545699;
const A13_12: f64 = -0.008298;
const A14_0: f64 = 0.03183464816350214;
const A14_5: f64 = 0.028300909672366776;
const A14_6: f64 = 0.053541988307438566;
const A14_7: f64 = -0.05492374857139099;
const A14_10: f64 = -0.00010834732869724932;
const A14_11: f64 = 0.0003825710908356584;
const A14_12: f64 = -0.00034046500868740456;
const A14_13: f64 = 0.1413124436746325;
const A15_0: f64 = -0.42889630158379194;
const A15_5: f64 = -4.697621415361164;
const A15_6: f64 = 7.683421196062599;
const A15_7: f64 = 4.06898981839711;
const A15_8: f64 = 0.3567271874552811;
const A15_12: f64 = -0.0013990241651590145;
const A15_13: f64 = 2.9475147891527724;
const A15_14: f64 = -9.15095847217987;
const E5_0: f64 = 0.01312004499419488;
const E3_0: f64 = -0.18980075407240762;
const E5_5: f64 = -1.2251564463762044;
const E3_5: f64 = 4.450312892752409;
const E5_6: f64 = -0.4957589496572502;
const E3_6: f64 = 1.8915178993145003;
const E5_7: f64 = 1.6643771824549864;
const E3_7: f64 = -5.801203960010585;
const E5_8: f64 = -0.35032884874997366;
const E3_8: f64 = -0.4226823213237919;
const E5_9: f64 = 0.3341791187130175;
const E3_9: f64 = -0.1521609496625161;
const E5_10: f64 = 0.08192320648511571;
const E3_10: f64 = 0.20136540080403034;
const E5_11: f64 = -0.022355307863886294;
const E3_11: f64 = 0.02265179219836082;
const D0_0: f64 = -8.428938276109013;
const D0_5: f64 = 0.5667149535193777;
const D0_6: f64 = -3.0689499459498917;
const D0_7: f64 = 2.38466765651207;
const D0_8: f64 = 2.117034582445028;
const D0_9: f64 = -0.871391583777973;
const D0_10: f64 = 2.2404374302607883;
const D0_11: f64 = 0.6315787787694688;
const D0_12: f64 = -0.08899033645133331;
const D0_13: f64 = 18.148505520854727;
const D0_14: f64 = -9.194632392478356;
const D0_15: f64 = -4.436036387594894;
const D1_0: f64 = 10.427508642579134;
const D1_5: f64 = 242.28349177525817;
const D1_6: f64 = 165.20045171727028;
const D1_7: f64 = -374.5467547226902;
const D1_8: f64 = -22.113666853125306;
const D1_9: f64 = 7.733432668472264;
const D1_10: f64 = -30.674084731089398;
const D1_11: f64 = -9.332130526430229;
const D1_12: f64 = 15.697238121770845;
const D1_13: f64 = -31.139403219565178;
const D1_14: f64 = -9.35292435884448;
const D1_15: f64 = 35.81684148639408;
const D2_0: f64 = 19.985053242002433;
const D2_5: f64 = -387.0373087493518;
const D2_6: f64 = -189.17813819516758;
const D2_7: f64 = 527.8081592054236;
const D2_8: f64 = -11.57390253995963;
const D2_9: f64 = 6.8812326946963;
const D2_10: f64 = -1.0006050966910838;
const D2_11: f64 = 0.7777137798053443;
const D2_12: f64 = -2.778205752353508;
const D2_13: f64 = -60.19669523126412;
const D2_14: f64 = 84.32040550667716;
const D2_15: f64 = 11.99229113618279;
const D3_0: f64 = -25.69393346270375;
const D3_5: f64 = -154.18974869023643;
const D3_6: f64 = -231.5293791760455;
const D3_7: f64 = 357.6391179106141;
const D3_8: f64 = 93.40532418362432;
const D3_9: f64 = -37.45832313645163;
const D3_10: f64 = 104.0996495089623;
const D3_11: f64 = 29.8402934266605;
const D3_12: f64 = -43.53345659001114;
const D3_13: f64 = 96.32455395918828;
const D3_14: f64 = -39.17726167561544;
const D3_15: f64 = -149.72683625798564;

/// ż at t (`left`: the left limit of ω̇ at a knot, for the stages inside a step).
#[inline(always)]
fn f<R: SecondOrder>(rhs: &R, t: f64, z: &Z, left: bool) -> Z {
    let q: Vec6<f64> = z.fixed_rows::<6>(0).into_owned();
    let v: Vec6<f64> = z.fixed_rows::<6>(6).into_owned();
    let a = if left { rhs.accel_left(t, &q, &v) } else { rhs.accel(t, &q, &v) };
    let mut out = Z::zeros();
    out.fixed_rows_mut::<6>(0).copy_from(&v);
    out.fixed_rows_mut::<6>(6).copy_from(&a);
    out
}

/// Integrates from (0, z0) to `t_end` and calls `emit(i, t, z)` at every `t_eval` (sorted, in
/// [0, t_end]); `breaks` are the profile's knots (step boundaries).
#[allow(clippy::too_many_arguments)]
#[inline(always)]
pub fn integrate<R: SecondOrder, E: FnMut(usize, f64, &Z)>(
    rhs: &R,
    z0: Z,
    t_end: f64,
    breaks: &[f64],
    t_eval: &[f64],
    control: Control,
    max_steps: u64,
    emit: &mut E,
    cancel: crate::Cancel<'_>,
) -> Result<Stats> {
    let mut stats = Stats::default();
    let mut next = 0usize;
    while next < t_eval.len() && t_eval[next] <= 0.0 {
        emit(next, t_eval[next], &z0);
        next += 1;
    }
    let mut ends: Vec<f64> = breaks.iter().copied().filter(|&b| b > 0.0 && b < t_end).collect();
    ends.push(t_end);
    let mut t = 0.0;
    let mut z = z0;
    let mut h = match control {
        Control::Adaptive { h0, .. } => h0,
        Control::Fixed(h) => h,
    };
    for &tb in &ends {
        let mut k0 = f(rhs, t, &z, false);
        stats.n_rhs += 1;
        let mut last = false;
        while !last {
            if (stats.n_steps + stats.n_rejected) % super::CANCEL_EVERY == 0 {
                cancel.check()?;
            }
            if stats.n_steps + stats.n_rejected >= max_steps {
                return Err(Error::Resource(format!(
                    "the integration needed more than {max_steps} steps before t = {t:.6} s; \
                     loosen rtol or shorten t_end"
                )));
            }
            let mut hs = h;
            if t + hs >= tb - 1e-14 * tb.abs().max(1.0) {
                hs = tb - t;
                last = true;
            }
            let k1 = f(rhs, t + C1 * hs, &(z + (k0 * A1_0) * hs), true);
            let k2 = f(rhs, t + C2 * hs, &(z + (k0 * A2_0 + k1 * A2_1) * hs), true);
            let k3 = f(rhs, t + C3 * hs, &(z + (k0 * A3_0 + k2 * A3_2) * hs), true);
            let k4 = f(rhs, t + C4 * hs, &(z + (k0 * A4_0 + k2 * A4_2 + k3 * A4_3) * hs), true);
            let k5 = f(rhs, t + C5 * hs, &(z + (k0 * A5_0 + k3 * A5_3 + k4 * A5_4) * hs), true);
            let k6 = f(rhs, t + C6 * hs, &(z + (k0 * A6_0 + k3 * A6_3 + k4 * A6_4 + k5 * A6_5) * hs), true);
            let k7 = f(rhs, t + C7 * hs, &(z + (k0 * A7_0 + k3 * A7_3 + k4 * A7_4 + k5 * A7_5 + k6 * A7_6) * hs), true);
            let k8 = f(rhs, t + C8 * hs, &(z + (k0 * A8_0 + k3 * A8_3 + k4 * A8_4 + k5 * A8_5 + k6 * A8_6 + k7 * A8_7) * hs), true);
            let k9 = f(rhs, t + C9 * hs, &(z + (k0 * A9_0 + k3 * A9_3 + k4 * A9_4 + k5 * A9_5 + k6 * A9_6 + k7 * A9_7 + k8 * A9_8) * hs), true);
            let k10 = f(rhs, t + C10 * hs, &(z + (k0 * A10_0 + k3 * A10_3 + k4 * A10_4 + k5 * A10_5 + k6 * A10_6 + k7 * A10_7 + k8 * A10_8 + k9 * A10_9) * hs), true);
            let k11 = f(rhs, t + C11 * hs, &(z + (k0 * A11_0 + k3 * A11_3 + k4 * A11_4 + k5 * A11_5 + k6 * A11_6 + k7 * A11_7 + k8 * A11_8 + k9 * A11_9 + k10 * A11_10) * hs), true);
            let z1 = z + (k0 * A12_0 + k5 * A12_5 + k6 * A12_6 + k7 * A12_7 + k8 * A12_8 + k9 * A12_9 + k10 * A12_10 + k11 * A12_11) * hs;
            let t1 = if last { tb } else { t + hs };
            let k12 = f(rhs, t1, &z1, true);
            stats.n_rhs += 12;
            let accept = match control {
                Control::Fixed(_) => true,
                Control::Adaptive { rtol, atol_q, atol_v, .. } => {
                    let e5 = k0 * E5_0 + k5 * E5_5 + k6 * E5_6 + k7 * E5_7 + k8 * E5_8 + k9 * E5_9 + k10 * E5_10 + k11 * E5_11;
                    let e3 = k0 * E3_0 + k5 * E3_5 + k6 * E3_6 + k7 * E3_7 + k8 * E3_8 + k9 * E3_9 + k10 * E3_10 + k11 * E3_11;
                    let (mut s5, mut s3) = (0.0, 0.0);
                    for i in 0..12 {
                        let atol = if i < 6 { atol_q } else { atol_v };
                        let sc = atol + rtol * z[i].abs().max(z1[i].abs());
                        let (r5, r3) = (e5[i] / sc, e3[i] / sc);
                        s5 += r5 * r5;
                        s3 += r3 * r3;
                    }
                    let den = s5 + 0.01 * s3;
                    let err = if den > 0.0 { hs.abs() * s5 / (den * 12.0).sqrt() } else { 0.0 };
                    if !err.is_finite() {
                        return Err(Error::Numerical(format!(
                            "the solution became non-finite near t = {t:.6} s (an unstable system?)"
                        )));
                    }
                    let fac11 = err.powf(0.125);
                    if err <= 1.0 {
                        h = hs / (fac11 / 0.9).clamp(1.0 / 6.0, 3.0);
                        true
                    } else {
                        h = hs / (fac11 / 0.9).min(3.0);
                        last = false;
                        false
                    }
                }
            };
            if !accept {
                stats.n_rejected += 1;
                continue;
            }
            stats.n_steps += 1;
            if next < t_eval.len() && t_eval[next] <= t1 {
                // the 7th-order continuous extension: three more stages and four rows of D
                let k13 = f(rhs, t + C13 * hs, &(z + (k0 * A13_0 + k6 * A13_6 + k7 * A13_7 + k8 * A13_8 + k9 * A13_9 + k10 * A13_10 + k11 * A13_11 + k12 * A13_12) * hs), true);
                let k14 = f(rhs, t + C14 * hs, &(z + (k0 * A14_0 + k5 * A14_5 + k6 * A14_6 + k7 * A14_7 + k10 * A14_10 + k11 * A14_11 + k12 * A14_12 + k13 * A14_13) * hs), true);
                let k15 = f(rhs, t + C15 * hs, &(z + (k0 * A15_0 + k5 * A15_5 + k6 * A15_6 + k7 * A15_7 + k8 * A15_8 + k12 * A15_12 + k13 * A15_13 + k14 * A15_14) * hs), true);
                let f3 = (k0 * D0_0 + k5 * D0_5 + k6 * D0_6 + k7 * D0_7 + k8 * D0_8 + k9 * D0_9 + k10 * D0_10 + k11 * D0_11 + k12 * D0_12 + k13 * D0_13 + k14 * D0_14 + k15 * D0_15) * hs;
                let f4 = (k0 * D1_0 + k5 * D1_5 + k6 * D1_6 + k7 * D1_7 + k8 * D1_8 + k9 * D1_9 + k10 * D1_10 + k11 * D1_11 + k12 * D1_12 + k13 * D1_13 + k14 * D1_14 + k15 * D1_15) * hs;
                let f5 = (k0 * D2_0 + k5 * D2_5 + k6 * D2_6 + k7 * D2_7 + k8 * D2_8 + k9 * D2_9 + k10 * D2_10 + k11 * D2_11 + k12 * D2_12 + k13 * D2_13 + k14 * D2_14 + k15 * D2_15) * hs;
                let f6 = (k0 * D3_0 + k5 * D3_5 + k6 * D3_6 + k7 * D3_7 + k8 * D3_8 + k9 * D3_9 + k10 * D3_10 + k11 * D3_11 + k12 * D3_12 + k13 * D3_13 + k14 * D3_14 + k15 * D3_15) * hs;
                stats.n_rhs += 3;
                let f0 = z1 - z;
                let f1 = k0 * hs - f0;
                let f2 = f0 - k12 * hs - f1;
                while next < t_eval.len() && t_eval[next] <= t1 {
                    let te = t_eval[next];
                    let th = ((te - t) / hs).clamp(0.0, 1.0);
                    // z + (f0 + (f1 + (f2 + (f3 + (f4 + (f5 + f6·θ)·θ₁)·θ)·θ₁)·θ)·θ₁)·θ
                    let ze = if te == t1 {
                        z1
                    } else {
                        super::dense::evaluate(&z, &[&f0, &f1, &f2, &f3, &f4, &f5, &f6], th)
                    };
                    emit(next, te, &ze);
                    next += 1;
                }
            }
            t = t1;
            z = z1;
            k0 = k12;
            if let Control::Fixed(hf) = control {
                h = hf;
            }
        }
    }
    while next < t_eval.len() {
        emit(next, t_eval[next], &z);
        next += 1;
    }
    Ok(stats)
}
