//! Local least-squares refinement by a projected Levenberg–Marquardt
//! method on the residual vector whose squared sum is the objective (Kanzow,
//! Yamashita & Fukushima 2004, J Comput Appl Math 172:375, the box as the
//! convex set; Marquardt's diagonal scaling; Nielsen's 1999 damping update).
//! The bounds are kept by projection, not by a transformation: with the
//! logistic map θ = lo + (hi − lo)/(1 + e^{−z}) the optimiser only crawls to
//! an optimum on a bound (an effect that is absent, F → 0), each iteration
//! shrinking θ − lo by a constant factor, and one that reached a bound could
//! not leave it (on a 30-trial session: 82–223 evaluations per discovery
//! recalibration with the map, 37–124 by projection, and the baseline's
//! extensor tendon slack freed from its bound, objective 59.885 → 59.850).
//! A parameter on a bound whose gradient points out of the box
//! is held there for the step (the active set). The Jacobian is by forward
//! finite differences of 10⁻⁶ of each parameter's range, stepping inwards at
//! an upper bound (seed 000 used sensitivity equations; with delays, splines
//! and clamps in the pipeline, finite differences are the robust choice).
//! (The `levenberg-marquardt` crate, used before, has no bounds; the bounded
//! solvers of `basin` or `scirs2-optimize` bring an ndarray stack for one routine.)
//!
//! Uncertainty (seed 000 Table 2 style): at the optimum, with the Jacobian J
//! of the unweighted torque residuals in the natural parameters,
//! cov = σ̂² (JᵀJ)⁻¹, σ̂² = RSS/(N − p); standard errors, 95 % intervals
//! (±1.96 SE) and the correlation matrix follow. The residual samples are
//! serially correlated, so these intervals are optimistic lower bounds.

use nalgebra::{DMatrix, DVector};
use serde::Serialize;
use std::fmt;

/// Why a refinement stopped (serialised as its sentence).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
#[serde(into = "String")]
pub enum Termination {
    /// The refinement was switched off.
    NotRun,
    /// The evaluation budget (the number given) ran out: not converged.
    Budget(usize),
    /// The residuals could not be evaluated at the start.
    FailedAtStart,
    /// The residuals could not be evaluated in a Jacobian column.
    FailedInJacobian,
    /// Converged: the projected gradient is zero.
    ProjectedGradientZero,
    /// Converged: the actual and predicted relative reductions are below the tolerance.
    ReductionBelowTolerance,
    /// Converged: the relative step is below the tolerance.
    StepBelowTolerance,
    /// Converged: no damping gives a reducing step.
    DampingExhausted,
}

impl Termination {
    /// Whether the refinement stopped on its evaluation budget rather than converging or failing.
    pub fn out_of_budget(self) -> bool {
        matches!(self, Termination::Budget(_))
    }
}

impl fmt::Display for Termination {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            Termination::NotRun => write!(f, "not run"),
            Termination::Budget(n) => write!(f, "evaluation budget ({n}) reached"),
            Termination::FailedAtStart => write!(f, "the residuals failed at the start"),
            Termination::FailedInJacobian => write!(f, "the residuals failed in a Jacobian column"),
            Termination::ProjectedGradientZero => write!(f, "converged: projected gradient zero"),
            Termination::ReductionBelowTolerance => write!(f, "converged: relative reduction below tolerance"),
            Termination::StepBelowTolerance => write!(f, "converged: step below tolerance"),
            Termination::DampingExhausted => write!(f, "converged: no reducing step (damping exhausted)"),
        }
    }
}

impl From<Termination> for String {
    fn from(t: Termination) -> String {
        t.to_string()
    }
}

/// Relative tolerance on the objective's reduction and on the step (MINPACK
/// `lmder1`'s recommended √ε, Moré et al. 1980 §2): the Jacobian is by
/// forward differences, so the objective is not known to better than that.
pub const MINPACK_TOLERANCE: f64 = 1.490_116_119_384_765_6e-8;

/// Forward-difference step, as a fraction of each parameter's range.
const JACOBIAN_STEP: f64 = 1e-6;

/// Refine `x0` (natural parameters within `bounds`) with at most
/// `max_evals` residual evaluations (Jacobian columns included), until the
/// objective's relative reduction (actual and predicted) or the relative
/// step falls below `tolerance`; returns the refined point, the evaluations
/// used and why the iteration stopped.
pub fn refine(residuals: &(dyn Fn(&[f64]) -> Option<Vec<f64>> + Sync), x0: &[f64], bounds: &[[f64; 2]], max_evals: usize, tolerance: f64) -> (Vec<f64>, usize, Termination) {
    let p = x0.len();
    let mut x: Vec<f64> = x0.iter().zip(bounds).map(|(v, b)| v.clamp(b[0], b[1])).collect();
    let Some(r0) = residuals(&x) else { return (x, 1, Termination::FailedAtStart) };
    let mut evals = 1;
    let mut r = DVector::from_vec(r0);
    let mut f = r.norm_squared();
    let range: Vec<f64> = bounds.iter().map(|b| b[1] - b[0]).collect();
    let mut mu: Option<f64> = None;
    let mut nu = 2.0;
    loop {
        if evals + p + 1 > max_evals {
            return (x, evals, Termination::Budget(max_evals));
        }
        // Jacobian in units of each parameter's range (columns comparable).
        let mut j = DMatrix::zeros(r.len(), p);
        for c in 0..p {
            let mut h = JACOBIAN_STEP * range[c];
            if x[c] + h > bounds[c][1] {
                h = -h;
            }
            let mut xp = x.clone();
            xp[c] += h;
            evals += 1;
            let Some(rc) = residuals(&xp) else { return (x, evals, Termination::FailedInJacobian) };
            for (i, v) in rc.iter().enumerate() {
                j[(i, c)] = (v - r[i]) / h * range[c];
            }
        }
        let g = j.transpose() * &r;
        // Active set: on a bound, pushed outwards by the gradient (a descent step −g).
        let at_lo = |c: usize| x[c] <= bounds[c][0];
        let at_hi = |c: usize| x[c] >= bounds[c][1];
        let free: Vec<usize> = (0..p).filter(|&c| !(at_lo(c) && g[c] > 0.0) && !(at_hi(c) && g[c] < 0.0)).collect();
        if free.is_empty() || free.iter().all(|&c| g[c] == 0.0) {
            return (x, evals, Termination::ProjectedGradientZero);
        }
        let jf = j.select_columns(free.iter());
        let a = jf.transpose() * &jf;
        let gf = DVector::from_iterator(free.len(), free.iter().map(|&c| g[c]));
        let diag: Vec<f64> = (0..free.len()).map(|i| a[(i, i)].max(1e-12 * a.diagonal().max())).collect();
        let mut m = mu.unwrap_or(1e-3);
        loop {
            let mut damped = a.clone();
            for (i, d) in diag.iter().enumerate() {
                damped[(i, i)] += m * d;
            }
            let Some(step) = damped.cholesky().map(|ch| ch.solve(&(-&gf))) else {
                m *= nu;
                nu *= 2.0;
                continue;
            };
            // The projected trial point and the step actually taken.
            let mut xt = x.clone();
            for (i, &c) in free.iter().enumerate() {
                xt[c] = (x[c] + step[i] * range[c]).clamp(bounds[c][0], bounds[c][1]);
            }
            let taken = DVector::from_iterator(free.len(), free.iter().map(|&c| (xt[c] - x[c]) / range[c]));
            let predicted = -2.0 * gf.dot(&taken) - (&a * &taken).dot(&taken);
            if evals + 1 > max_evals {
                return (x, evals, Termination::Budget(max_evals));
            }
            evals += 1;
            let trial = residuals(&xt).map(DVector::from_vec);
            let ft = trial.as_ref().map(|t| t.norm_squared()).filter(|v| v.is_finite()).unwrap_or(f64::INFINITY);
            if ft < f && predicted > 0.0 {
                let rho = (f - ft) / predicted;
                m *= (1.0 - (2.0 * rho - 1.0).powi(3)).max(1.0 / 3.0);
                nu = 2.0;
                mu = Some(m);
                // MINPACK's tests: actual and predicted relative reductions, and the relative step.
                let (reduction, predicted_reduction) = ((f - ft) / f, predicted / f);
                let moved = taken.norm();
                let size = free.iter().map(|&c| ((x[c] - bounds[c][0]) / range[c]).powi(2)).sum::<f64>().sqrt();
                x = xt;
                r = trial.expect("a finite trial");
                f = ft;
                if reduction <= tolerance && predicted_reduction <= tolerance {
                    return (x, evals, Termination::ReductionBelowTolerance);
                }
                if moved <= tolerance * (size + tolerance) {
                    return (x, evals, Termination::StepBelowTolerance);
                }
                break;
            }
            m *= nu;
            nu *= 2.0;
            if !m.is_finite() || m > 1e16 {
                return (x, evals, Termination::DampingExhausted);
            }
        }
    }
}

/// Standard errors and correlations at `x` from the unweighted residuals.
#[derive(Debug, Clone, PartialEq)]
pub struct Uncertainty {
    /// Standard error per parameter (natural units).
    pub std_error: Vec<f64>,
    /// Correlation matrix (row-major, p × p).
    pub correlation: Vec<Vec<f64>>,
    /// Residual standard deviation σ̂.
    pub sigma: f64,
}

/// Covariance of the estimate at `x` (forward differences of relative step 1e-4 of the range).
pub fn uncertainty(residuals: &(dyn Fn(&[f64]) -> Option<Vec<f64>> + Sync), x: &[f64], bounds: &[[f64; 2]]) -> Option<Uncertainty> {
    let r0 = residuals(x)?;
    let (m, p) = (r0.len(), x.len());
    let mut j = DMatrix::zeros(m, p);
    for c in 0..p {
        let h = 1e-4 * (bounds[c][1] - bounds[c][0]);
        let mut xp = x.to_vec();
        // Step inwards at an upper bound.
        let h = if xp[c] + h > bounds[c][1] { -h } else { h };
        xp[c] += h;
        let r = residuals(&xp)?;
        for i in 0..m {
            j[(i, c)] = (r[i] - r0[i]) / h;
        }
    }
    let rss: f64 = r0.iter().map(|r| r * r).sum();
    let sigma2 = rss / (m as f64 - p as f64).max(1.0);
    let jtj = j.transpose() * &j;
    // Two parameters that enter the model alike (Buchanan's γ₁ = γ₂: the
    // filter is symmetric in them) give equal Jacobian columns, and JᵀJ is
    // singular to the last bit: a ridge of 1e-12 of the largest diagonal
    // keeps every other parameter's error and gives those an unbounded one
    // (reported not identifiable) instead of no uncertainty at all.
    let inv = jtj.clone().try_inverse().or_else(|| {
        let ridge = 1e-12 * jtj.diagonal().max();
        let mut ridged = jtj.clone();
        for i in 0..p {
            ridged[(i, i)] += ridge;
        }
        ridged.try_inverse()
    })?;
    let cov = inv * sigma2;
    let se: Vec<f64> = (0..p).map(|i| cov[(i, i)].max(0.0).sqrt()).collect();
    let correlation = (0..p).map(|i| (0..p).map(|k| cov[(i, k)] / (se[i] * se[k]).max(1e-300)).collect()).collect();
    Some(Uncertainty { std_error: se, correlation, sigma: sigma2.sqrt() })
}

#[cfg(test)]
mod tests {
    use super::*;

    // Expected values: the sentences `refine` returned as strings before the
    // enum (calibration JSON files written then read the same).
    #[test]
    fn a_termination_serialises_as_its_sentence() {
        assert_eq!(serde_json::to_string(&Termination::Budget(300)).unwrap(), "\"evaluation budget (300) reached\"");
        assert_eq!(Termination::StepBelowTolerance.to_string(), "converged: step below tolerance");
        assert!(Termination::Budget(1).out_of_budget() && !Termination::ReductionBelowTolerance.out_of_budget());
    }

    // Analytic: a linear least-squares problem (r = x − 2) converges to 2 in
    // a few evaluations; with a budget of 2 it stops on the budget.
    #[test]
    fn refine_reports_convergence_or_the_budget() {
        let res = |x: &[f64]| Some(vec![x[0] - 2.0]);
        let (x, _, why) = refine(&res, &[0.0], &[[-10.0, 10.0]], 100, MINPACK_TOLERANCE);
        assert!((x[0] - 2.0).abs() < 1e-6, "{x:?}");
        assert!(!why.out_of_budget(), "{why}");
        let (_, evals, why) = refine(&res, &[0.0], &[[-10.0, 10.0]], 2, MINPACK_TOLERANCE);
        assert_eq!((evals, why), (1, Termination::Budget(2)));
    }

    // Analytic: a and b enter only as a + b (equal Jacobian columns, JᵀJ
    // exactly singular); c is decoupled from them, so its variance is
    // σ²/(1² + 0.5²) with σ² = RSS/(m − p) = 0.02/1 at x = (0.5, 0.5, 3).
    #[test]
    fn parameters_that_enter_alike_get_an_unbounded_error_and_the_rest_theirs() {
        let res = |x: &[f64]| Some(vec![x[0] + x[1] - 1.0, 2.0 * (x[0] + x[1]) - 2.1, x[2] - 3.0, 0.5 * x[2] - 1.4]);
        let u = uncertainty(&res, &[0.5, 0.5, 3.0], &[[0.0, 1.0], [0.0, 1.0], [0.0, 10.0]]).expect("an uncertainty");
        // (The ridge's conditioning, 10¹², costs c's error its fifth digit.)
        assert!((u.std_error[2] / (0.02f64 / 1.25).sqrt() - 1.0).abs() < 1e-4, "{:?}", u.std_error);
        assert!(u.std_error[0] > 1e3 && u.std_error[1] > 1e3, "{:?}", u.std_error);
        assert!((u.correlation[0][1] + 1.0).abs() < 1e-6, "{:?}", u.correlation);
    }
}
