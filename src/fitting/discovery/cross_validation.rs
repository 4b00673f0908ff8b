//! The decision's evidence: blocked cross-validation by trial.
//!
//! Torque residuals at 2 ms are strongly autocorrelated (lag-1 ρ > 0.95), so
//! N samples are not N observations and a criterion on the raw N (AIC, BIC)
//! favours any extra parameter (DISCOVERY.md §2). The exchangeable unit is
//! the trial: each calibration trial is left out in turn, the model refitted
//! on the others and its held-out error measured. The refit of each fold is
//! the Gauss–Newton step from the full-data optimum (the one-step
//! approximation of leave-one-out, exact for a model linear in its
//! parameters near the optimum), so the K folds cost one Jacobian. Held-out
//! validation trials enter with their plain prediction error. Candidates are
//! compared by the per-trial differences of these held-out errors (a paired
//! test over trials), and the folds' parameter shifts give a jackknife
//! standard error of every parameter.

use nalgebra::{DMatrix, DVector};

use crate::fitting::calibration::ReplayTrial;
use crate::fitting::calibration::{Objective, ParameterSet};
use crate::model::Model;

/// Held-out errors of one fitted model.
#[derive(Debug, Clone, PartialEq)]
pub struct HeldOut {
    /// Per trial (in the order of the trials given): the weighted squared
    /// error predicted for it when it is left out (calibration trials) or
    /// never fitted (validation trials).
    pub errors: Vec<f64>,
    /// Jackknife standard error of each parameter over the left-out trials.
    pub jackknife_se: Vec<f64>,
    /// The Gauss–Newton step of the fit on every calibration trial (parameter units).
    pub full_step: Vec<f64>,
}

/// The weighted residual blocks (one per trial) of `trials` at `x`.
fn blocks(objective: &Objective, x: &[f64]) -> Option<Vec<Vec<f64>>> {
    let outs = objective.simulate(x).ok()?;
    Some(
        outs.iter()
            .zip(objective.trials)
            .zip(&objective.weights)
            .map(|((o, t), w)| {
                let s = w.sqrt();
                t.fit_errors(&o.torque).map(|e| s * e).collect()
            })
            .collect(),
    )
}

/// The residuals of a model and their Jacobian at one point, per trial.
#[derive(Debug, Clone)]
pub struct Linearisation {
    /// Weighted residual blocks r_k (one per trial).
    pub residuals: Vec<Vec<f64>>,
    /// Per parameter, per trial: ∂r_k/∂θ.
    pub columns: Vec<Vec<Vec<f64>>>,
}

/// Residuals and Jacobian of `trials` at `x` (forward differences of 1e-4 of
/// each parameter's range, stepping inwards at an upper bound).
pub fn linearise(model: &Model, params: &ParameterSet, trials: &[ReplayTrial], x: &[f64]) -> Option<Linearisation> {
    let objective = Objective::new(model, params, trials, true, false);
    let r0 = blocks(&objective, x)?;
    let bounds = params.bounds();
    let mut columns = Vec::with_capacity(x.len());
    for c in 0..x.len() {
        let h = 1e-4 * (bounds[c][1] - bounds[c][0]);
        let h = if x[c] + h > bounds[c][1] { -h } else { h };
        let mut xp = x.to_vec();
        xp[c] += h;
        let r = blocks(&objective, &xp)?;
        columns.push(r.iter().zip(&r0).map(|(a, b)| a.iter().zip(b).map(|(u, v)| (u - v) / h).collect()).collect());
    }
    Some(Linearisation { residuals: r0, columns })
}

impl Linearisation {
    /// Leave-one-trial-out errors of the model whose free parameters are the
    /// columns `subset` of this linearisation; `fitted[k]` says whether trial
    /// k takes part in the fit. Each fold's refit is the Gauss–Newton step
    /// from this point with trial k left out; directions the data do not
    /// determine (singular values below 1e-8 of the largest, columns scaled
    /// to unit norm) are left out of it.
    pub fn held_out(&self, subset: &[usize], fitted: &[bool]) -> HeldOut {
        let p = subset.len();
        // Unit-norm columns, so parameters of any unit compare; a column
        // without effect, or not finite, stays zero.
        let mut scale = Vec::with_capacity(p);
        let cols: Vec<Vec<Vec<f64>>> = subset
            .iter()
            .map(|&c| {
                let n = self.columns[c].iter().flatten().map(|v| v * v).sum::<f64>().sqrt();
                let ok = n.is_finite() && n > 1e-150;
                scale.push(if ok { n } else { f64::INFINITY });
                self.columns[c].iter().map(|b| b.iter().map(|v| if ok { v / n } else { 0.0 }).collect()).collect()
            })
            .collect();
        let r0 = &self.residuals;
        let nt = r0.len();
        let mut gk = Vec::with_capacity(nt);
        let mut bk = Vec::with_capacity(nt);
        for k in 0..nt {
            gk.push(DMatrix::from_fn(p, p, |a, b| cols[a][k].iter().zip(&cols[b][k]).map(|(u, v)| u * v).sum::<f64>()));
            bk.push(DVector::from_fn(p, |a, _| cols[a][k].iter().zip(&r0[k]).map(|(u, v)| u * v).sum::<f64>()));
        }
        let mut g_all = DMatrix::zeros(p, p);
        let mut b_all = DVector::zeros(p);
        for k in (0..nt).filter(|&k| fitted[k]) {
            g_all += &gk[k];
            b_all += &bk[k];
        }
        let solve = |g: DMatrix<f64>, b: DVector<f64>| -> DVector<f64> {
            nalgebra::linalg::SVD::try_new(g, true, true, 1e-14, 500)
                .and_then(|svd| {
                    let tol = 1e-8 * svd.singular_values.max();
                    svd.solve(&(-b), tol).ok()
                })
                .filter(|d| d.iter().all(|v| v.is_finite()))
                .unwrap_or_else(|| DVector::zeros(p))
        };
        let full = solve(g_all.clone(), b_all.clone());
        let full_step = (0..p).map(|a| full[a] / scale[a]).collect();
        let mut errors = Vec::with_capacity(nt);
        let mut shifts: Vec<Vec<f64>> = Vec::new();
        for k in 0..nt {
            let (g, b) = if fitted[k] { (&g_all - &gk[k], &b_all - &bk[k]) } else { (g_all.clone(), b_all.clone()) };
            let delta = solve(g, b);
            let e: f64 = r0[k].iter().enumerate().map(|(i, rv)| (rv + (0..p).map(|a| cols[a][k][i] * delta[a]).sum::<f64>()).powi(2)).sum();
            errors.push(e);
            if fitted[k] {
                shifts.push((0..p).map(|a| delta[a] / scale[a]).collect());
            }
        }
        let kf = shifts.len() as f64;
        let jackknife_se = (0..p)
            .map(|a| {
                if shifts.len() < 2 {
                    return f64::NAN;
                }
                let mean = shifts.iter().map(|s| s[a]).sum::<f64>() / kf;
                ((kf - 1.0) / kf * shifts.iter().map(|s| (s[a] - mean).powi(2)).sum::<f64>()).sqrt()
            })
            .collect();
        HeldOut { errors, jackknife_se, full_step }
    }
}

/// A paired comparison of two models' held-out errors over the same trials.
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize)]
pub struct Paired {
    /// Total held-out error of the reference (first) model.
    pub reference: f64,
    /// Total held-out error of the other model.
    pub other: f64,
    /// Relative gain (reference − other)/reference.
    pub gain: f64,
    /// Mean per-trial log ratio ln(e_ref/e_other) over its standard error (one-sided: > 0 favours the other model).
    pub z: f64,
    /// Trials the other model predicts better.
    pub better_trials: usize,
    /// Trials compared.
    pub trials: usize,
}

/// Compare `other` against `reference` trial by trial.
///
/// The gain is on the totals; the z is on the per-trial log ratios
/// ln(e_ref/e_other), the relative improvement of each trial. Trials differ
/// in scale by two orders (a passive sweep against a maximal hold, and the
/// weights by trial variance), so on raw differences one trial dominates
/// both the mean and the spread and z tends to 1 whatever the evidence; the
/// log ratio is scale-free and asks whether the trials improve consistently.
pub fn paired(reference: &[f64], other: &[f64]) -> Paired {
    let tiny = f64::MIN_POSITIVE;
    let d: Vec<f64> = reference.iter().zip(other).map(|(a, b)| (a.max(tiny) / b.max(tiny)).ln()).collect();
    let n = d.len().max(1) as f64;
    let mean = d.iter().sum::<f64>() / n;
    let sd = (d.iter().map(|v| (v - mean).powi(2)).sum::<f64>() / (n - 1.0).max(1.0)).sqrt();
    let (r, o): (f64, f64) = (reference.iter().sum(), other.iter().sum());
    Paired {
        reference: r,
        other: o,
        gain: if r > 0.0 { (r - o) / r } else { 0.0 },
        z: if sd > 0.0 {
            mean / (sd / n.sqrt())
        } else if mean > 0.0 {
            f64::INFINITY
        } else {
            0.0
        },
        better_trials: reference.iter().zip(other).filter(|(a, b)| a > b).count(),
        trials: d.len(),
    }
}
