//! The discrepancy workflow: where simulation and measurement disagree, which
//! physiological effect the model is missing, and how much adding it closes
//! the gap.
//!
//! 1. **Baseline.** Calibrate the model as it is (seed 003's parameter set).
//! 2. **Signatures.** For every candidate effect, the linearised change of
//!    the simulated torque when the effect is switched on — the Jacobian of
//!    the torque with respect to the effect's parameters at "off", by finite
//!    differences — is regressed on the baseline's residuals. The fraction of
//!    residual variance it explains is the effect's signature score (a
//!    residual that grows with the work done says `history`, one that grows
//!    with the time spent active says `fatigue`, …; REFERENCE §5's table).
//! 3. **Tests.** The best-scoring candidates are added by name, their
//!    parameters freed with the baseline's, and the model recalibrated (from
//!    the baseline optimum, Levenberg–Marquardt). An effect is named missing
//!    when it lowers the Akaike criterion by more than 10
//!    (ΔAIC = N ln(RSS₁/RSS₀) + 2Δp) and improves the held-out trials.
//! 4. **Report.** Scores, tests, the named effect, its fitted parameters and
//!    the gap before and after, on calibration and validation trials.

use serde::Serialize;

use super::calibration::{calibrate_replays, prepare, CalibrationConfig, CalibrationResult, Objective, ParameterSet, ParameterSpec};
use crate::error::{Error, Result};
use crate::model::{Model, PotentiationParams};
use crate::protocol::trial::Trial;

/// Time constants brachium assumes for potentiation when discovery frees its
/// gain (build-up 1 s, decay 60 s: post-activation potentiation lasts minutes).
pub const POTENTIATION_TIMES: PotentiationParams = PotentiationParams { gain: 0.0, tau_on_s: 1.0, tau_off_s: 60.0 };

/// A candidate effect and the parameters that switch it on.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Candidate {
    /// Effect name (as in model files).
    pub effect: String,
    /// Parameters freed when it is tested (start at "off").
    pub parameters: Vec<ParameterSpec>,
}

/// The candidates brachium tests: work-based history (shortening and
/// stretch work separately, per muscle group), three-compartment fatigue and
/// potentiation.
pub fn candidates() -> Vec<Candidate> {
    let p = |name: &str, group: &str, range: [f64; 2]| ParameterSpec { name: name.into(), group: group.into(), range, relative: false, start: Some(0.0) };
    vec![
        Candidate {
            effect: "history".into(),
            parameters: vec![
                p("history.k_shortening", "flexors", [-20.0, 20.0]),
                p("history.k_shortening", "extensors", [-20.0, 20.0]),
                p("history.k_stretch", "flexors", [-20.0, 20.0]),
                p("history.k_stretch", "extensors", [-20.0, 20.0]),
            ],
        },
        Candidate { effect: "fatigue".into(), parameters: vec![p("fatigue.f", "all", [0.0, 0.2])] },
        Candidate { effect: "potentiation".into(), parameters: vec![p("potentiation.gain", "all", [0.0, 2.0])] },
    ]
}

/// How much of the baseline residual a candidate's linearised effect explains.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Signature {
    /// Effect.
    pub effect: String,
    /// Fraction of the residual sum of squares explained (0–1).
    pub explained: f64,
    /// Least-squares coefficients of the Jacobian columns (parameter units).
    pub coefficients: Vec<f64>,
}

/// The recalibration with one candidate added.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct EffectTest {
    /// Effect.
    pub effect: String,
    /// Residual sum of squares before and after (N² m², calibration trials).
    pub rss: (f64, f64),
    /// ΔAIC (negative favours the effect).
    pub delta_aic: f64,
    /// Mean validation RMSE before and after (N m).
    pub validation_rmse: (f64, f64),
    /// Mean calibration RMSE before and after (N m).
    pub calibration_rmse: (f64, f64),
    /// Fitted effect parameters (label, value).
    pub parameters: Vec<(String, f64)>,
}

/// Result of the workflow.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Discovery {
    /// Baseline calibration.
    pub baseline: CalibrationResult,
    /// Signature scores, best first.
    pub signatures: Vec<Signature>,
    /// Recalibrations with each tested candidate.
    pub tests: Vec<EffectTest>,
    /// The effect named missing, if any.
    pub missing: Option<String>,
    /// Calibration with the missing effect added (the baseline's if none).
    pub improved: CalibrationResult,
    /// The configuration of the improved calibration.
    #[serde(skip)]
    pub improved_config: Option<CalibrationConfig>,
}

fn mean_rmse(r: &CalibrationResult, calibration: bool) -> f64 {
    let v: Vec<f64> = r.trials.iter().filter(|t| t.calibration == calibration).map(|t| t.rmse).collect();
    if v.is_empty() { f64::NAN } else { v.iter().sum::<f64>() / v.len() as f64 }
}

fn rss(r: &CalibrationResult, replays_n: &[(String, usize)]) -> f64 {
    r.trials.iter().filter(|t| t.calibration).map(|t| t.rmse * t.rmse * replays_n.iter().find(|(n, _)| *n == t.name).map(|x| x.1).unwrap_or(0) as f64).sum()
}

/// Run the workflow on `trials` from `model` with `config` (its parameters are the baseline set).
pub fn discover(model: &Model, trials: &[Trial], config: &CalibrationConfig, progress: &dyn Fn(&str)) -> Result<Discovery> {
    let replays = prepare(model, trials, config.replay_dt_s)?;
    progress("baseline calibration");
    let baseline = calibrate_replays(model, &replays, config, &|_, _| {})?;
    let cal: Vec<_> = replays.iter().filter(|t| config.calibrate.iter().any(|p| super::calibration::matches(p, &t.name))).cloned().collect();
    let sizes: Vec<(String, usize)> = cal.iter().map(|t| (t.name.clone(), t.len())).collect();
    let n_samples: usize = sizes.iter().map(|s| s.1).sum();
    let x_base: Vec<f64> = baseline.estimates.iter().map(|e| e.value).collect();
    // Signatures.
    progress("signatures");
    let mut signatures = Vec::new();
    for c in candidates() {
        let mut cfg = config.clone();
        for (p, v) in cfg.parameters.iter_mut().zip(&x_base) {
            p.start = Some(*v);
        }
        cfg.parameters.extend(c.parameters.clone());
        let ps = ParameterSet::new(model, &cfg);
        let obj = Objective::new(model, &ps, &cal, false, false);
        let mut x0 = x_base.clone();
        x0.extend(c.parameters.iter().map(|_| 0.0));
        let r0 = obj.raw_residuals(&x0).ok_or_else(|| Error::Numerical { context: "discovery".into(), message: "baseline replay failed".into() })?;
        let mut cols = Vec::new();
        for (j, p) in c.parameters.iter().enumerate() {
            let h = 1e-3 * (p.range[1] - p.range[0]);
            let mut x = x0.clone();
            let idx = x_base.len() + j;
            // Step into the range from "off".
            x[idx] = if p.range[1] > 0.0 { h } else { -h };
            let r = obj.raw_residuals(&x).ok_or_else(|| Error::Numerical { context: "discovery".into(), message: "replay failed".into() })?;
            cols.push(r.iter().zip(&r0).map(|(a, b)| (a - b) / x[idx]).collect::<Vec<f64>>());
        }
        // Least squares: minimise |r0 + J β|² (the residual is simulated − measured).
        let m = cols.len();
        let jtj = nalgebra::DMatrix::from_fn(m, m, |a, b| cols[a].iter().zip(&cols[b]).map(|(x, y)| x * y).sum::<f64>());
        let jtr = nalgebra::DVector::from_fn(m, |a, _| -cols[a].iter().zip(&r0).map(|(x, y)| x * y).sum::<f64>());
        let beta = jtj.clone().pseudo_inverse(1e-12).map(|inv| inv * &jtr).unwrap_or_else(|_| nalgebra::DVector::zeros(m));
        let fitted: f64 = (0..r0.len()).map(|i| (r0[i] + (0..m).map(|a| cols[a][i] * beta[a]).sum::<f64>()).powi(2)).sum();
        let total: f64 = r0.iter().map(|v| v * v).sum();
        signatures.push(Signature { effect: c.effect.clone(), explained: (1.0 - fitted / total).clamp(0.0, 1.0), coefficients: beta.iter().copied().collect() });
    }
    signatures.sort_by(|a, b| b.explained.total_cmp(&a.explained));
    // Tests: the candidates explaining at least 5 % of the residual, best first.
    let rss0 = rss(&baseline, &sizes);
    let mut tests = Vec::new();
    let mut best: Option<(f64, CalibrationResult, CalibrationConfig, String)> = None;
    for s in signatures.iter().filter(|s| s.explained >= 0.05) {
        progress(&format!("testing {}", s.effect));
        let c = candidates().into_iter().find(|c| c.effect == s.effect).expect("candidate");
        let mut cfg = config.clone();
        for (p, v) in cfg.parameters.iter_mut().zip(&x_base) {
            p.start = Some(*v);
        }
        for (p, b) in c.parameters.iter().zip(&s.coefficients) {
            let mut p = p.clone();
            p.start = Some(b.clamp(p.range[0], p.range[1]));
            cfg.parameters.push(p);
        }
        cfg.annealing.max_evals = 1;
        cfg.refine.max_evals = cfg.refine.max_evals.max(600);
        let r = calibrate_replays(model, &replays, &cfg, &|_, _| {})?;
        let rss1 = rss(&r, &sizes);
        let delta_aic = n_samples as f64 * (rss1 / rss0).ln() + 2.0 * c.parameters.len() as f64;
        let params = r.estimates.iter().skip(x_base.len()).map(|e| (e.label.clone(), e.value)).collect();
        tests.push(EffectTest {
            effect: c.effect.clone(),
            rss: (rss0, rss1),
            delta_aic,
            validation_rmse: (mean_rmse(&baseline, false), mean_rmse(&r, false)),
            calibration_rmse: (mean_rmse(&baseline, true), mean_rmse(&r, true)),
            parameters: params,
        });
        let validated = !(mean_rmse(&r, false) > mean_rmse(&baseline, false));
        if delta_aic < -10.0 && validated && best.as_ref().is_none_or(|b| delta_aic < b.0) {
            best = Some((delta_aic, r, cfg, c.effect.clone()));
        }
    }
    let (missing, improved, improved_config) = match best {
        Some((_, r, cfg, name)) => (Some(name), r, Some(cfg)),
        None => (None, baseline.clone(), None),
    };
    Ok(Discovery { baseline, signatures, tests, missing, improved, improved_config })
}

/// The discovery report (markdown).
pub fn markdown(d: &Discovery) -> String {
    let mut s = String::from("<!-- generated by brachium discover -->\n# Discrepancy report\n\n");
    match &d.missing {
        Some(e) => s.push_str(&format!("**Missing effect: `{e}`.** Adding it to the model closes the gap below.\n\n")),
        None => s.push_str("**No candidate effect explains the residual better than the baseline model.**\n\n"),
    }
    s.push_str("## Residual signatures (baseline calibration)\n\n| effect | residual explained | coefficients |\n|---|---|---|\n");
    for g in &d.signatures {
        s.push_str(&format!("| {} | {:.1} % | {} |\n", g.effect, 100.0 * g.explained, g.coefficients.iter().map(|c| format!("{c:.4}")).collect::<Vec<_>>().join(", ")));
    }
    s.push_str("\n## Recalibration with each candidate\n\n| effect | RSS before → after | ΔAIC | calibration RMSE (N m) | validation RMSE (N m) | parameters |\n|---|---|---|---|---|---|\n");
    for t in &d.tests {
        s.push_str(&format!(
            "| {} | {:.1} → {:.1} | {:.1} | {:.3} → {:.3} | {:.3} → {:.3} | {} |\n",
            t.effect,
            t.rss.0,
            t.rss.1,
            t.delta_aic,
            t.calibration_rmse.0,
            t.calibration_rmse.1,
            t.validation_rmse.0,
            t.validation_rmse.1,
            t.parameters.iter().map(|(n, v)| format!("{n} = {v:.4}")).collect::<Vec<_>>().join(", ")
        ));
    }
    s.push_str("\n## Per trial, baseline → with the effect\n\n| trial | set | RMSE before | RMSE after |\n|---|---|---|---|\n");
    for (a, b) in d.baseline.trials.iter().zip(&d.improved.trials) {
        s.push_str(&format!("| {} | {} | {:.3} | {:.3} |\n", a.name, if a.calibration { "calibration" } else { "validation" }, a.rmse, b.rmse));
    }
    s
}
