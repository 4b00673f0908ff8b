//! Contraction dynamics of one MTC: from (MTC length, lengthening speed,
//! activation) and the model's state to the state derivative and the forces.
//!
//! Every model here has at most one state (a fibre/CE length or a normalised
//! tendon force); models with a rigid or equilibrium tendon have none.

pub mod degroote2016;
pub mod haeufle2014;
pub mod hof1981;
pub mod lloyd2003;
pub mod mujoco;
pub mod siebert2008;
pub mod thelen2003;
pub mod vansoest1993;

use crate::error::Result;
use crate::model::ContractionModel;
use crate::model::HillParameters;

/// What the contraction model is driven by at one instant.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct MtcInput {
    /// MTC (path) length (m).
    pub length: f64,
    /// MTC lengthening speed (m/s, positive lengthening).
    pub speed: f64,
    /// Activation (0..1; models clamp to their own minimum).
    pub activation: f64,
}

/// Forces, lengths and powers of one MTC.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct MtcOutput {
    /// Force the MTC exerts on its path (N, ≥ 0 pulls).
    pub force: f64,
    /// Contractile-element force (N, along the fibre).
    pub ce_force: f64,
    /// Parallel elastic element force (N, along the fibre).
    pub pee_force: f64,
    /// Series elastic element (tendon) force (N).
    pub see_force: f64,
    /// Damping force (fibre or serial damper, N).
    pub damping_force: f64,
    /// Fibre / CE length (m).
    pub fiber_length: f64,
    /// Fibre / CE lengthening velocity (m/s).
    pub fiber_velocity: f64,
    /// Pennation angle (rad).
    pub pennation: f64,
    /// Tendon / SEE length (m).
    pub tendon_length: f64,
    /// Mechanical power delivered by the CE (W, positive when shortening under load).
    pub ce_power: f64,
    /// Mechanical power delivered by the whole MTC to the skeleton (W).
    pub mtc_power: f64,
}

/// How an MTC's state is integrated in time.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Integrator {
    /// No state.
    None,
    /// Two-stage L-stable SDIRK (γ = 1 − 1/√2), second order: stiff tendons
    /// neither blow up nor need tiny steps, and the scalar implicit stages
    /// are solved by safeguarded Newton iterations.
    Sdirk2,
    /// Backward (implicit) Euler: the fibre length solves the force equilibrium
    /// with the velocity (l − l_prev)/Δt — CEINMS's equilibrium elastic tendon.
    BackwardEuler,
    /// Classical RK4 with the given number of substeps per step (non-stiff models).
    Rk4 {
        /// Substeps per simulation step.
        substeps: usize,
    },
}

/// One MTC contraction model.
pub trait Contraction: Send + Sync + std::fmt::Debug {
    /// Which model this is.
    fn model(&self) -> ContractionModel;
    /// Model name as used in model files and `--muscle-model`.
    fn name(&self) -> &'static str {
        self.model().name()
    }
    /// Shared Hill parameters.
    fn hill(&self) -> HillParameters;
    /// Whether the model has a state.
    fn has_state(&self) -> bool {
        true
    }
    /// Name and unit of the state (for recordings).
    fn state_name(&self) -> &'static str {
        "fiber_length_m"
    }
    /// A consistent state at `input` (equilibrium of the tendon and fibre
    /// forces at the given speed), by a bracketed root solve.
    fn equilibrium(&self, input: &MtcInput) -> Result<f64>;
    /// State derivative and outputs at `input` with state `x`.
    fn evaluate(&self, input: &MtcInput, x: f64) -> (f64, MtcOutput);
    /// State derivative alone (what the integrators call; models may skip the outputs).
    fn derivative(&self, input: &MtcInput, x: f64) -> f64 {
        self.evaluate(input, x).0
    }
    /// The state derivative and its slope ∂ẋ/∂x at `x` (the model clamps
    /// `x` itself), where the model has the slope in closed form: the
    /// implicit stages' Newton iterations then evaluate the model once per
    /// iteration instead of twice. `None`: the integrator differences
    /// [`Self::derivative`].
    fn derivative_with_slope(&self, _input: &MtcInput, _x: f64) -> Option<(f64, f64)> {
        None
    }
    /// Typical magnitude of the state, for solver tolerances.
    fn state_scale(&self) -> f64 {
        self.hill().optimal_fiber_length.max(1e-6)
    }
    /// Keep the state in the model's valid range.
    fn clamp(&self, x: f64) -> f64 {
        x
    }
    /// The model's active force–length relation f_L at relative CE length
    /// l̃ = l_CE/l_opt: the curve Lloyd & Besier 2003's l_opt(a) (eq 5)
    /// shifts. Models without one of their own: Thelen 2003 eq 4, γ = 0.45.
    fn active_force_length_curve(&self, lcen: f64) -> f64 {
        (-(lcen - 1.0).powi(2) / 0.45).exp()
    }
    /// The integrator this model should use.
    fn integrator(&self) -> Integrator;
}

/// Advance state `x` over `dt` with inputs interpolated linearly from `a` to `b`.
pub fn integrate(model: &dyn Contraction, a: &MtcInput, b: &MtcInput, dt: f64, x: &mut f64) -> MtcOutput {
    integrate_from(model, a, b, dt, x, &mut None)
}

/// [`integrate`], an implicit integrator's first Newton iterate taken from
/// `slope` (the last step's final stage slope ẋ; `None`: the explicit Euler
/// step), which it sets to this step's. SDIRK2 is stiffly accurate, so that
/// slope is ẋ at the step's end: a closer start than the explicit step.
/// Measured on the 30-trial discovery session at 4 ms (Thelen): 2.01 → 1.61
/// Newton evaluations per stage with the second stage's extrapolated start,
/// and no derivative call for the explicit step (6.0 → 4.2 model
/// evaluations per step, the `evaluate` of the outputs included). Since a
/// Newton step below `ACCEPTED_NEWTON_STEP` is taken as the solution,
/// about one evaluation per stage (see `implicit_stage`).
pub fn integrate_from(model: &dyn Contraction, a: &MtcInput, b: &MtcInput, dt: f64, x: &mut f64, slope: &mut Option<f64>) -> MtcOutput {
    integrate_accepting(model, a, b, dt, x, slope, ACCEPTED_NEWTON_STEP)
}

/// [`integrate_from`] with the implicit stages taking a Newton step below
/// `accepted` of the state's scale as their solution.
fn integrate_accepting(model: &dyn Contraction, a: &MtcInput, b: &MtcInput, dt: f64, x: &mut f64, slope: &mut Option<f64>, accepted: f64) -> MtcOutput {
    let lerp = |s: f64| MtcInput { length: a.length + s * (b.length - a.length), speed: a.speed + s * (b.speed - a.speed), activation: a.activation + s * (b.activation - a.activation) };
    match model.integrator() {
        Integrator::None => model.evaluate(b, *x).1,
        Integrator::Rk4 { substeps } => {
            let n = substeps.max(1);
            let h = dt / n as f64;
            for k in 0..n {
                let s0 = k as f64 / n as f64;
                let s1 = (k + 1) as f64 / n as f64;
                let sm = 0.5 * (s0 + s1);
                let k1 = model.derivative(&lerp(s0), *x);
                let k2 = model.derivative(&lerp(sm), model.clamp(*x + 0.5 * h * k1));
                let k3 = model.derivative(&lerp(sm), model.clamp(*x + 0.5 * h * k2));
                let k4 = model.derivative(&lerp(s1), model.clamp(*x + h * k3));
                *x = model.clamp(*x + h / 6.0 * (k1 + 2.0 * k2 + 2.0 * k3 + k4));
            }
            model.evaluate(b, *x).1
        }
        Integrator::BackwardEuler => {
            let k = implicit_stage(model, b, *x, dt, *slope, accepted);
            *slope = Some(k);
            *x = model.clamp(*x + dt * k);
            model.evaluate(b, *x).1
        }
        Integrator::Sdirk2 => {
            const GAMMA: f64 = 1.0 - std::f64::consts::FRAC_1_SQRT_2;
            let x0 = *x;
            let i1 = lerp(GAMMA);
            let k1 = implicit_stage(model, &i1, x0, GAMMA * dt, *slope, accepted);
            let base = x0 + (1.0 - GAMMA) * dt * k1;
            // The second stage's first iterate: ẋ extrapolated linearly in time
            // from the step's start (the last step's final slope) through the
            // first stage, or the first stage's slope alone.
            let k2 = implicit_stage(model, b, base, GAMMA * dt, Some(slope.map_or(k1, |k0| k1 + (k1 - k0) * ((1.0 - GAMMA) / GAMMA))), accepted);
            *slope = Some(k2);
            *x = model.clamp(base + GAMMA * dt * k2);
            model.evaluate(b, *x).1
        }
    }
}

/// A Newton step below this fraction of the state's scale is taken as the
/// stage's solution (see [`implicit_stage`]). Measured over 10 s of a 4 ms
/// replay (the test `accepting_a_small_newton_step_costs_no_accuracy`):
/// at 3e-6 instead of 1e-7, 3.33 → 2.03 (Thelen) and 3.71 → 2.08 (De Groote)
/// stage evaluations per step (one more for the outputs), the force 7e-4 / 9e-8 N from the stricter
/// run's where the 4 ms step itself is 6.5 / 15 N from a 0.25 ms one.
const ACCEPTED_NEWTON_STEP: f64 = 3e-6;

/// Solve k = f(base + h k) for the stage slope k (safeguarded Newton on
/// y = base + h k, the derivative the model's closed form
/// ([`Contraction::derivative_with_slope`]) or else a one-sided difference; the stage residual
/// is solved to 1e-11 of the state's scale, or a Newton step below
/// `accepted` of it is taken: well below the integration error).
/// Newton starts from `predicted` (a slope known to be close: the last
/// step's, or one extrapolated through the previous stage), else from the
/// explicit Euler step.
fn implicit_stage(model: &dyn Contraction, input: &MtcInput, base: f64, h: f64, predicted: Option<f64>, accepted: f64) -> f64 {
    let f = |y: f64| model.derivative(input, model.clamp(y));
    let scale = model.state_scale();
    let eps = 1e-7 * scale;
    let tol = 1e-11 * scale;
    let mut y = model.clamp(base + h * predicted.unwrap_or_else(|| f(base)));
    let mut converged = false;
    for _ in 0..30 {
        let (fy, slope) = match model.derivative_with_slope(input, y) {
            Some((fy, slope)) => (fy, Some(slope)),
            None => (f(y), None),
        };
        let ry = y - base - h * fy;
        if ry.abs() < tol {
            converged = true;
            break;
        }
        let d = 1.0 - h * slope.unwrap_or_else(|| (f(y + eps) - fy) / eps);
        let step = if d.is_finite() && d > 1e-12 { -ry / d } else { -ry };
        let y_new = model.clamp(y + step.clamp(-0.2 * scale, 0.2 * scale));
        // A full Newton step this small leaves an error of order its square
        // (and 1e-7 of it from the difference quotient): converged, without
        // another evaluation to confirm it (`ACCEPTED_NEWTON_STEP`, 3e-6,
        // and the test below).
        if (y_new - y).abs() < 1e-15 * scale || (step.abs() < accepted * scale && y_new == y + step) {
            y = y_new;
            converged = true;
            break;
        }
        y = y_new;
    }
    if !converged || !y.is_finite() {
        y = bracketed_stage(model, input, base, h).unwrap_or(y);
    }
    (y - base) / h
}

/// The stage equation y = base + h f(y) solved by bracketing, when Newton
/// did not converge. Newton fails where f has a kink much sharper than the
/// step: a stiff tendon coming off slack (f_SE is 0 below slack length and
/// steep above) under a low activation (the fibre's speed per unit force is
/// 1/(a f_L) large). Measured: with a 0.5× tendon strain and 0.23× f_L width
/// (a curve recalibration on De Groote sessions), the brachioradialis' fibre
/// leapt 0.10 → 0.67 m in one 2 ms step of a 180 °/s extension, the tendon
/// length negative, and one parameter's 10⁻⁴ change moved the trial's
/// torque by 3 N m. The stage residual g(y) = y − base − h f(y) rises with y
/// wherever f falls with the fibre length (a longer fibre, a shorter tendon,
/// less force, a slower lengthening), so a sign change is found by stepping
/// out from `base` and the root kept by Brent's method; at the lower clamp
/// with g still positive the clamp is the solution. `None` when no sign
/// change is found (the caller keeps Newton's last iterate).
fn bracketed_stage(model: &dyn Contraction, input: &MtcInput, base: f64, h: f64) -> Option<f64> {
    let g = |y: f64| {
        let y = model.clamp(y);
        y - base - h * model.derivative(input, y)
    };
    let scale = model.state_scale();
    let y0 = model.clamp(base);
    let g0 = g(y0);
    if !g0.is_finite() {
        return None;
    }
    if g0 == 0.0 {
        return Some(y0);
    }
    let direction = if g0 > 0.0 { -1.0 } else { 1.0 };
    let mut near = y0;
    let mut step = 1e-3 * scale;
    for _ in 0..60 {
        let far = model.clamp(near + direction * step);
        let gf = g(far);
        if !gf.is_finite() {
            return None;
        }
        if gf.signum() != g0.signum() || gf == 0.0 {
            crate::numerics::fallbacks::note("implicit stage solved by bracketing after Newton failed");
            let (lo, hi) = if far < near { (far, near) } else { (near, far) };
            return crate::numerics::brent_root(&g, lo, hi, 1e-13 * scale, "implicit stage").ok().map(|y| model.clamp(y));
        }
        if far == near {
            // Held at the lower clamp with the residual still of one sign: the clamp is the solution.
            crate::numerics::fallbacks::note("implicit stage held at the state's lower clamp after Newton failed");
            return Some(far);
        }
        near = far;
        step *= 2.0;
    }
    None
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::sync::atomic::{AtomicUsize, Ordering::Relaxed};

    /// A model that counts its evaluations.
    #[derive(Debug)]
    struct Counted(Box<dyn Contraction>, AtomicUsize);

    impl Contraction for Counted {
        fn model(&self) -> ContractionModel {
            self.0.model()
        }
        fn hill(&self) -> HillParameters {
            self.0.hill()
        }
        fn equilibrium(&self, input: &MtcInput) -> Result<f64> {
            self.0.equilibrium(input)
        }
        fn evaluate(&self, input: &MtcInput, x: f64) -> (f64, MtcOutput) {
            self.1.fetch_add(1, Relaxed);
            self.0.evaluate(input, x)
        }
        fn derivative(&self, input: &MtcInput, x: f64) -> f64 {
            self.1.fetch_add(1, Relaxed);
            self.0.derivative(input, x)
        }
        fn derivative_with_slope(&self, input: &MtcInput, x: f64) -> Option<(f64, f64)> {
            self.1.fetch_add(1, Relaxed);
            self.0.derivative_with_slope(input, x)
        }
        fn state_scale(&self) -> f64 {
            self.0.state_scale()
        }
        fn clamp(&self, x: f64) -> f64 {
            self.0.clamp(x)
        }
        fn integrator(&self) -> Integrator {
            self.0.integrator()
        }
    }

    /// 10 s of a replay's inputs: the arm26 triceps long head's length and
    /// speed swinging, the activation pulsed between 0.05 and 0.55.
    fn swing(k: usize, dt: f64) -> MtcInput {
        let t = k as f64 * dt;
        let pulse = if t % 3.0 < 1.5 { 1.0 } else { 0.1 };
        MtcInput { length: 0.3 + 0.02 * (1.3 * t).sin(), speed: 0.026 * (1.3 * t).cos(), activation: 0.05 + 0.5 * (0.5 - 0.5 * (2.0 * t).cos()) * pulse }
    }

    /// Forces of the swing at the end of each 4 ms interval, integrated in `sub`
    /// substeps (inputs interpolated), and model evaluations per interval.
    fn forces(model: &Counted, sub: usize, accepted: f64) -> (Vec<f64>, f64) {
        const DT: f64 = 0.004;
        const N: usize = 2500;
        model.1.store(0, Relaxed);
        let (mut x, mut slope) = (model.equilibrium(&swing(0, DT)).expect("equilibrium"), None);
        let mut out = Vec::with_capacity(N);
        for k in 0..N {
            let (a, b) = (swing(k, DT), swing(k + 1, DT));
            let at = |f: f64| MtcInput { length: a.length + f * (b.length - a.length), speed: a.speed + f * (b.speed - a.speed), activation: a.activation + f * (b.activation - a.activation) };
            let mut force = 0.0;
            for j in 0..sub {
                let (f0, f1) = (j as f64 / sub as f64, (j + 1) as f64 / sub as f64);
                force = integrate_accepting(model, &at(f0), &at(f1), DT / sub as f64, &mut x, &mut slope, accepted).force;
            }
            out.push(force);
        }
        (out, model.1.load(Relaxed) as f64 / N as f64)
    }

    fn max_difference(a: &[f64], b: &[f64]) -> f64 {
        a.iter().zip(b).map(|(x, y)| (x - y).abs()).fold(0.0, f64::max)
    }

    #[test]
    fn accepting_a_small_newton_step_costs_no_accuracy() {
        // Expected values: the same step with the stricter 1e-7 acceptance
        // (the implicit stages' earlier setting), and the 4 ms step's own
        // error against sixteen 0.25 ms steps (convergence, not a published value).
        let model = crate::model::Model::load(concat!(env!("CARGO_MANIFEST_DIR"), "/models/arm26")).expect("arm26");
        let tri = model.mtcs.iter().find(|m| m.name == "TRIlong").expect("triceps long head");
        for name in [ContractionModel::Thelen2003, ContractionModel::DeGroote2016] {
            let counted = Counted(crate::muscle::build_contraction(tri, name, "test").expect("model"), AtomicUsize::new(0));
            let (strict, strict_evals) = forces(&counted, 1, 1e-7);
            let (accepted, evals) = forces(&counted, 1, ACCEPTED_NEWTON_STEP);
            let (reference, _) = forces(&counted, 16, 1e-7);
            let newton = max_difference(&accepted, &strict);
            let step_error = max_difference(&strict, &reference);
            assert!(newton < 1e-3 * step_error, "{name:?}: Newton's acceptance moved the force {newton:e} N, the 4 ms step's own error {step_error:e} N");
            // About one evaluation per stage and one for the outputs.
            assert!(evals < 3.2 && strict_evals > 4.2, "{name:?}: {evals:.2} model evaluations per step (strict: {strict_evals:.2})");
        }
    }
}
