//! Simulated annealing after Corana, Marchesi, Martini & Ridella (1987, ACM
//! TOMS 13:262) with Goffe, Ferrier & Rogers' (1994) bookkeeping, as CEINMS
//! calibrates: one coordinate moved at a time by a uniform step within ±V_h,
//! Metropolis acceptance, every N_S cycles each V_h rescaled towards a 40–60 %
//! acceptance ratio (c = 2), N_T such adjustments per temperature, then
//! T ← r_T T and a restart from the best point; stop when the best of the
//! last N_ε temperatures changed by less than ε (relative) or the evaluation
//! budget is spent. Points leaving the bounds are redrawn uniformly inside
//! them (Corana's rule).
//!
//! Written here rather than taken from argmin: argmin's `SimulatedAnnealing`
//! has no per-coordinate step vector adapted to the acceptance ratio nor
//! Corana's N_ε stopping rule, which are what make CEINMS's calibration
//! converge without tuning.

use rand::{RngExt, SeedableRng};
use rand_chacha::ChaCha8Rng;

use super::config::AnnealingSettings;

/// Result of an annealing run.
#[derive(Debug, Clone, PartialEq)]
pub struct AnnealingResult {
    /// Best point.
    pub x: Vec<f64>,
    /// Best objective.
    pub f: f64,
    /// Objective evaluations.
    pub evaluations: usize,
    /// Temperatures visited.
    pub temperatures: usize,
}

/// Minimise `f` within `bounds` from `x0`. `report(evals, best)` is called
/// after every evaluation (for progress bars).
pub fn anneal(f: &dyn Fn(&[f64]) -> f64, x0: &[f64], bounds: &[[f64; 2]], s: &AnnealingSettings, seed: u64, report: &dyn Fn(usize, f64)) -> AnnealingResult {
    let n = x0.len();
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    let mut x = x0.to_vec();
    let mut fx = f(&x);
    let mut evals = 1;
    let (mut xbest, mut fbest) = (x.clone(), fx);
    let mut v: Vec<f64> = bounds.iter().map(|b| 0.5 * (b[1] - b[0])).collect();
    let mut t = s.t0 * fx.abs().max(1e-12);
    let mut history: Vec<f64> = Vec::new();
    let mut temperatures = 0;
    'outer: loop {
        for _ in 0..s.nt {
            let mut accepted = vec![0usize; n];
            for _ in 0..s.ns {
                for h in 0..n {
                    let mut xp = x.clone();
                    let r: f64 = rng.random::<f64>() * 2.0 - 1.0;
                    xp[h] = x[h] + r * v[h];
                    if xp[h] < bounds[h][0] || xp[h] > bounds[h][1] {
                        xp[h] = bounds[h][0] + rng.random::<f64>() * (bounds[h][1] - bounds[h][0]);
                    }
                    let fp = f(&xp);
                    evals += 1;
                    let accept = fp <= fx || {
                        let p = ((fx - fp) / t).exp();
                        rng.random::<f64>() < p
                    };
                    if accept {
                        x = xp;
                        fx = fp;
                        accepted[h] += 1;
                        if fx < fbest {
                            fbest = fx;
                            xbest = x.clone();
                        }
                    }
                    report(evals, fbest);
                    if evals >= s.max_evals {
                        break 'outer;
                    }
                }
            }
            // Corana's step adjustment, c = 2.
            for h in 0..n {
                let ratio = accepted[h] as f64 / s.ns as f64;
                if ratio > 0.6 {
                    v[h] *= 1.0 + 2.0 * (ratio - 0.6) / 0.4;
                } else if ratio < 0.4 {
                    v[h] /= 1.0 + 2.0 * (0.4 - ratio) / 0.4;
                }
                v[h] = v[h].min(bounds[h][1] - bounds[h][0]);
            }
        }
        temperatures += 1;
        history.push(fbest);
        let k = s.n_eps;
        if history.len() > k {
            let last = history[history.len() - 1];
            let stable = history[history.len() - 1 - k..].iter().all(|h| (h - last).abs() <= s.eps * last.abs().max(1e-12));
            if stable {
                break;
            }
        }
        t *= s.rt;
        x = xbest.clone();
        fx = fbest;
    }
    AnnealingResult { x: xbest, f: fbest, evaluations: evals, temperatures }
}
