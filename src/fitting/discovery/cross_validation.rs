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

/// Directions of the normal matrix (unit-norm columns) whose singular value is
/// below this fraction of the largest are not determined by the data and are
/// left out of every fold's refit (10⁻⁸ before). Measured: after the muscles'
/// curves were recalibrated on a session from De Groote muscles, two
/// directions sat at 4–6 × 10⁻⁶ of the largest (the curves' scales trading
/// with l_opt and l_ts), the others at ≥ 1.1 × 10⁻³ (one candidate's column
/// at 1.8 × 10⁻⁴); a fold's step along the first two is the linearisation's,
/// not the data's. Without the curves, the baseline's and the effects'
/// smallest were ≥ 4.8 × 10⁻³ of the largest: the tolerance changes only
/// fits with the curves in them.
pub const RELATIVE_RANK_TOLERANCE: f64 = 1e-4;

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
    /// Per parameter, the shifts from this point that stay inside its
    /// bounds: [lower − θ, upper − θ].
    pub limits: Vec<[f64; 2]>,
}

/// Residuals and Jacobian of `trials` at `x` (forward differences of 1e-4 of
/// each parameter's range, stepping inwards at an upper bound; zero columns
/// for fixed parameters).
pub fn linearise(model: &Model, params: &ParameterSet, trials: &[ReplayTrial], x: &[f64]) -> Option<Linearisation> {
    let objective = Objective::new(model, params, trials, true, false);
    let r0 = blocks(&objective, x)?;
    let bounds = params.bounds();
    let mut columns = Vec::with_capacity(x.len());
    for c in 0..x.len() {
        // A fixed parameter is never refitted: its column is not needed.
        if params.free[c].fixed {
            columns.push(r0.iter().map(|b| vec![0.0; b.len()]).collect());
            continue;
        }
        let h = 1e-4 * (bounds[c][1] - bounds[c][0]);
        let h = if x[c] + h > bounds[c][1] { -h } else { h };
        let mut xp = x.to_vec();
        xp[c] += h;
        let r = blocks(&objective, &xp)?;
        columns.push(r.iter().zip(&r0).map(|(a, b)| a.iter().zip(b).map(|(u, v)| (u - v) / h).collect()).collect());
    }
    let limits = bounds.iter().zip(x).map(|(b, v)| [b[0] - v, b[1] - v]).collect();
    Some(Linearisation { residuals: r0, columns, limits })
}

impl Linearisation {
    /// A fold's refit step inside the bounds, by an active set as the
    /// bounded refit would: solve for the free parameters; the one that
    /// leaves its bounds furthest (relative to its step) is held on that
    /// bound, its share moved to the right-hand side, and the rest re-solved,
    /// until every step is inside. Without the bounds, a candidate screened
    /// at "off" on its lower bound (a fatigue rate of 0) took negative values
    /// in every fold, and a fold of the muscles' curves from De Groote
    /// sessions (six scales that trade with each other) stepped far outside
    /// the ranges: a held-out "gain" of −298 % for a recalibration that
    /// lowered the validation RMSE 5.50 → 1.61 N m. (Shortening the whole
    /// step to the first bound instead lost the seed-3 torque offset: its
    /// drift, bounded at ±0.005 N m/s, cut the offset's step too.)
    fn bounded_step(&self, subset: &[usize], scale: &[f64], g: &DMatrix<f64>, b: &DVector<f64>, solve: &dyn Fn(DMatrix<f64>, DVector<f64>) -> DVector<f64>) -> DVector<f64> {
        let p = subset.len();
        let mut delta = DVector::zeros(p);
        let mut free: Vec<usize> = (0..p).filter(|&a| scale[a].is_finite()).collect();
        // Held parameters' steps, in the unit-norm coordinates.
        let mut held: Vec<(usize, f64)> = Vec::new();
        while !free.is_empty() {
            let mut rhs = b.select_rows(&free);
            for (i, &a) in free.iter().enumerate() {
                rhs[i] += held.iter().map(|&(h, d)| g[(a, h)] * d).sum::<f64>();
            }
            let step = solve(g.select_rows(&free).select_columns(&free), rhs);
            // The worst violation: how far outside its bound, as a fraction of its step.
            let mut worst: Option<(usize, f64, f64)> = None;
            for (i, &a) in free.iter().enumerate() {
                let (d, lim) = (step[i] / scale[a], self.limits[subset[a]]);
                let bound = if d > lim[1] {
                    lim[1]
                } else if d < lim[0] {
                    lim[0]
                } else {
                    continue;
                };
                if !bound.is_finite() {
                    continue;
                }
                let excess = (d - bound).abs() / d.abs().max(f64::MIN_POSITIVE);
                if worst.is_none_or(|w| excess > w.2) {
                    worst = Some((i, bound * scale[a], excess));
                }
            }
            match worst {
                Some((i, at_bound, _)) => {
                    held.push((free[i], at_bound));
                    free.remove(i);
                }
                None => {
                    for (i, &a) in free.iter().enumerate() {
                        delta[a] = step[i];
                    }
                    break;
                }
            }
        }
        for &(a, d) in &held {
            delta[a] = d;
        }
        delta
    }

    /// Leave-one-trial-out errors of the model whose free parameters are the
    /// columns `subset` of this linearisation; `fitted[k]` says whether trial
    /// k takes part in the fit. Each fold's refit is the Gauss–Newton step
    /// from this point with trial k left out; directions the data do not
    /// determine (singular values below [`RELATIVE_RANK_TOLERANCE`] of the
    /// largest, columns scaled to unit norm) are left out of it, and the
    /// step stays inside every parameter's bounds ([`Self::bounded_step`]).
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
                    let tol = RELATIVE_RANK_TOLERANCE * svd.singular_values.max();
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
            let delta = self.bounded_step(subset, &scale, &g, &b, &solve);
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
