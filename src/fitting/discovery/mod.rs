//! The discrepancy workflow: where simulation and measurement disagree,
//! which effect the model is missing, and how much adding it closes the gap.
//!
//! 1. **Baseline.** Calibrate the model without any candidate effect: the
//!    calibration file's parameters less those a candidate owns (d, A and the
//!    effect constants; with the default file, strength, tendon slack and
//!    optimal fibre length per group and the Buchanan poles γ₁, γ₂), with no
//!    electromechanical delay. Trials the file names for validation are held
//!    out; every other trial calibrates. Then the torque error model
//!    σ² = a + b τ̂² ([`ErrorModel`]) is fitted (a from the torque's
//!    successive differences, b from the baseline's residuals) —
//!    the EMG amplitude's relative error reaches the torque multiplied by the
//!    active force (DISCOVERY.md §5) — every step is weighted by 1/σ, every
//!    trial alike, and the baseline refitted; all later fits and held-out
//!    errors use these weights (`error_model`, on by default).
//!
//!    **Muscle model** ([`muscle_model`]), before the error model: the
//!    unweighted baseline is refitted in the other published muscle model
//!    (Thelen 2003 ↔ De Groote 2016, the Hill parameters kept) and the model
//!    switched when that predicts the held-out trials better by the effects'
//!    own test — structure, never named missing (`compare_muscle_models`).
//! 2. **Screening.** One Jacobian of the residuals in the baseline and every
//!    candidate's parameters at "off" gives, for each candidate, the held-out
//!    error of its linearised refit ([`cross_validation`]); the most promising
//!    candidates go on.
//! 3. **Tests.** Each is added by name, its parameters freed with the
//!    baseline's, the model recalibrated from the baseline optimum
//!    (Levenberg–Marquardt), and its held-out errors compared trial by trial
//!    with the current model's: blocked cross-validation by trial, not an
//!    information criterion on ~10⁵ autocorrelated samples (DISCOVERY.md §2).
//! 4. **Decision.** The best candidate is named missing when it predicts the
//!    held-out trials better by at least `min_gain`, the paired test over
//!    trials gives z ≥ `z_threshold` and the never-fitted validation trials
//!    are predicted no worse (mean RMSE); when the runner-up passes too and the
//!    two cannot be told apart (paired z < 1 between them), the answer is
//!    "X or Y" with the trial that would separate them. Forward selection
//!    then tries the remaining candidates on the improved model, up to
//!    `max_effects`. One candidate is structural, not an effect: the fitted
//!    muscles' own curves (Thelen's active force–length width per group,
//!    tendon strain, force–velocity shape). It competes like the others;
//!    when it is the best, the model takes it in (a session from other
//!    muscles, e.g. another simulator's) and the effects are tested on the
//!    recalibrated curves, but it is never named missing and never counts
//!    as one of the effects.
//! 5. **Report** ([`report`]): the answer, the candidate table with its
//!    evidence, the effect parameters with jackknife intervals over trials,
//!    what the baseline parameters absorbed, the residual by protocol phase
//!    before and after, plots and JSON.

pub mod baseline;
pub mod candidates;
pub mod cross_validation;
pub mod muscle_model;
pub mod phases;
pub mod report;
mod selection;

use serde::Serialize;

pub use baseline::baseline_config;
use baseline::{refit, simulate_all, x_of};
pub use candidates::{AfterCurves, Candidate, Effect, candidates};
use cross_validation::Paired;
pub use muscle_model::MuscleModelTest;
use selection::{Current, Forward, Selection};

use super::calibration::{CalibrationConfig, CalibrationResult, ErrorModel, ReplayTrial, calibrate_replays};
use crate::error::Result;
use crate::model::{ContractionModel, Model};
use crate::protocol::trial::Trial;

/// Settings of the decision (defaults in [`DiscoveryOptions::default`]).
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct DiscoveryOptions {
    /// One-sided paired z over trials an effect must reach.
    pub z_threshold: f64,
    /// Relative held-out gain an effect must reach.
    pub min_gain: f64,
    /// The same, once the structural candidate (the muscles' own curves)
    /// has been taken into the model.
    pub min_gain_after_structure: f64,
    /// The same for an effect that trades with those curves
    /// ([`AfterCurves::TradesWithCurves`], l_opt(a)) once they were taken:
    /// 30 %, above the 16.6–20.9 % it gained on seed-1 sessions that did
    /// not hide it (MuJoCo's clean and wrong-strength ones; Lloyd's, whose
    /// muscles carry it at a λ the fit put 39 % low) and below the 38 % and
    /// 70 % where it was hidden (Haeufle's and MuJoCo's muscles).
    pub min_gain_trading_curves: f64,
    /// Candidates recalibrated per round, best screened first.
    pub screened: usize,
    /// After the first round (for the structural candidate, in every
    /// round), candidates whose screened (linearised) held-out gain is below
    /// this are not recalibrated (the delay always is).
    pub later_round_min_screen: f64,
    /// Effects named at most (forward selection rounds).
    pub max_effects: usize,
    /// Levenberg–Marquardt evaluations (Jacobian columns included) of a candidate's recalibration.
    pub refine_evals: usize,
    /// Relative reduction of the objective at which the baseline's and the
    /// structural candidate's refinements stop.
    pub refine_tolerance: f64,
    /// The same for an effect's recalibration (a test, the backward pass).
    pub effect_refine_tolerance: f64,
    /// Annealing evaluations of the baseline calibration (at most the file's).
    pub baseline_annealing_evals: usize,
    /// Step of the kinematic replay (s); replaces the calibration file's.
    pub replay_dt_s: f64,
    /// EMG chain preset the raw EMG is processed with again before discovery
    /// (`None`: each trial file's own chain).
    pub envelope: Option<crate::emg::ChainPreset>,
    /// Weight every step by a combined additive and proportional torque
    /// error model ([`ErrorModel::fit_with_noise`] on the baseline's residuals).
    /// On by default: on seed 1 of the benchmark it names the delay the
    /// unweighted fits read as slowed filter poles, and keeps every other
    /// answer (see the README).
    pub error_model: bool,
    /// Refit the baseline in the other muscle models of
    /// [`muscle_model::FAMILIES`] and switch when one passes the effects'
    /// test (step 1b; on by default).
    pub compare_muscle_models: bool,
}

impl Default for DiscoveryOptions {
    /// A 10 % held-out gain with z ≥ 2: the effect must explain a good part
    /// of what the EMG floor leaves and do so on most trials (on the
    /// benchmark's twelve control sessions no candidate exceeded 2.8 %, and
    /// no second candidate after the right one 6.4 %; hidden
    /// length-dependent activation at λ = 0.15 reaches 14.5 %); six candidates per round; two effects at most;
    /// after the first round only candidates that screen at ≥ 2 % (on the
    /// seed-1 benchmark and three control sessions from De Groote muscles,
    /// 48 of 81 second-round recalibrations screened below 2 % and none of
    /// them gained more than 2 % held out; every named effect screened ≥ 5.7 %);
    /// 300 refinement evaluations stopped at a relative reduction of 10⁻⁶
    /// (the decision turns on held-out differences of per cent, and the
    /// folds refit by a Gauss–Newton step from the optimum: the last
    /// MINPACK-tolerance iterations, a fifth of the evaluations, changed
    /// no answer), an effect's recalibration at 10⁻⁴ (on the seed-1 clean
    /// session from Haeufle's muscles it moved no held-out gain by more than
    /// 0.001 and no answer, and took the session 75 → 57 s with every fit
    /// at 10⁻⁴; the structural fit keeps 10⁻⁶: on the MuJoCo history
    /// session its refits crawled at 10⁻⁴–5·10⁻⁴ a step before falling into
    /// the better valley, a crawl 10⁻⁴ would call converged) and 1 annealing evaluation (the baseline is refined
    /// from the model's own values); a 4 ms replay (the EMG envelope is
    /// band-limited to 6 Hz); the EMG amplitude re-estimated with Sanger's
    /// Bayesian filter (`sanger2007`): a 6 Hz envelope's plateau fluctuation
    /// is an error in the model's input that slowed activation poles smooth
    /// away (errors in variables); the Bayesian estimate carries less of it
    /// (the seed-1 clean control's EMG floor: 2.05 → 1.47 N m).
    /// After the muscles' own curves were recalibrated, 15 %: on seed-1
    /// sessions from De Groote 2016's muscles the rest of the misfit gave
    /// candidates that were not hidden up to 11.7 % (an angle offset), the
    /// hidden delay, activation dynamics and angle offset 26–72 %.
    fn default() -> Self {
        Self {
            z_threshold: 2.0,
            min_gain: 0.10,
            min_gain_after_structure: 0.15,
            min_gain_trading_curves: 0.30,
            screened: 6,
            later_round_min_screen: 0.02,
            max_effects: 2,
            refine_evals: 300,
            refine_tolerance: 1e-6,
            effect_refine_tolerance: 1e-4,
            baseline_annealing_evals: 1,
            replay_dt_s: 0.004,
            envelope: Some(crate::emg::ChainPreset::Sanger2007),
            error_model: true,
            compare_muscle_models: true,
        }
    }
}

/// An effect parameter found by a test.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct EffectParameter {
    /// Label (e.g. `delay`, `history.k_shortening[flexors]`).
    pub label: String,
    /// Value.
    pub value: f64,
    /// Jackknife standard error over the calibration trials (blocked by trial).
    pub jackknife_se: f64,
    /// 95 % interval (value ± 1.96 SE).
    pub interval: [f64; 2],
    /// At a bound of its range.
    pub at_bound: bool,
}

/// One refit of the structural fit towards convergence, before any effect was tested.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct StructuralRefit {
    /// Objective (weighted) before and after.
    pub objective: (f64, f64),
    /// The refit became the current model.
    pub kept: bool,
    /// Started from the pattern move along the last refit's step, not from
    /// the current values ([`selection`]'s `PATTERN_MOVE`).
    #[serde(skip_serializing_if = "std::ops::Not::not")]
    pub extrapolated: bool,
}

/// The structural fit's convergence before any effect was tested.
#[derive(Debug, Clone, Default, PartialEq, Serialize)]
pub struct StructuralConvergence {
    /// Each refit, in order (none when the structural fit's refinement ended inside its budget).
    pub refits: Vec<StructuralRefit>,
    /// The refits stopped on convergence (a refinement inside its budget, a gain under 0.1 %, no
    /// gain), not on the cap of refits.
    pub converged: bool,
}

/// The recalibration with one candidate added.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct CandidateTest {
    /// Effect.
    pub effect: Effect,
    /// Forward-selection round (0: on the baseline).
    pub round: usize,
    /// The screening's linearised held-out comparison with the current model.
    pub screening: Paired,
    /// Recalibrated (else only screened).
    pub recalibrated: bool,
    /// Held-out comparison of the recalibrated model with the current one.
    pub held_out: Option<Paired>,
    /// Fitted effect parameters.
    pub parameters: Vec<EffectParameter>,
    /// Mean calibration RMSE of the current model and with the effect (N m).
    pub calibration_rmse: (f64, f64),
    /// Mean validation RMSE of the current model and with the effect (N m).
    pub validation_rmse: (f64, f64),
    /// Each validation trial's RMSE, current model and with the effect (N m;
    /// empty when not recalibrated): which of them the effect predicts worse.
    pub validation_trials: Vec<(String, f64, f64)>,
    /// Baseline parameters that moved by more than a tenth of their range
    /// when the effect was added: (label, without, with) — what they had absorbed.
    pub absorbed: Vec<(String, f64, f64)>,
    /// Pairs with an effect parameter correlated beyond |r| = 0.95.
    pub correlated: Vec<(String, String, f64)>,
    /// An effect parameter ended on a bound of its range away from "off":
    /// the range, not the data, set the effect's size, and it is not named.
    pub on_limit: bool,
    /// Screened after the muscles' own curves were recalibrated, and an
    /// effect those curves' shape confounds ([`AfterCurves::Confounded`]):
    /// not recalibrated and not named.
    pub confounded: bool,
    /// Passes the decision's thresholds against the current model.
    pub passes: bool,
}

/// What discovery concludes.
#[derive(Debug, Clone, PartialEq, Serialize)]
#[serde(tag = "kind", rename_all = "snake_case")]
pub enum Answer {
    /// These effects are missing (in the order they were added).
    Missing {
        /// Effect names.
        effects: Vec<Effect>,
    },
    /// No candidate predicts held-out trials better than the model as it is.
    NoMissingEffect,
    /// Two candidates explain the residual equally well.
    Ambiguous {
        /// The two effects, better first.
        effects: [String; 2],
        /// The trial that would tell them apart.
        discriminating_trial: String,
        /// Paired z of the better against the other.
        z: f64,
    },
}

impl Answer {
    /// The answer in a line: `history`, `delay + history`, `none`, `delay or activation_dynamics`.
    pub fn label(&self) -> String {
        match self {
            Answer::Missing { effects } => effects.iter().map(|e| e.name()).collect::<Vec<_>>().join(" + "),
            Answer::NoMissingEffect => "none".into(),
            Answer::Ambiguous { effects, .. } => format!("{} or {}", effects[0], effects[1]),
        }
    }
}

/// Timings of the workflow (s).
#[derive(Debug, Clone, Copy, PartialEq, Default, Serialize)]
pub struct Timings {
    /// Preparing the replays.
    pub prepare_s: f64,
    /// Baseline calibration.
    pub baseline_s: f64,
    /// Screening and tests.
    pub tests_s: f64,
    /// All.
    pub total_s: f64,
}

/// Measured and simulated torque of one trial, before and after (for the report's plots).
#[derive(Debug, Clone, PartialEq)]
pub struct TrialSeries {
    /// Trial name.
    pub name: String,
    /// Time (s).
    pub time: Vec<f64>,
    /// Measured torque (N m).
    pub measured: Vec<f64>,
    /// Baseline simulation (N m).
    pub baseline: Vec<f64>,
    /// Simulation with the named effects (N m).
    pub improved: Vec<f64>,
}

/// Result of the workflow.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Discovery {
    /// The answer.
    pub answer: Answer,
    /// Effects named missing (empty for "none"; the better one for "X or Y").
    pub missing: Vec<Effect>,
    /// Structural candidates taken into the improved model: the fitted
    /// muscles' own curves recalibrated (not effects, not in the answer).
    pub structure: Vec<Effect>,
    /// The muscle model the improved model was switched to (step 1b), if any.
    pub muscle_model: Option<ContractionModel>,
    /// Every other muscle model's baseline against the model as given.
    pub muscle_model_tests: Vec<MuscleModelTest>,
    /// The decision's settings.
    pub options: DiscoveryOptions,
    /// Baseline parameters (labels).
    pub baseline_parameters: Vec<String>,
    /// Baseline calibration of the model as given.
    pub baseline: CalibrationResult,
    /// Every candidate screened or tested, in order.
    pub tests: Vec<CandidateTest>,
    /// Calibration with the missing effects added (the baseline's if none).
    pub improved: CalibrationResult,
    /// Total held-out error (weighted) of the baseline and of the improved model.
    pub held_out: (f64, f64),
    /// Residual RMS by protocol phase, before and after.
    pub phases: Vec<phases::PhaseRow>,
    /// An effect forward selection added and the backward pass dropped again.
    pub dropped: Option<Effect>,
    /// The structural fit's convergence (`None`, and not written, when no structural fit was taken).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub structural_convergence: Option<StructuralConvergence>,
    /// The torque error model the fits were weighted by (`None`: unweighted).
    pub error_model: Option<ErrorModel>,
    /// Timings.
    pub timings: Timings,
    /// The configuration of the improved calibration.
    #[serde(skip)]
    pub improved_config: CalibrationConfig,
    /// Trials whose fit changed most, for plots.
    #[serde(skip)]
    pub series: Vec<TrialSeries>,
}

/// Mean RMSE of the calibration (`calibration` = true) or validation trials.
pub fn mean_rmse(r: &CalibrationResult, calibration: bool) -> f64 {
    let v: Vec<f64> = r.trials.iter().filter(|t| t.calibration == calibration).map(|t| t.rmse).collect();
    if v.is_empty() { f64::NAN } else { v.iter().sum::<f64>() / v.len() as f64 }
}

/// Run the workflow on `trials` from `model` with `config` and `options`.
pub fn discover(model: &Model, trials: &[Trial], config: &CalibrationConfig, options: &DiscoveryOptions, progress: &dyn Fn(&str)) -> Result<Discovery> {
    let t_start = std::time::Instant::now();
    let config = &CalibrationConfig { replay_dt_s: options.replay_dt_s, ..config.clone() };
    // 1. Replays and the baseline, weighted by the error model.
    let mut replays = baseline::replays(model, trials, config, options, progress)?;
    let prepare_s = t_start.elapsed().as_secs_f64();
    let names: Vec<String> = replays.iter().map(|t| t.name.clone()).collect();
    let mut base_cfg = baseline_config(config, &names);
    base_cfg.annealing.max_evals = base_cfg.annealing.max_evals.min(options.baseline_annealing_evals);
    base_cfg.refine.tolerance = options.refine_tolerance;
    let fitted = baseline::fitted_trials(&base_cfg, &names)?;
    progress("baseline calibration");
    let t_base = std::time::Instant::now();
    let given = calibrate_replays(model, &replays, &base_cfg, &|_, _| {})?;
    // 1b. The muscle model the data follow, then the error model on its residuals.
    let choice = if options.compare_muscle_models {
        muscle_model::choose(model, &replays, &fitted, &base_cfg, given.clone(), options, progress)?
    } else {
        muscle_model::Choice { model: model.clone(), unweighted: given.clone(), switched_to: None, tests: Vec::new() }
    };
    let (baseline, error_model) = baseline::weighted(&choice.model, &mut replays, &base_cfg, &fitted, choice.unweighted.clone(), options, progress)?;
    // The model as given under the same weights: the report's "before".
    let before = match choice.switched_to {
        Some(_) if options.error_model => refit(model, &replays, &base_cfg, &given)?,
        Some(_) => given,
        None => baseline.clone(),
    };
    let baseline_s = t_base.elapsed().as_secs_f64();
    // 2–4. Screening, tests and the decision, round by round; then the backward pass.
    let t_tests = std::time::Instant::now();
    let used = &choice.model;
    let selection = Selection::new(used, &replays, &fitted, options, base_cfg.buchanan.shape_factor);
    let start = selection.current(base_cfg.clone(), baseline.clone())?;
    let baseline_held: f64 = match choice.switched_to {
        Some(_) => Selection::new(model, &replays, &fitted, options, base_cfg.buchanan.shape_factor).held(&base_cfg, &x_of(&before))?.iter().sum(),
        None => start.held_out.iter().sum(),
    };
    let mut forward = selection.forward(start, progress)?;
    let mut dropped = None;
    // The backward pass refits the second effect on the baseline: not when a
    // structural candidate came in between (the second effect was fitted with it).
    if forward.named.len() == 2 && forward.ambiguous.is_none() && forward.structure.is_empty() {
        let base = Current { config: base_cfg.clone(), result: baseline.clone(), x: x_of(&baseline), held_out: Vec::new() };
        dropped = selection.backward(&mut forward, base, progress)?;
    }
    let tests_s = t_tests.elapsed().as_secs_f64();
    let Forward { current, named, structure, tests, ambiguous, convergence } = forward;
    let answer = match (&ambiguous, named.is_empty()) {
        (Some(a), _) => a.clone(),
        (None, true) => Answer::NoMissingEffect,
        (None, false) => Answer::Missing { effects: named.clone() },
    };
    if let Some(d) = &dropped {
        progress(&format!("dropped {d}: the other effect alone predicts as well"));
    }
    // 5. Before and after, per trial and per phase.
    let (series, phase_rows) = compare_fits((model, &base_cfg, &x_of(&before)), (used, &current.config, &current.x), &replays)?;
    Ok(Discovery {
        answer,
        missing: named,
        structure,
        muscle_model: choice.switched_to,
        muscle_model_tests: choice.tests,
        options: *options,
        baseline_parameters: before.estimates.iter().map(|e| e.label.clone()).collect(),
        held_out: (baseline_held, current.held_out.iter().sum()),
        baseline: before,
        tests,
        improved: current.result,
        phases: phase_rows,
        dropped,
        structural_convergence: convergence,
        error_model,
        timings: Timings { prepare_s, baseline_s, tests_s, total_s: t_start.elapsed().as_secs_f64() },
        improved_config: current.config,
        series,
    })
}

/// The four trials whose RMSE fell most, and the residual by phase, before and after.
fn compare_fits(before: (&Model, &CalibrationConfig, &[f64]), after: (&Model, &CalibrationConfig, &[f64]), replays: &[ReplayTrial]) -> Result<(Vec<TrialSeries>, Vec<phases::PhaseRow>)> {
    let before = simulate_all(before.0, replays, before.1, before.2)?;
    let after = simulate_all(after.0, replays, after.1, after.2)?;
    let rmse = |t: &ReplayTrial, a: &[f64]| (t.errors(a).map(|e| e * e).sum::<f64>() / t.scored().max(1) as f64).sqrt();
    let mut order: Vec<(usize, f64)> = replays.iter().enumerate().map(|(i, t)| (i, rmse(t, &before[i]) - rmse(t, &after[i]))).collect();
    order.sort_by(|a, b| b.1.total_cmp(&a.1).then(a.0.cmp(&b.0)));
    let series = order
        .iter()
        .take(4)
        .map(|(i, _)| TrialSeries { name: replays[*i].name.clone(), time: replays[*i].time.clone(), measured: replays[*i].measured.clone(), baseline: before[*i].clone(), improved: after[*i].clone() })
        .collect();
    Ok((series, phases::by_phase(replays, &before, &after)))
}
