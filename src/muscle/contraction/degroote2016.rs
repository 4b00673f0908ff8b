//! De Groote, Kinney, Rao & Fregly (2016, Ann Biomed Eng 44:2922) MTC in its
//! explicit form with the normalised tendon force f̃_T as the state, as
//! OpenSim's `DeGrooteFregly2016Muscle` implements it: active force–length as
//! a sum of three Gaussian-like terms (supplement eq S2, denominator squared as
//! in OpenSim), the asinh force–velocity curve (eq S4) and its closed-form
//! inverse (with OpenSim's "−d₃"), the exponential passive curve (eq S3) and
//! tendon curve (eq S1, OpenSim's c₁ = 0.2, c₂ = 1, c₃ = 0.2), constant-width
//! pennation.
//!
//! State derivative: f̃_T → l_T (inverse tendon curve) → fibre length →
//! f_V = (f̃_T/cos α − f_P − β ṽ)/(a f_L) → ṽ by the inverse curve (by a
//! bracketed solve when β > 0) → d f̃_T/dt = f_T'(l̃_T) (L̇ − v_M/cos α)/l_ts.

use super::{Contraction, Integrator, MtcInput, MtcOutput};
use crate::error::{Error, Result};
use crate::model::ContractionModel;
use crate::model::{DeGroote2016Params, HillParameters};
use crate::numerics::{brent_root, illinois_root};

const B: [[f64; 4]; 3] = [
    [0.815_067_113_424_354_2, 1.055_033_428_970_575, 0.162_384_573_599_574, 0.063_303_448_465_465],
    [0.433_004_984_392_647, 0.716_775_413_397_760, -0.029_947_116_970_696, 0.200_356_847_296_188],
    [0.1, 1.0, 0.353_553_390_593_274, 0.0],
];
const D1: f64 = -0.321_134_612_798_980_8;
const D2: f64 = -8.149;
const D3: f64 = -0.374;
const D4: f64 = 0.882_532_773_324_991_2;
const C1: f64 = 0.2;
const C2: f64 = 1.0;
const C3: f64 = 0.2;
const KPE: f64 = 4.0;
/// OpenSim's bounds of the normalised fibre length.
pub const FIBER_LENGTH_BOUNDS: (f64, f64) = (0.2, 1.8);
/// OpenSim's bounds of the normalised tendon force state.
pub const TENDON_FORCE_BOUNDS: (f64, f64) = (0.0, 5.0);
/// Normalised fibre velocities are kept in [−1, 1.5] where the required f_V
/// leaves the curve's range (a·f_L → 0), so the state derivative stays
/// finite. The shortening bound is the curve's own end, f_V(−1) ≈ 0 (De Groote
/// et al. 2016 eq 6 is fitted on [−1, 1]): beyond it f_V turns negative and
/// the contractile element would push (f_V(−1.5) ≈ −0.13).
const VELOCITY_LIMITS: (f64, f64) = (-1.0, 1.5);

/// The DeGroote–Fregly 2016 MTC.
#[derive(Debug, Clone)]
pub struct DeGroote2016 {
    /// Shared Hill parameters.
    pub hill: HillParameters,
    /// Model parameters.
    pub params: DeGroote2016Params,
    /// Minimum activation.
    pub a_min: f64,
    k_t: f64,
    height: f64,
    /// Eq S3's value at l̃ = 0.2 (the curve's zero) and its denominator's
    /// reciprocal, once.
    passive_off: f64,
    passive_denominator_inverse: f64,
    /// Reciprocals the state derivative would otherwise divide by: 1/k_T,
    /// 1/l_opt, 1/(width scale), 4/e₀ (eq S3's exponent per unit length).
    k_t_inverse: f64,
    lopt_inverse: f64,
    width_inverse: f64,
    passive_rate: f64,
    /// f_V at the ends of [`VELOCITY_LIMITS`], once.
    fv_limits: (f64, f64),
}

/// The fibre's geometry at one tendon length, before and after the clamps:
/// its length along the MTC, l_M = √(along² + h²) and cos α = along/l_M.
struct FiberGeometry {
    along_free: f64,
    along: f64,
    lm_free: f64,
    lm: f64,
    cos_free: f64,
    cos: f64,
}

/// What the state derivative passes through at one state: the tendon's
/// normalised force and length, the fibre's geometry, f_L, f_P (and
/// their slopes in l̃), the normalised fibre velocity and, where the inverse
/// force–velocity curve gave it, that curve's slope dṽ/df_V.
struct Balance {
    ft: f64,
    tln: f64,
    geometry: FiberGeometry,
    fl: f64,
    dfl: f64,
    fp: f64,
    dfp: f64,
    vn: f64,
    dvn_dfv: f64,
}

impl DeGroote2016 {
    /// Build from parameters.
    pub fn new(hill: HillParameters, params: DeGroote2016Params, a_min: f64) -> Self {
        let k_t = ((1.0 + C3) / C1).ln() / (1.0 + params.tendon_strain_at_one_norm_force - C2);
        let height = hill.optimal_fiber_length * hill.pennation_angle_at_optimal.sin();
        let passive_off = (KPE * (0.2 - params.passive_onset) / params.passive_fiber_strain_at_one_norm_force).exp();
        let passive_denominator_inverse = 1.0 / (KPE.exp() - passive_off);
        let fv_limits = (Self::force_velocity(VELOCITY_LIMITS.0), Self::force_velocity(VELOCITY_LIMITS.1));
        Self {
            hill,
            params,
            a_min,
            k_t,
            height,
            passive_off,
            passive_denominator_inverse,
            k_t_inverse: 1.0 / k_t,
            lopt_inverse: 1.0 / hill.optimal_fiber_length,
            width_inverse: 1.0 / params.active_force_width_scale,
            passive_rate: KPE / params.passive_fiber_strain_at_one_norm_force,
            fv_limits,
        }
    }

    /// Tendon stiffness constant k_T (eq S1 with OpenSim's ε₀ mapping).
    pub fn tendon_stiffness_constant(&self) -> f64 {
        self.k_t
    }

    /// Active force–length multiplier f_L(l̃) (eq S2).
    pub fn active_force_length(&self, lcen: f64) -> f64 {
        self.active_force_length_with_slope(lcen).0
    }

    /// f_L(l̃) and df_L/dl̃, each Gaussian-like term's exponential evaluated
    /// once: b₁ exp(−u²/2) with u = (x − b₂)/(b₃ + b₄x), du/dx = (1 − u b₄)/(b₃ + b₄x).
    fn active_force_length_with_slope(&self, lcen: f64) -> (f64, f64) {
        let x = (lcen - 1.0) * self.width_inverse + 1.0;
        let (mut f, mut dfdx) = (0.0, 0.0);
        for b in &B {
            let d_inverse = 1.0 / (b[2] + b[3] * x);
            let u = (x - b[1]) * d_inverse;
            let term = b[0] * (-0.5 * u * u).exp();
            f += term;
            dfdx -= term * u * (1.0 - u * b[3]) * d_inverse;
        }
        (f, dfdx * self.width_inverse)
    }

    /// Force–velocity multiplier f_V(ṽ) (eq S4), ṽ in v_max units, lengthening positive.
    pub fn force_velocity(v: f64) -> f64 {
        let z = D2 * v + D3;
        D1 * (z + (z * z + 1.0).sqrt()).ln() + D4
    }

    /// Inverse of [`Self::force_velocity`].
    pub fn force_velocity_inverse(fv: f64) -> f64 {
        Self::force_velocity_inverse_with_slope(fv).0
    }

    /// The inverse curve ṽ = (sinh s − d₃)/d₂ and its slope dṽ/df_V =
    /// cosh s/(d₁d₂), s = (f_V − d₄)/d₁, both from one exponential.
    fn force_velocity_inverse_with_slope(fv: f64) -> (f64, f64) {
        let e = ((fv - D4) * (1.0 / D1)).exp();
        let e_inverse = 1.0 / e;
        ((0.5 * (e - e_inverse) - D3) * (1.0 / D2), 0.5 * (e + e_inverse) * (1.0 / (D1 * D2)))
    }

    /// Passive force–length multiplier f_P(l̃) (eq S3, measured from the
    /// onset l̃₀: 1 in the paper).
    pub fn passive_force_length(&self, lcen: f64) -> f64 {
        self.passive_force_length_with_slope(lcen).0
    }

    /// f_P(l̃) and df_P/dl̃, the exponential evaluated once.
    fn passive_force_length_with_slope(&self, lcen: f64) -> (f64, f64) {
        let e = (self.passive_rate * (lcen - self.params.passive_onset)).exp();
        ((e - self.passive_off) * self.passive_denominator_inverse, self.passive_rate * e * self.passive_denominator_inverse)
    }

    /// Normalised tendon force f_T(l̃_T) (eq S1).
    pub fn tendon_force(&self, tln: f64) -> f64 {
        C1 * (self.k_t * (tln - C2)).exp() - C3
    }

    fn tendon_length_norm(&self, ft: f64) -> f64 {
        ((ft + C3) / C1).ln() * self.k_t_inverse + C2
    }

    fn activation(&self, a: f64) -> f64 {
        a.clamp(self.a_min, 1.0)
    }

    /// Fibre length and cos α at MTC length `l` with tendon length `lt`.
    fn fiber(&self, l: f64, lt: f64) -> (f64, f64) {
        let g = self.fiber_geometry(l, lt);
        (g.lm, g.cos)
    }

    /// [`Self::fiber`] with the values before its clamps (the slope is zero
    /// where one holds).
    fn fiber_geometry(&self, l: f64, lt: f64) -> FiberGeometry {
        let lopt = self.hill.optimal_fiber_length;
        let along_free = l - lt;
        let along = along_free.max(1e-9 * lopt);
        let lm_free = (along * along + self.height * self.height).sqrt();
        let lm = lm_free.clamp(FIBER_LENGTH_BOUNDS.0 * lopt, FIBER_LENGTH_BOUNDS.1 * lopt);
        let cos_free = along / lm;
        let cos = cos_free.clamp(0.0, 1.0).max(1e-3);
        FiberGeometry { along_free, along, lm_free, lm, cos_free, cos }
    }

    /// Normalised fibre velocity that balances normalised tendon force `ft`,
    /// and without damping the inverse curve's slope dṽ/df_V there (0 at a
    /// velocity limit).
    fn fiber_velocity(&self, a: f64, fl: f64, fp: f64, cos: f64, ft: f64) -> (f64, f64) {
        let beta = self.params.fiber_damping;
        let afl = (a * fl).max(1e-12);
        let (lo, hi) = VELOCITY_LIMITS;
        if beta <= 0.0 {
            let fv = (ft / cos - fp) / afl;
            let (fv_lo, fv_hi) = self.fv_limits;
            return if fv <= fv_lo {
                (lo, 0.0)
            } else if fv >= fv_hi {
                (hi, 0.0)
            } else {
                Self::force_velocity_inverse_with_slope(fv)
            };
        }
        // a f_L f_V(v) + f_P + β v = f̃_T / cos α, increasing in v.
        let r = |v: f64| afl * Self::force_velocity(v) + fp + beta * v - ft / cos;
        if r(lo) >= 0.0 {
            return (lo, 0.0);
        }
        if r(hi) <= 0.0 {
            return (hi, 0.0);
        }
        (illinois_root(&r, lo, hi, 1e-13, 80), 0.0)
    }

    /// The force balance at state `x` (f̃_T, clamped) under `input`.
    fn balance(&self, input: &MtcInput, x: f64) -> Balance {
        let h = &self.hill;
        let a = self.activation(input.activation);
        let ft = x.clamp(TENDON_FORCE_BOUNDS.0, TENDON_FORCE_BOUNDS.1);
        let tln = self.tendon_length_norm(ft);
        let geometry = self.fiber_geometry(input.length, tln * h.tendon_slack_length);
        let lcen = geometry.lm * self.lopt_inverse;
        let (fl, dfl) = self.active_force_length_with_slope(lcen);
        let (fp, dfp) = self.passive_force_length_with_slope(lcen);
        let (vn, dvn_dfv) = self.fiber_velocity(a, fl, fp, geometry.cos, ft);
        Balance { ft, tln, geometry, fl, dfl, fp, dfp, vn, dvn_dfv }
    }

    /// d f̃_T/dt at balance `b`: f_T'(l̃_T) (L̇ − v_M/cos α)/l_ts, where eq S1's
    /// slope f_T'(l̃_T) = c₁k_T exp(k_T(l̃_T − c₂)) is k_T(f̃_T + c₃).
    fn tendon_force_rate(&self, input: &MtcInput, b: &Balance) -> f64 {
        let h = &self.hill;
        let vmax = h.max_contraction_velocity * h.optimal_fiber_length;
        let vm = b.vn * vmax;
        let dlt = input.speed - vm / b.geometry.cos;
        self.k_t * (b.ft + C3) * dlt / h.tendon_slack_length
    }
}

impl Contraction for DeGroote2016 {
    fn active_force_length_curve(&self, lcen: f64) -> f64 {
        DeGroote2016::active_force_length(self, lcen)
    }

    fn model(&self) -> ContractionModel {
        ContractionModel::DeGroote2016
    }

    fn hill(&self) -> HillParameters {
        self.hill
    }

    fn state_name(&self) -> &'static str {
        "normalized_tendon_force"
    }

    fn state_scale(&self) -> f64 {
        1.0
    }

    fn equilibrium(&self, input: &MtcInput) -> Result<f64> {
        // OpenSim's initialisation: d f̃_T/dt = 0, so the fibre takes the whole MTC speed.
        let h = &self.hill;
        let a = self.activation(input.activation);
        let vmax = h.max_contraction_velocity * h.optimal_fiber_length;
        let residual = |ft: f64| {
            let lt = self.tendon_length_norm(ft) * h.tendon_slack_length;
            let (lm, cos) = self.fiber(input.length, lt);
            let lcen = lm / h.optimal_fiber_length;
            let v = (input.speed * cos / vmax).clamp(VELOCITY_LIMITS.0, VELOCITY_LIMITS.1);
            let fm = a * self.active_force_length(lcen) * Self::force_velocity(v) + self.passive_force_length(lcen) + self.params.fiber_damping * v;
            fm * cos - ft
        };
        let (lo, hi) = TENDON_FORCE_BOUNDS;
        let context = format!("degroote2016 equilibrium (L = {:.6} m, v = {:.4} m/s, a = {:.3})", input.length, input.speed, input.activation);
        let (rlo, rhi) = (residual(lo), residual(hi));
        if rlo <= 0.0 {
            return Ok(lo);
        }
        if rhi >= 0.0 {
            return Ok(hi);
        }
        brent_root(&residual, lo, hi, 1e-13, &context).map_err(|e| Error::Numerical { context, message: e.to_string() })
    }

    fn evaluate(&self, input: &MtcInput, x: f64) -> (f64, MtcOutput) {
        let h = &self.hill;
        let (lopt, lts, fmax) = (h.optimal_fiber_length, h.tendon_slack_length, h.max_isometric_force);
        let vmax = h.max_contraction_velocity * lopt;
        let a = self.activation(input.activation);
        let b = self.balance(input, x);
        let dft = self.tendon_force_rate(input, &b);
        let Balance { ft, tln, fl, fp, vn, geometry: FiberGeometry { lm, cos, .. }, .. } = b;
        let lt = tln * lts;
        let vm = vn * vmax;
        let fv = Self::force_velocity(vn);
        let active = a * fl * fv * fmax;
        let damping = self.params.fiber_damping * vn * fmax;
        let force = ft * fmax;
        let out = MtcOutput {
            force,
            ce_force: active,
            pee_force: fp * fmax,
            see_force: force,
            damping_force: damping,
            fiber_length: lm,
            fiber_velocity: vm,
            pennation: cos.acos(),
            tendon_length: lt,
            ce_power: -active * vm,
            mtc_power: -force * input.speed,
        };
        (dft, out)
    }

    fn derivative(&self, input: &MtcInput, x: f64) -> f64 {
        // `evaluate`'s state derivative, without the outputs.
        self.tendon_force_rate(input, &self.balance(input, x))
    }

    fn derivative_with_slope(&self, input: &MtcInput, x: f64) -> Option<(f64, f64)> {
        // `derivative` and its chain rule through eqs S1–S4: f̃_T → l_T →
        // the fibre (l_M = √((L − l_T)² + h²), cos α = (L − l_T)/l_M) → f_L,
        // f_P → ṽ (the inverse curve, or the damped balance by the implicit
        // function theorem) → f_T'(l̃_T)(L̇ − v_M/cos α)/l_ts, with
        // f_T'(l̃_T) = k_T (f̃_T + c₃) from eq S1. A clamp that holds gives no slope.
        let h = &self.hill;
        let (lopt, lts) = (h.optimal_fiber_length, h.tendon_slack_length);
        let vmax = h.max_contraction_velocity * lopt;
        let a = self.activation(input.activation);
        let b = self.balance(input, x);
        let rate = self.tendon_force_rate(input, &b);
        if !(x > TENDON_FORCE_BOUNDS.0 && x < TENDON_FORCE_BOUNDS.1) {
            return Some((rate, 0.0));
        }
        let FiberGeometry { along_free, along, lm_free, lm, cos_free, cos } = b.geometry;
        let d_along = if along_free > 1e-9 * lopt { -lts / (self.k_t * (b.ft + C3)) } else { 0.0 };
        let dlm = if lm_free > FIBER_LENGTH_BOUNDS.0 * lopt && lm_free < FIBER_LENGTH_BOUNDS.1 * lopt { along / lm * d_along } else { 0.0 };
        let dcos = if cos_free > 1e-3 && cos_free < 1.0 { d_along / lm - along * dlm / (lm * lm) } else { 0.0 };
        let (dfl, dfp) = (b.dfl * dlm / lopt, b.dfp * dlm / lopt);
        let afl_free = a * b.fl;
        let afl = afl_free.max(1e-12);
        let dafl = if afl_free > 1e-12 { a * dfl } else { 0.0 };
        // d(f̃_T / cos α)/df̃_T
        let dload = 1.0 / cos - b.ft * dcos / (cos * cos);
        let (lo, hi) = VELOCITY_LIMITS;
        let beta = self.params.fiber_damping;
        let dvn = if b.vn <= lo || b.vn >= hi {
            0.0
        } else if beta <= 0.0 {
            let fv = (b.ft / cos - b.fp) / afl;
            let dfv = (dload - dfp - fv * dafl) / afl;
            b.dvn_dfv * dfv
        } else {
            // r(ṽ, f̃_T) = a f_L f_V(ṽ) + f_P + β ṽ − f̃_T/cos α = 0.
            let z = D2 * b.vn + D3;
            let dfv_dv = D1 * D2 / (z * z + 1.0).sqrt();
            -(dafl * Self::force_velocity(b.vn) + dfp - dload) / (afl * dfv_dv + beta)
        };
        // rate = k_T (f̃_T + c₃)(L̇ − v_M/cos α)/l_ts
        let dlt_rate = input.speed - b.vn * vmax / cos;
        let d_dlt_rate = -vmax * (dvn / cos - b.vn * dcos / (cos * cos));
        let slope = self.k_t / lts * (dlt_rate + (b.ft + C3) * d_dlt_rate);
        Some((rate, slope))
    }

    fn clamp(&self, x: f64) -> f64 {
        x.clamp(TENDON_FORCE_BOUNDS.0, TENDON_FORCE_BOUNDS.1)
    }

    fn integrator(&self) -> Integrator {
        Integrator::Sdirk2
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// An arm26-sized MTC (the Thelen tests' F_max, l_opt, l_ts) pennate at 0.1 rad, so that cos α moves with the fibre.
    fn pennate_mtc() -> HillParameters {
        HillParameters { max_isometric_force: 624.3, optimal_fiber_length: 0.1157, tendon_slack_length: 0.2723, pennation_angle_at_optimal: 0.1, max_contraction_velocity: 10.0 }
    }

    /// The lean `derivative` is `evaluate`'s state derivative bit for bit
    /// (the integrators call the one, the outputs come from the other), over
    /// slack to stretched MTCs, shortening to lengthening, low to full
    /// activation, with and without fibre damping, and states past both bounds.
    #[test]
    fn the_derivative_is_evaluates_bit_for_bit() {
        let hill = pennate_mtc();
        let mut checked = 0;
        for damping in [0.0, 0.01] {
            let m = DeGroote2016::new(hill, DeGroote2016Params { fiber_damping: damping, ..Default::default() }, 0.01);
            for length in [0.33, 0.38, 0.40, 0.45] {
                for speed in [-0.8, -0.1, 0.0, 0.2, 0.9] {
                    for activation in [0.0, 0.05, 0.5, 1.0] {
                        for x in [-0.1, 0.0, 0.02, 0.3, 1.0, 1.6, 5.5] {
                            let input = MtcInput { length, speed, activation };
                            assert_eq!(m.derivative(&input, x).to_bits(), m.evaluate(&input, x).0.to_bits(), "L {length} v {speed} a {activation} x {x}");
                            checked += 1;
                        }
                    }
                }
            }
        }
        assert_eq!(checked, 1120);
    }

    /// `derivative_with_slope`'s slope against central differences of
    /// `derivative` over a like grid (states inside the bounds), away from the clamps' kinks (a
    /// point whose difference quotients on either side disagree by more
    /// than the tolerance straddles one and is skipped).
    #[test]
    fn the_slope_matches_central_differences() {
        let hill = pennate_mtc();
        let mut checked = 0;
        for damping in [0.0, 0.01] {
            let m = DeGroote2016::new(hill, DeGroote2016Params { fiber_damping: damping, ..Default::default() }, 0.01);
            for length in [0.33, 0.36, 0.38, 0.40, 0.42] {
                for speed in [-0.8, -0.1, 0.0, 0.2, 0.9] {
                    for activation in [0.02, 0.05, 0.5, 1.0] {
                        for k in 1..50 {
                            let x = 0.05 * k as f64;
                            let input = MtcInput { length, speed, activation };
                            let e = 1e-6;
                            let (f0, slope) = m.derivative_with_slope(&input, x).unwrap();
                            let (fp, fm) = (m.derivative(&input, x + e), m.derivative(&input, x - e));
                            let (right, left) = ((fp - f0) / e, (f0 - fm) / e);
                            let scale = right.abs().max(left.abs()).max(1.0);
                            if (right - left).abs() > 1e-3 * scale {
                                continue;
                            }
                            let central = (fp - fm) / (2.0 * e);
                            assert!((slope - central).abs() <= 1e-5 * scale, "β {damping} L {length} v {speed} a {activation} x {x}: {slope} vs {central}");
                            checked += 1;
                        }
                    }
                }
            }
        }
        assert!(checked > 1000, "only {checked} points");
    }
}
