//! The hidden-effect benchmark of the discrepancy workflow: synthetic
//! sessions ([`super::synthetic`]) hiding each effect and each control are
//! discovered blind ([`super::discovery`] sees only the trial files' data),
//! and the answers are scored against what was hidden: the confusion
//! matrix, the named effect's parameter against its true value, and the
//! held-out gap (validation RMSE minus the clean control's) before and after.

use std::path::Path;

use serde::Serialize;

use super::calibration::CalibrationConfig;
use super::discovery::{Answer, Discovery, DiscoveryOptions, discover, mean_rmse};
use super::synthetic::{HIDDEN_EFFECTS, HiddenEffect, SyntheticSubject, benchmark_subject, discovery_session, write_session};
use crate::error::Result;
use crate::model::{ContractionModel, Model};
use crate::protocol::trial::Trial;

/// One blind run of the benchmark.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Case {
    /// What was hidden.
    pub hidden: String,
    /// Its value.
    pub value: f64,
    /// Seed of the session.
    pub seed: u64,
    /// The workflow's answer (`none`, `X`, `X + Y`, `X or Y`).
    pub answer: String,
    /// Right: "none" for a control, exactly the hidden effect otherwise.
    pub right: bool,
    /// The named effect's main parameter: (label, fitted, true), if it was named.
    pub parameter: Option<(String, f64, f64)>,
    /// Whether that parameter is within tolerance (15 %, delay 10 ms, offsets 1° / 0.3 N m).
    pub parameter_ok: Option<bool>,
    /// An effect the true muscles carry themselves ([`intrinsic_effects`]),
    /// named: (effect, fitted, true).
    pub intrinsic: Option<(String, f64, f64)>,
    /// That effect's parameter within its tolerance.
    pub intrinsic_ok: Option<bool>,
    /// Mean validation RMSE of the baseline and of the improved model (N m).
    pub validation_rmse: (f64, f64),
    /// Discovery time (s).
    pub seconds: f64,
}

/// The tolerance on an estimate, given the true value.
pub type Tolerance = fn(f64) -> f64;

/// The main parameter of an effect: (label prefix in the estimates, tolerance given the true value).
pub fn main_parameter(effect: &str) -> Option<(&'static str, Tolerance)> {
    fn rel(v: f64) -> f64 {
        0.15 * v.abs()
    }
    Some(match effect {
        "delay" => ("delay", |_| 0.010),
        "activation_nonlinearity" => ("shape_factor", rel),
        "activation_dynamics" => ("activation_dynamics.tau_deact", rel),
        "length_dependent_activation" => ("length_dependent_activation.lambda", rel),
        "history" => ("history.k_shortening[flexors]", rel),
        "fatigue" => ("fatigue.f", rel),
        "session_fatigue" => ("session_fatigue.f", rel),
        "session_potentiation" => ("session_potentiation.gain", rel),
        "angle_offset" => ("angle_offset_deg", |v| (0.15 * v.abs()).max(1.0)),
        "torque_offset" => ("torque_offset", |v| (0.15 * v.abs()).max(0.3)),
        "gravity_correction_error" => ("gravity_correction_error", rel),
        _ => return None,
    })
}

/// Effects the true muscles carry themselves, whatever the session hides:
/// (effect, true value of its main parameter). Lloyd & Besier 2003's
/// muscles shift l_opt with activation, l_opt(a) = l_opt (γ (1 − a) + 1)
/// (CEINMS's `percentageChange` γ, 0.15) — the `length_dependent_activation`
/// candidate with λ = γ — so every session from them has it, and a model
/// without it lacks it.
pub fn intrinsic_effects(model: &Model, truth: Option<ContractionModel>) -> Vec<(&'static str, f64)> {
    match truth {
        Some(ContractionModel::Lloyd2003 | ContractionModel::Lloyd2003Integrated | ContractionModel::Lloyd2003Stiff) => {
            let default = crate::model::Lloyd2003Params::default().percentage_change;
            let gamma = model.mtcs.first().and_then(|m| m.contraction_params.lloyd2003.as_ref()).map_or(default, |p| p.percentage_change);
            if gamma > 0.0 { vec![("length_dependent_activation", gamma)] } else { Vec::new() }
        }
        _ => Vec::new(),
    }
}

/// The fitted main parameter of `effect` in the improved model: (label, value).
fn fitted_main_parameter(effect: &str, d: &Discovery) -> Option<(String, f64)> {
    let (label, _) = main_parameter(effect)?;
    d.improved.estimates.iter().find(|e| e.label == label || e.label == format!("{label}[all]")).map(|e| (e.label.clone(), e.value))
}

/// Score discovery `d` of a session hiding `hidden` at `value`. `intrinsic`:
/// what the true muscles carry themselves ([`intrinsic_effects`]); the right
/// answer is the hidden effect ("none" for a control) with or without them:
/// the data have them, and the fitted model lacks them. Their parameters are
/// scored as a hidden effect's are, apart from the answer
/// ([`Case::intrinsic_ok`]). (Until 2026-12-24 an intrinsic effect counted
/// only with its parameter within tolerance, when l_opt(a) shifted Thelen's
/// fixed curve and came back three times too large.)
pub fn score(hidden: &HiddenEffect, value: f64, seed: u64, intrinsic: &[(&str, f64)], d: &Discovery) -> Case {
    let intrinsic_named: Option<(String, f64, f64)> =
        intrinsic.iter().find(|(name, _)| d.missing.iter().any(|m| m.name() == *name)).and_then(|(name, truth)| fitted_main_parameter(name, d).map(|(_, v)| (name.to_string(), v, *truth)));
    let right = match &d.answer {
        Answer::NoMissingEffect => hidden.control,
        Answer::Missing { effects } => {
            let rest: Vec<&str> = effects.iter().map(|e| e.name()).filter(|n| !intrinsic.iter().any(|(i, _)| i == n)).collect();
            if hidden.control { rest.is_empty() } else { rest == [hidden.name] }
        }
        Answer::Ambiguous { .. } => false,
    };
    let parameter = if d.missing.iter().any(|m| m.name() == hidden.name) { fitted_main_parameter(hidden.name, d).map(|(label, v)| (label, v, value)) } else { None };
    let parameter_ok = parameter.as_ref().and_then(|(_, v, t)| main_parameter(hidden.name).map(|(_, tol)| (v - t).abs() <= tol(*t)));
    let intrinsic_ok = intrinsic_named.as_ref().and_then(|(n, v, t)| main_parameter(n).map(|(_, tol)| (v - t).abs() <= tol(*t)));
    Case {
        hidden: hidden.name.into(),
        value,
        seed,
        answer: d.answer.label(),
        right,
        parameter,
        parameter_ok,
        intrinsic: intrinsic_named,
        intrinsic_ok,
        validation_rmse: (mean_rmse(&d.baseline, false), mean_rmse(&d.improved, false)),
        seconds: d.timings.total_s,
    }
}

/// Write the session hiding `hidden` (its default value) for `seed` into
/// `dir`, load it as a user's trial files and discover blind. `truth`: the
/// true muscles' contraction model, when it is not the model file's (a
/// session from "another simulator"). `progress` receives discovery's
/// progress messages.
pub fn run_case(model: &Model, hidden: &HiddenEffect, seed: u64, dir: &Path, options: &DiscoveryOptions, truth: Option<ContractionModel>, progress: &dyn Fn(&str)) -> Result<(Case, Discovery)> {
    let value = hidden.default_value;
    let subject = SyntheticSubject { truth_contraction: truth, ..benchmark_subject(hidden, value, seed)? };
    let paths = write_session(model, &subject, &discovery_session(model, seed), dir, true)?;
    let trials: Vec<Trial> = paths.iter().map(|p| Trial::load(p, model)).collect::<Result<_>>()?;
    let d = discover(model, &trials, &CalibrationConfig::default_config(), options, progress)?;
    Ok((score(hidden, value, seed, &intrinsic_effects(model, truth), &d), d))
}

/// The hidden effects by name (all when `names` is empty).
pub fn hidden_effects(names: &[&str]) -> Vec<HiddenEffect> {
    HIDDEN_EFFECTS.iter().filter(|h| names.is_empty() || names.contains(&h.name)).copied().collect()
}

/// The confusion matrix of `cases` as markdown: hidden (rows) × answer (columns).
pub fn confusion_matrix(cases: &[Case]) -> String {
    let mut answers: Vec<String> = cases.iter().map(|c| c.answer.clone()).collect();
    answers.sort();
    answers.dedup();
    let mut hidden: Vec<String> = Vec::new();
    for c in cases {
        if !hidden.contains(&c.hidden) {
            hidden.push(c.hidden.clone());
        }
    }
    let mut s = format!("| hidden \\ answer | {} |\n|---|{}\n", answers.join(" | "), "---|".repeat(answers.len()));
    for h in &hidden {
        s.push_str(&format!("| {h} |"));
        for a in &answers {
            let n = cases.iter().filter(|c| &c.hidden == h && &c.answer == a).count();
            s.push_str(&if n > 0 { format!(" {n} |") } else { " · |".to_string() });
        }
        s.push('\n');
    }
    s
}

/// Held-out gap of each effect case against the clean control of its seed:
/// (validation RMSE − clean's) before and after, and the fraction closed.
pub fn gap_closed(cases: &[Case], case: &Case) -> Option<(f64, f64, f64)> {
    let clean = cases.iter().find(|c| c.hidden == "none" && c.seed == case.seed)?;
    let floor = clean.validation_rmse.0.min(clean.validation_rmse.1);
    let before = case.validation_rmse.0 - floor;
    let after = case.validation_rmse.1 - floor;
    Some((before, after, if before > 0.0 { 1.0 - after / before } else { f64::NAN }))
}

/// The floor the EMG permits (DISCOVERY.md §5): the mean calibration and
/// validation RMSE (N m) of the *true* subject replayed on its own recorded
/// EMG — nothing calibrated — over the session in `dir` written for
/// `hidden` and `seed` by [`run_case`].
/// The EMG is processed with the chain discovery uses (`options.envelope`).
pub fn oracle_rmse(model: &Model, hidden: &HiddenEffect, seed: u64, dir: &Path, options: &DiscoveryOptions, truth: Option<ContractionModel>) -> Result<(f64, f64)> {
    use super::calibration::{ParameterSpec, calibrate};
    let subject = SyntheticSubject { truth_contraction: truth, ..benchmark_subject(hidden, hidden.default_value, seed)? };
    let truth = super::synthetic::true_model(model, &subject);
    let paths: Vec<_> = std::fs::read_dir(dir).map_err(|e| crate::error::Error::io(dir, e))?.filter_map(|e| e.ok().map(|e| e.path())).filter(|p| p.extension().is_some_and(|x| x == "toml")).collect();
    let mut paths = paths;
    paths.sort();
    let trials: Vec<Trial> = paths.iter().map(|p| Trial::load_with_chain(p, &truth, options.envelope)).collect::<Result<_>>()?;
    let names: Vec<String> = trials.iter().map(|t| t.file.name.clone()).collect();
    let mut cfg = super::discovery::baseline_config(&CalibrationConfig::default_config(), &names);
    cfg.replay_dt_s = options.replay_dt_s;
    cfg.buchanan = subject.buchanan;
    // One parameter without effect at its only value: the replay at the truth.
    cfg.parameters = vec![ParameterSpec { name: crate::fitting::calibration::Parameter::TorqueOffset, group: "all".into(), range: [-1e-9, 1e-9], relative: false, start: Some(0.0), fixed: false }];
    cfg.annealing.max_evals = 1;
    cfg.refine.enabled = false;
    let r = calibrate(&truth, &trials, &cfg, &|_, _| {})?;
    Ok((mean_rmse(&r, true), mean_rmse(&r, false)))
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Lloyd & Besier 2003's muscles carry l_opt(a) with CEINMS's γ = 0.15
    /// (`Lloyd2003Params::default`); Thelen's and De Groote's carry nothing.
    #[test]
    fn lloyd_muscles_carry_length_dependent_activation() {
        let model = Model::load(std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("models/arm26")).unwrap();
        for m in [ContractionModel::Lloyd2003, ContractionModel::Lloyd2003Integrated, ContractionModel::Lloyd2003Stiff] {
            assert_eq!(intrinsic_effects(&model, Some(m)), vec![("length_dependent_activation", 0.15)]);
        }
        for m in [None, Some(ContractionModel::Thelen2003), Some(ContractionModel::DeGroote2016), Some(ContractionModel::Haeufle2014), Some(ContractionModel::Mujoco)] {
            assert!(intrinsic_effects(&model, m).is_empty());
        }
    }
}
