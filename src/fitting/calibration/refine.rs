//! Local least-squares refinement by Levenberg–Marquardt (the
//! `levenberg-marquardt` crate, Moré's MINPACK algorithm) on the residual
//! vector whose squared sum is the objective. Bounds by transformation: the
//! optimiser works on z with θ = lo + (hi − lo)/(1 + e^{−z}). The Jacobian is
//! by forward finite differences (seed 000 used sensitivity equations; with
//! delays, splines and clamps in the pipeline, finite differences are the
//! robust choice — step 1e-5 of z).
//!
//! Uncertainty (seed 000 Table 2 style): at the optimum, with the Jacobian J
//! of the unweighted torque residuals in the natural parameters,
//! cov = σ̂² (JᵀJ)⁻¹, σ̂² = RSS/(N − p); standard errors, 95 % intervals
//! (±1.96 SE) and the correlation matrix follow. The residual samples are
//! serially correlated, so these intervals are optimistic lower bounds.

use levenberg_marquardt::{LeastSquaresProblem, LevenbergMarquardt};
use nalgebra_lm::{DMatrix, DVector, Dyn, Owned};

/// Map z ↦ θ within [lo, hi].
pub fn to_bounded(z: f64, b: [f64; 2]) -> f64 {
    b[0] + (b[1] - b[0]) / (1.0 + (-z).exp())
}

/// Map θ ↦ z (θ clamped just inside the bounds).
pub fn to_free(x: f64, b: [f64; 2]) -> f64 {
    let s = ((x - b[0]) / (b[1] - b[0])).clamp(1e-6, 1.0 - 1e-6);
    (s / (1.0 - s)).ln()
}

struct Problem<'a> {
    residuals: &'a (dyn Fn(&[f64]) -> Option<Vec<f64>> + Sync),
    bounds: &'a [[f64; 2]],
    z: DVector<f64>,
    evals: &'a std::cell::Cell<usize>,
}

impl Problem<'_> {
    fn theta(&self, z: &DVector<f64>) -> Vec<f64> {
        z.iter().zip(self.bounds).map(|(z, b)| to_bounded(*z, *b)).collect()
    }
}

impl LeastSquaresProblem<f64, Dyn, Dyn> for Problem<'_> {
    type ResidualStorage = Owned<f64, Dyn>;
    type JacobianStorage = Owned<f64, Dyn, Dyn>;
    type ParameterStorage = Owned<f64, Dyn>;

    fn set_params(&mut self, z: &DVector<f64>) {
        self.z.copy_from(z);
    }

    fn params(&self) -> DVector<f64> {
        self.z.clone()
    }

    fn residuals(&self) -> Option<DVector<f64>> {
        self.evals.set(self.evals.get() + 1);
        (self.residuals)(&self.theta(&self.z)).map(DVector::from_vec)
    }

    fn jacobian(&self) -> Option<DMatrix<f64>> {
        let r0 = (self.residuals)(&self.theta(&self.z))?;
        let p = self.z.len();
        let mut j = DMatrix::zeros(r0.len(), p);
        for c in 0..p {
            let mut z = self.z.clone();
            let h = 1e-5;
            z[c] += h;
            let r = (self.residuals)(&self.theta(&z))?;
            self.evals.set(self.evals.get() + 1);
            for i in 0..r0.len() {
                j[(i, c)] = (r[i] - r0[i]) / h;
            }
        }
        Some(j)
    }
}

/// Refine `x0` (natural parameters within `bounds`); returns the refined
/// point, the evaluations used and why the iteration stopped.
pub fn refine(residuals: &(dyn Fn(&[f64]) -> Option<Vec<f64>> + Sync), x0: &[f64], bounds: &[[f64; 2]], max_evals: usize) -> (Vec<f64>, usize, String) {
    let evals = std::cell::Cell::new(0);
    let z0 = DVector::from_iterator(x0.len(), x0.iter().zip(bounds).map(|(x, b)| to_free(*x, *b)));
    let problem = Problem { residuals, bounds, z: z0, evals: &evals };
    let (problem, report) = LevenbergMarquardt::new().with_patience((max_evals / (x0.len() + 1)).max(1)).minimize(problem);
    let x = problem.theta(&problem.z);
    (x, evals.get(), format!("{:?}", report.termination))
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
    let inv = jtj.try_inverse()?;
    let cov = inv * sigma2;
    let se: Vec<f64> = (0..p).map(|i| cov[(i, i)].max(0.0).sqrt()).collect();
    let correlation = (0..p).map(|i| (0..p).map(|k| cov[(i, k)] / (se[i] * se[k]).max(1e-300)).collect()).collect();
    Some(Uncertainty { std_error: se, correlation, sigma: sigma2.sqrt() })
}
