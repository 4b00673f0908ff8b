//! Calibration of a subject's parameters to measured dynamometer torque
//! (seed 003 §8.2.5; CEINMS): free parameters from a calibration file, the
//! trials replayed on their measured kinematics ([`replay`]), the objective of
//! seed 003 eq 8.13 (summed squared torque error, optionally per-trial
//! variance-normalised as CEINMS, plus CEINMS's fibre-length penalty),
//! simulated annealing for the global search ([`annealing`]), then
//! Levenberg–Marquardt with standard errors and correlations ([`refine`]),
//! and a report on calibration and held-out validation trials ([`report`]).
//! Trials are replayed in parallel (rayon) and summed in a fixed order, so a
//! calibration is deterministic for a given seed.

pub mod annealing;
pub mod config;
pub mod error_model;
pub mod parameter;
pub mod refine;
pub mod replay;
pub mod report;

use std::sync::Arc;

use rayon::prelude::*;
use serde::Serialize;

pub use config::{CALIBRATION_FORMAT, CalibrationConfig, ParameterSpec};
pub use error_model::ErrorModel;
pub use parameter::Parameter;
pub use refine::Termination;
pub use replay::ReplayTrial;

use crate::error::{Error, Result};
use crate::model::{ActivationDynamicsParams, ActivationModel, BuchananParams, EffectsConfig, FatigueParams, HistoryParams, LengthDependentActivationParams, MeasurementParams, Model};
use crate::muscle::{MtcUnit, MuscleSpec, build_activation, build_contraction_from, effects::Effects};
use crate::protocol::trial::Trial;

/// Whether `name` matches `pattern` (`*` matches any run of characters).
pub fn matches(pattern: &str, name: &str) -> bool {
    let parts: Vec<&str> = pattern.split('*').collect();
    if parts.len() == 1 {
        return pattern == name;
    }
    let mut rest = name;
    for (i, p) in parts.iter().enumerate() {
        if i == 0 {
            if !rest.starts_with(p) {
                return false;
            }
            rest = &rest[p.len()..];
        } else if i == parts.len() - 1 {
            return rest.ends_with(p);
        } else if let Some(pos) = rest.find(p) {
            rest = &rest[pos + p.len()..];
        } else {
            return false;
        }
    }
    true
}

/// A resolved free parameter.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct FreeParameter {
    /// Name, e.g. `strength[flexors]`.
    pub label: String,
    /// Parameter kind.
    pub name: Parameter,
    /// Group.
    pub group: String,
    /// Bounds in the parameter's own units (multipliers when relative).
    pub bounds: [f64; 2],
    /// Relative to the model's value.
    pub relative: bool,
    /// Start value.
    pub start: f64,
    /// Held at `start`, not fitted.
    pub fixed: bool,
}

/// The parameter vector's meaning for one model and configuration.
#[derive(Debug, Clone)]
pub struct ParameterSet {
    /// Free parameters, in vector order.
    pub free: Vec<FreeParameter>,
    masks: Vec<Vec<bool>>,
    base_buchanan: BuchananParams,
    base_measurement: MeasurementParams,
}

impl ParameterSet {
    /// Resolve `config`'s parameters against `model`.
    pub fn new(model: &Model, config: &CalibrationConfig) -> Self {
        let base = config.buchanan;
        let meas = model.measurement;
        let mut free = Vec::new();
        let mut masks = Vec::new();
        for p in &config.parameters {
            let start = p.start.unwrap_or(match p.name {
                Parameter::Delay => base.delay_s,
                Parameter::Gamma1 => base.gamma1,
                Parameter::Gamma2 => base.gamma2,
                Parameter::Gamma => 0.5 * (base.gamma1 + base.gamma2),
                Parameter::ShapeFactor => base.shape_factor,
                Parameter::AngleOffset => meas.angle_offset_deg,
                Parameter::TorqueOffset => meas.torque_offset_nm,
                Parameter::TorqueDrift => meas.torque_drift_nm_per_s,
                Parameter::GravityCorrectionError => meas.gravity_correction_error,
                other => other.effect_start().map(|v| v.clamp(p.range[0], p.range[1])).unwrap_or(1.0),
            });
            let shared = p.name.is_shared();
            free.push(FreeParameter {
                label: if shared { p.name.to_string() } else { format!("{}[{}]", p.name, p.group) },
                name: p.name,
                group: p.group.clone(),
                bounds: p.range,
                relative: p.relative,
                start: start.clamp(p.range[0], p.range[1]),
                fixed: p.fixed,
            });
            masks.push(model.members(&p.group));
        }
        Self { free, masks, base_buchanan: base, base_measurement: meas }
    }

    /// Dynamometer-side errors at `x`.
    pub fn measurement(&self, x: &[f64]) -> MeasurementParams {
        let mut m = self.base_measurement;
        for (p, v) in self.free.iter().zip(x) {
            match p.name {
                Parameter::AngleOffset => m.angle_offset_deg = *v,
                Parameter::TorqueOffset => m.torque_offset_nm = *v,
                Parameter::TorqueDrift => m.torque_drift_nm_per_s = *v,
                Parameter::GravityCorrectionError => m.gravity_correction_error = *v,
                _ => {}
            }
        }
        m
    }

    /// Start vector.
    pub fn start(&self) -> Vec<f64> {
        self.free.iter().map(|p| p.start).collect()
    }

    /// Bounds.
    pub fn bounds(&self) -> Vec<[f64; 2]> {
        self.free.iter().map(|p| p.bounds).collect()
    }

    /// Indices of the parameters that are fitted (not `fixed`).
    pub fn fitted(&self) -> Vec<usize> {
        (0..self.free.len()).filter(|&i| !self.free[i].fixed).collect()
    }

    /// Buchanan parameters at `x`.
    pub fn buchanan(&self, x: &[f64]) -> BuchananParams {
        let mut b = self.base_buchanan;
        for (p, v) in self.free.iter().zip(x) {
            match p.name {
                Parameter::Delay => b.delay_s = *v,
                Parameter::Gamma1 => b.gamma1 = *v,
                Parameter::Gamma2 => b.gamma2 = *v,
                // One double pole: the critically damped filter (γ₁ = γ₂), without the pair's symmetry.
                Parameter::Gamma => {
                    b.gamma1 = *v;
                    b.gamma2 = *v;
                }
                Parameter::ShapeFactor => b.shape_factor = *v,
                _ => {}
            }
        }
        b
    }

    /// Per-MTC Hill scales (F_max, l_ts, l_opt) and history constants at `x`.
    pub fn mtc_values(&self, model: &Model, x: &[f64]) -> Vec<MtcValues> {
        model
            .mtcs
            .iter()
            .enumerate()
            .map(|(k, m)| {
                let degroote = m.contraction == crate::model::ContractionModel::DeGroote2016;
                let mut v = MtcValues { hill: m.hill, thelen2003: m.thelen2003, degroote2016: degroote.then(|| m.contraction_params.degroote2016.unwrap_or_default()), effects: m.effects };
                for ((p, mask), val) in self.free.iter().zip(&self.masks).zip(x) {
                    if !mask[k] {
                        continue;
                    }
                    let scale = |base: f64| if p.relative { base * val } else { *val };
                    // A De Groote 2016 MTC has its own curve constants: the
                    // active width, the tendon strain, the passive strain and
                    // onset scale them (as a ratio to the Thelen value when absolute).
                    if let Some(d) = v.degroote2016.as_mut() {
                        let base = m.contraction_params.degroote2016.unwrap_or_default();
                        let ratio = |thelen: f64| if p.relative { *val } else { val / thelen };
                        match p.name {
                            Parameter::ActiveWidth => d.active_force_width_scale = base.active_force_width_scale * ratio(m.thelen2003.kshape_active),
                            Parameter::TendonStrain => d.tendon_strain_at_one_norm_force = base.tendon_strain_at_one_norm_force * ratio(m.thelen2003.fmax_tendon_strain),
                            Parameter::PassiveStrain => d.passive_fiber_strain_at_one_norm_force = base.passive_fiber_strain_at_one_norm_force * ratio(m.thelen2003.fmax_muscle_strain),
                            Parameter::PassiveOnset => d.passive_onset = base.passive_onset * ratio(m.thelen2003.passive_onset),
                            _ => {}
                        }
                        if matches!(p.name, Parameter::ActiveWidth | Parameter::TendonStrain | Parameter::PassiveStrain | Parameter::PassiveOnset) {
                            continue;
                        }
                    }
                    match p.name {
                        Parameter::Strength => v.hill.max_isometric_force = scale(m.hill.max_isometric_force),
                        Parameter::TendonSlackLength => v.hill.tendon_slack_length = scale(m.hill.tendon_slack_length),
                        Parameter::OptimalFiberLength => v.hill.optimal_fiber_length = scale(m.hill.optimal_fiber_length),
                        Parameter::MaxContractionVelocity => v.hill.max_contraction_velocity = scale(m.hill.max_contraction_velocity),
                        Parameter::ActiveWidth => v.thelen2003.kshape_active = scale(m.thelen2003.kshape_active),
                        Parameter::TendonStrain => v.thelen2003.fmax_tendon_strain = scale(m.thelen2003.fmax_tendon_strain),
                        Parameter::ForceVelocityShape => v.thelen2003.af = scale(m.thelen2003.af),
                        Parameter::EccentricSlope => v.thelen2003.eccentric_slope_ratio = scale(m.thelen2003.eccentric_slope_ratio),
                        Parameter::VmaxActivationDependence => v.thelen2003.vmax_activation_dependence = scale(m.thelen2003.vmax_activation_dependence),
                        Parameter::PassiveStrain => v.thelen2003.fmax_muscle_strain = scale(m.thelen2003.fmax_muscle_strain),
                        Parameter::PassiveOnset => v.thelen2003.passive_onset = scale(m.thelen2003.passive_onset),
                        Parameter::HistoryShortening | Parameter::HistoryStretch => {
                            let h = v.effects.history.get_or_insert(HistoryParams {
                                k_shortening: 0.0,
                                k_stretch: 0.0,
                                tau_shortening_s: None,
                                tau_stretch_s: None,
                                ignore_stretch_before_shortening: false,
                            });
                            if p.name == Parameter::HistoryShortening {
                                h.k_shortening = *val;
                            } else {
                                h.k_stretch = *val;
                            }
                        }
                        Parameter::Fatigue => v.effects.fatigue.get_or_insert(FatigueParams::default()).f = *val,
                        Parameter::SessionFatigue => {
                            let f = v.effects.fatigue.get_or_insert(replay::CARRY_FATIGUE);
                            f.f = *val;
                            f.across_trials = true;
                        }
                        Parameter::Potentiation => {
                            v.effects.potentiation.get_or_insert(crate::model::PotentiationParams { across_trials: false, ..replay::CARRY_POTENTIATION }).gain = *val;
                        }
                        Parameter::SessionPotentiation => {
                            let p = v.effects.potentiation.get_or_insert(replay::CARRY_POTENTIATION);
                            p.gain = *val;
                            p.across_trials = true;
                        }
                        Parameter::TauAct => v.effects.activation_dynamics.get_or_insert(ActivationDynamicsParams { tau_act_s: 0.015, tau_deact_s: 0.05 }).tau_act_s = *val,
                        Parameter::TauDeact => v.effects.activation_dynamics.get_or_insert(ActivationDynamicsParams { tau_act_s: 0.015, tau_deact_s: 0.05 }).tau_deact_s = *val,
                        Parameter::LengthDependence => v.effects.length_dependent_activation = Some(LengthDependentActivationParams::lloyd_besier(*val)),
                        Parameter::EmgFloor => v.effects.emg_floor = Some(crate::model::EmgFloorParams { level: *val, form: v.effects.emg_floor.map(|f| f.form).unwrap_or_default() }),
                        _ => {}
                    }
                }
                v
            })
            .collect()
    }

    /// The muscle pipelines at `x` for step `dt`.
    pub fn units(&self, model: &Model, x: &[f64], dt: f64) -> Result<Vec<MtcUnit>> {
        let buchanan = self.buchanan(x);
        let values = self.mtc_values(model, x);
        model
            .mtcs
            .iter()
            .zip(values)
            .map(|(m, v)| {
                // The model's own parameter blocks unless the fit moved a De Groote constant.
                let moved;
                let params = match v.degroote2016 {
                    Some(d) if d != m.contraction_params.degroote2016.unwrap_or_default() => {
                        moved = crate::model::params::ContractionParams { degroote2016: Some(d), ..m.contraction_params.clone() };
                        &moved
                    }
                    _ => &m.contraction_params,
                };
                let spec = MuscleSpec { hill: v.hill, thelen2003: v.thelen2003, params, ..MuscleSpec::of_mtc(m) };
                let activation = build_activation(&ActivationModel::Buchanan(buchanan), &m.activation, dt, "calibration", "buchanan")?;
                let effects = Effects::new(v.effects, activation.steady_state(0.0));
                Ok(MtcUnit { contraction: build_contraction_from(&spec, m.contraction, "calibration")?, activation, effects })
            })
            .collect()
    }
}

/// One MTC's calibrated values.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct MtcValues {
    /// Hill parameters.
    pub hill: crate::model::HillParameters,
    /// Thelen 2003's curve parameters (the active force–length width).
    pub thelen2003: crate::model::params::Thelen2003Curves,
    /// A De Groote 2016 MTC's curve constants (`None` for other models).
    pub degroote2016: Option<crate::model::DeGroote2016Params>,
    /// Effects.
    pub effects: EffectsConfig,
}

/// The objective over a set of replay trials.
///
/// Each MTC's replay depends on the parameters only through that MTC's
/// values, the activation filter and the angle offset ([`MtcKey`]); the
/// objective keeps the last few replays of every MTC and re-runs only the
/// MTCs whose key changed. A finite-difference column in one group's
/// strength re-runs that group's MTCs alone, one in a torque offset none.
/// The torque is summed in MTC order either way: the same bits as a full replay.
pub struct Objective<'a> {
    /// The model.
    pub model: &'a Model,
    /// Parameter meaning.
    pub params: &'a ParameterSet,
    /// Trials.
    pub trials: &'a [ReplayTrial],
    /// Per-trial weight on squared errors (1/(var N) or 1).
    pub weights: Vec<f64>,
    /// Add the fibre-length penalty.
    pub penalty: bool,
    cache: std::sync::Mutex<Vec<Vec<Arc<MtcReplays>>>>,
}

/// What one MTC's replay depends on at a parameter vector.
#[derive(Debug, Clone, Copy, PartialEq)]
struct MtcKey {
    values: MtcValues,
    buchanan: BuchananParams,
    angle_offset_deg: f64,
}

/// One MTC's part of every trial at one key.
struct MtcReplays {
    key: MtcKey,
    per_trial: Vec<replay::MtcContribution>,
}

/// Replays kept per MTC: a finite-difference Jacobian alternates between
/// the base point and one perturbed column.
const CACHED_PER_MTC: usize = 3;

impl<'a> Objective<'a> {
    /// Set up weights for `trials`.
    pub fn new(model: &'a Model, params: &'a ParameterSet, trials: &'a [ReplayTrial], normalise: bool, penalty: bool) -> Self {
        let weights = trials
            .iter()
            .map(|t| {
                if !normalise {
                    return 1.0;
                }
                let n = t.scored().max(1) as f64;
                // Errors already standardised by an error model: each trial's
                // mean squared standardised error, every trial alike.
                if t.precision.is_some() {
                    return 1.0 / n;
                }
                let mean = t.measured.iter().zip(&t.weight).map(|(v, w)| v * w).sum::<f64>() / n;
                let var = t.measured.iter().zip(&t.weight).map(|(v, w)| w * (v - mean).powi(2)).sum::<f64>() / n;
                1.0 / (var.max(1e-6) * n)
            })
            .collect();
        let cache = std::sync::Mutex::new(vec![Vec::new(); model.mtcs.len()]);
        Self { model, params, trials, weights, penalty, cache }
    }

    /// Simulated torque of every trial at `x`.
    pub fn simulate(&self, x: &[f64]) -> Result<Vec<replay::ReplayOutput>> {
        let dt = self.trials.first().map(|t| t.dt).unwrap_or(0.002);
        let measurement = self.params.measurement(x);
        let buchanan = self.params.buchanan(x);
        let keys: Vec<MtcKey> = self.params.mtc_values(self.model, x).into_iter().map(|values| MtcKey { values, buchanan, angle_offset_deg: measurement.angle_offset_deg }).collect();
        let mut runs: Vec<Option<Arc<MtcReplays>>> = {
            let cache = self.cache.lock().unwrap_or_else(|e| e.into_inner());
            keys.iter().zip(cache.iter()).map(|(key, kept)| kept.iter().find(|r| r.key == *key).cloned()).collect()
        };
        // The MTCs to re-run, every trial of each, in parallel.
        let missing: Vec<usize> = (0..keys.len()).filter(|&k| runs[k].is_none()).collect();
        // The pipelines are built only when some MTC must be replayed.
        let units = if missing.is_empty() { Vec::new() } else { self.params.units(self.model, x, dt)? };
        let jobs: Vec<(usize, usize)> = missing.iter().flat_map(|&k| (0..self.trials.len()).map(move |t| (k, t))).collect();
        let mut done: Vec<replay::MtcContribution> =
            jobs.par_iter().map(|&(k, t)| self.trials[t].run_mtc(k, &units[k], measurement.angle_offset_deg)).collect::<Result<Vec<_>>>()?.into_iter().rev().collect();
        let mut cache = self.cache.lock().unwrap_or_else(|e| e.into_inner());
        for &k in &missing {
            let per_trial: Vec<replay::MtcContribution> = (0..self.trials.len()).map(|_| done.pop().expect("one part per job")).collect();
            let run = Arc::new(MtcReplays { key: keys[k], per_trial });
            let kept = &mut cache[k];
            if kept.len() >= CACHED_PER_MTC {
                kept.remove(0);
            }
            kept.push(run.clone());
            runs[k] = Some(run);
        }
        drop(cache);
        let runs: Vec<Arc<MtcReplays>> = runs.into_iter().map(|r| r.expect("every MTC replayed")).collect();
        Ok(self
            .trials
            .iter()
            .enumerate()
            .map(|(t, trial)| {
                let parts: Vec<&replay::MtcContribution> = runs.iter().map(|r| &r.per_trial[t]).collect();
                trial.combine(&parts, &measurement)
            })
            .collect())
    }

    /// Objective value at `x` (seed 003 eq 8.13, CEINMS weighting and penalty).
    pub fn value(&self, x: &[f64]) -> f64 {
        match self.simulate(x) {
            Ok(outs) => outs.iter().zip(self.trials).zip(&self.weights).map(|((o, t), w)| w * t.fit_errors(&o.torque).map(|e| e * e).sum::<f64>() + if self.penalty { o.penalty } else { 0.0 }).sum(),
            Err(_) => f64::MAX,
        }
    }

    /// Weighted residuals, the penalty as one more residual per trial: Σ r² is the objective.
    pub fn residuals(&self, x: &[f64]) -> Option<Vec<f64>> {
        let outs = self.simulate(x).ok()?;
        let mut r = Vec::new();
        for ((o, t), w) in outs.iter().zip(self.trials).zip(&self.weights) {
            let s = w.sqrt();
            r.extend(t.fit_errors(&o.torque).map(|e| s * e));
            if self.penalty {
                r.push(o.penalty.sqrt());
            }
        }
        Some(r)
    }

    /// Unweighted residuals (N m).
    pub fn raw_residuals(&self, x: &[f64]) -> Option<Vec<f64>> {
        let outs = self.simulate(x).ok()?;
        Some(outs.iter().zip(self.trials).flat_map(|(o, t)| t.errors(&o.torque).collect::<Vec<_>>()).collect())
    }
}

/// Fit metrics of one trial.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct TrialMetrics {
    /// Trial name.
    pub name: String,
    /// Used for calibration (else validation).
    pub calibration: bool,
    /// Root-mean-square torque error (N m).
    pub rmse: f64,
    /// Coefficient of determination.
    pub r2: f64,
    /// Hof's peak error max_t |τ_sim − τ_meas| (N m).
    pub peak_error: f64,
    /// Hof & van den Berg's positive-work error.
    pub positive_work_error: f64,
    /// Hof's negative-work error.
    pub negative_work_error: f64,
    /// Hof's integrated-torque error.
    pub integrated_torque_error: f64,
}

/// One calibrated parameter.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Estimate {
    /// Parameter label.
    pub label: String,
    /// Value.
    pub value: f64,
    /// Start value.
    pub start: f64,
    /// Bounds.
    pub bounds: [f64; 2],
    /// Standard error (None if the information matrix is singular).
    pub std_error: Option<f64>,
    /// At (within 0.1 % of the range of) a bound: signals wrong bounds or inconsistent data (CEINMS advice).
    pub at_bound: bool,
    /// Held at its start by the calibration file (`fixed = true`), not fitted.
    #[serde(skip_serializing_if = "std::ops::Not::not")]
    pub fixed: bool,
}

/// Result of a calibration.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct CalibrationResult {
    /// Estimates.
    pub estimates: Vec<Estimate>,
    /// Correlation matrix of the estimates (p × p, NaN for fixed parameters), if available.
    pub correlation: Option<Vec<Vec<f64>>>,
    /// Parameters whose standard error exceeds a quarter of their range (or
    /// is undefined): not identifiable from these trials.
    pub not_identifiable: Vec<String>,
    /// Pairs of estimates correlated beyond |r| = 0.95 (trade-offs the trials cannot resolve).
    pub correlated_pairs: Vec<(String, String, f64)>,
    /// Residual standard deviation (N m).
    pub residual_sd: Option<f64>,
    /// Objective at the start and at the end.
    pub objective: (f64, f64),
    /// Evaluations: annealing, refinement.
    pub evaluations: (usize, usize),
    /// Why the refinement stopped.
    pub refine_termination: Termination,
    /// The refinement ended above the annealing's objective, whose point was kept.
    pub refine_rejected: bool,
    /// Per trial.
    pub trials: Vec<TrialMetrics>,
    /// The Buchanan activation found.
    #[serde(skip)]
    pub buchanan: BuchananParams,
    /// Per-MTC values found.
    #[serde(skip)]
    pub mtc_values: Vec<MtcValues>,
    /// Dynamometer-side errors found.
    #[serde(skip)]
    pub measurement: MeasurementParams,
}

/// Check a session for calibration and prepare its replays on a grid of step
/// `dt`; the geometry table is built once per shoulder angle of the session.
pub fn prepare(model: &Model, trials: &[Trial], dt: f64) -> Result<Vec<ReplayTrial>> {
    let mut seen = std::collections::BTreeSet::new();
    let mut tables = crate::geometry::table_cache::TableCache::default();
    let mut table_of = Vec::with_capacity(trials.len());
    for t in trials {
        if !seen.insert(t.file.name.clone()) {
            return Err(Error::invalid(t.path.display().to_string(), "name", format!("trial name `{}` appears twice in the session", t.file.name), "give every trial a unique name"));
        }
        check_torque_sign(model, t)?;
        table_of.push(tables.get(model, t.file.dynamometer.shoulder_deg.to_radians())?);
    }
    let mut replays: Vec<ReplayTrial> = trials.par_iter().zip(table_of).map(|(t, table)| ReplayTrial::new(model, t, dt, table)).collect::<Result<_>>()?;
    replay::carry_in(&mut replays);
    Ok(replays)
}

/// A flexion effort must give flexion torque: a trial whose torque is
/// anti-correlated (Pearson r < −0.3) with its flexor-minus-extensor
/// excitation has its sign flipped, and is reported, not fitted.
fn check_torque_sign(model: &Model, t: &Trial) -> Result<()> {
    let Some(tq) = &t.torque else { return Ok(()) };
    let flex = model.members("flexors");
    let ext = model.members("extensors");
    let rate = t.rate();
    let level = |mask: &[bool], time: f64| -> f64 {
        let v: Vec<f64> = t.excitation.iter().zip(mask).filter(|(_, m)| **m).filter_map(|(e, _)| e.as_ref().map(|c| c.at(time))).collect();
        if v.is_empty() { 0.0 } else { v.iter().sum::<f64>() / v.len() as f64 }
    };
    let drive: Vec<f64> = (0..tq.len()).map(|i| level(&flex, i as f64 / rate) - level(&ext, i as f64 / rate)).collect();
    let n = tq.len() as f64;
    let (mt, md) = (tq.iter().sum::<f64>() / n, drive.iter().sum::<f64>() / n);
    let cov: f64 = tq.iter().zip(&drive).map(|(a, b)| (a - mt) * (b - md)).sum();
    let (vt, vd): (f64, f64) = (tq.iter().map(|a| (a - mt).powi(2)).sum(), drive.iter().map(|b| (b - md).powi(2)).sum());
    if vt > 0.0 && vd > 1e-6 * n {
        let r = cov / (vt * vd).sqrt();
        if r < -0.3 {
            return Err(Error::invalid(
                t.path.display().to_string(),
                "columns.torque",
                format!("trial `{}`: the torque runs against its EMG (r = {r:.2} with flexor − extensor excitation): its sign looks flipped", t.file.name),
                "brachium takes flexion torque as positive: negate the torque column, or fix the EMG channel mapping",
            ));
        }
    }
    Ok(())
}

/// Calibrate `model` on `trials` with `config`; `progress(evals, best)` reports the search.
pub fn calibrate(model: &Model, trials: &[Trial], config: &CalibrationConfig, progress: &dyn Fn(usize, f64)) -> Result<CalibrationResult> {
    calibrate_replays(model, &prepare(model, trials, config.replay_dt_s)?, config, progress)
}

/// Each trial's simulated torque (N m, one value per replay step) with the
/// estimates of `result`, for the report and plots.
pub fn replay_estimates(model: &Model, replays: Vec<ReplayTrial>, config: &CalibrationConfig, result: &CalibrationResult) -> Result<Vec<(ReplayTrial, Vec<f64>)>> {
    let x: Vec<f64> = result.estimates.iter().map(|e| e.value).collect();
    let set = ParameterSet::new(model, config);
    let units = set.units(model, &x, config.replay_dt_s)?;
    let measurement = set.measurement(&x);
    replays.into_iter().map(|t| t.run(&units, &measurement).map(|o| (t, o.torque))).collect()
}

/// Calibrate on trials already prepared by [`prepare`] at `config.replay_dt_s`.
pub fn calibrate_replays(model: &Model, replays: &[ReplayTrial], config: &CalibrationConfig, progress: &dyn Fn(usize, f64)) -> Result<CalibrationResult> {
    if replays.iter().any(|t| (t.dt - config.replay_dt_s).abs() > 1e-12) {
        return Err(Error::invalid("calibration", "replay_dt_s", "the trials were prepared at another step", "prepare them at the configuration's replay_dt_s"));
    }
    let pick = |patterns: &[String]| -> Vec<ReplayTrial> { replays.iter().filter(|t| patterns.iter().any(|p| matches(p, &t.name))).cloned().collect() };
    let cal = pick(&config.calibrate);
    let val: Vec<ReplayTrial> = pick(&config.validate).into_iter().filter(|t| !cal.iter().any(|c| c.name == t.name)).collect();
    if !config.validate.is_empty() && val.is_empty() {
        return Err(Error::invalid(
            "calibration",
            "validate",
            format!("no trial outside the calibration set matches {:?}: nothing would be held out", config.validate),
            format!("name the trials to hold out, or set validate = [] to validate on none; trials are: {}", replays.iter().map(|t| t.name.as_str()).collect::<Vec<_>>().join(", ")),
        ));
    }
    if cal.is_empty() {
        return Err(Error::invalid(
            "calibration",
            "calibrate",
            format!("no trial matches {:?}", config.calibrate),
            format!("trials are: {}", replays.iter().map(|t| t.name.as_str()).collect::<Vec<_>>().join(", ")),
        ));
    }
    let params = ParameterSet::new(model, config);
    let objective = Objective::new(model, &params, &cal, config.normalise_by_variance, config.fiber_length_penalty);
    let x0 = params.start();
    // The search runs over the fitted parameters only; fixed ones stay at their start.
    let fit = params.fitted();
    let full = |xf: &[f64]| {
        let mut x = x0.clone();
        fit.iter().zip(xf).for_each(|(&i, v)| x[i] = *v);
        x
    };
    let xf0: Vec<f64> = fit.iter().map(|&i| x0[i]).collect();
    let bounds: Vec<[f64; 2]> = fit.iter().map(|&i| params.free[i].bounds).collect();
    let f0 = objective.value(&x0);
    let f = |xf: &[f64]| objective.value(&full(xf));
    let sa = annealing::anneal(&f, &xf0, &bounds, &config.annealing, config.seed, progress);
    let (xf, refine_evals, refine_termination, refine_rejected) = if config.refine.enabled {
        let res = |xf: &[f64]| objective.residuals(&full(xf));
        let (xr, n, why) = refine::refine(&res, &sa.x, &bounds, config.refine.max_evals, config.refine.tolerance);
        if f(&xr) <= sa.f { (xr, n, why, false) } else { (sa.x.clone(), n, why, true) }
    } else {
        (sa.x.clone(), 0, Termination::NotRun, false)
    };
    let x = full(&xf);
    let f1 = objective.value(&x);
    let raw = |xf: &[f64]| objective.raw_residuals(&full(xf));
    let unc = refine::uncertainty(&raw, &xf, &bounds);
    // Position of parameter i among the fitted ones.
    let slot = |i: usize| fit.iter().position(|&j| j == i);
    let estimates: Vec<Estimate> = params
        .free
        .iter()
        .enumerate()
        .map(|(i, p)| Estimate {
            label: p.label.clone(),
            value: x[i],
            start: p.start,
            bounds: p.bounds,
            std_error: slot(i).and_then(|s| unc.as_ref().map(|u| u.std_error[s])).filter(|s| s.is_finite()),
            at_bound: !p.fixed && ((x[i] - p.bounds[0]).abs() < 1e-3 * (p.bounds[1] - p.bounds[0]) || (x[i] - p.bounds[1]).abs() < 1e-3 * (p.bounds[1] - p.bounds[0])),
            fixed: p.fixed,
        })
        .collect();
    let mut not_identifiable = Vec::new();
    let mut correlated_pairs = Vec::new();
    let label = |s: usize| params.free[fit[s]].label.clone();
    match &unc {
        Some(u) => {
            for s in 0..fit.len() {
                let range = bounds[s][1] - bounds[s][0];
                if !(u.std_error[s].is_finite() && u.std_error[s] <= 0.25 * range) {
                    not_identifiable.push(label(s));
                }
                for k in s + 1..fit.len() {
                    if u.correlation[s][k].abs() > 0.95 {
                        correlated_pairs.push((label(s), label(k), u.correlation[s][k]));
                    }
                }
            }
        }
        None => not_identifiable = (0..fit.len()).map(label).collect(),
    }
    // Metrics on calibration and validation trials.
    let mut metrics = Vec::new();
    for (set, is_cal) in [(&cal, true), (&val, false)] {
        let units = params.units(model, &x, config.replay_dt_s)?;
        let measurement = params.measurement(&x);
        let outs: Vec<replay::ReplayOutput> = set.par_iter().map(|t| t.run(&units, &measurement)).collect::<Result<_>>()?;
        for (t, o) in set.iter().zip(outs) {
            metrics.push(report::metrics(t, &o.torque, is_cal));
        }
    }
    Ok(CalibrationResult {
        estimates,
        // Rows and columns of fixed parameters are NaN (not estimated).
        correlation: unc.as_ref().map(|u| (0..x.len()).map(|i| (0..x.len()).map(|k| slot(i).zip(slot(k)).map(|(a, b)| u.correlation[a][b]).unwrap_or(f64::NAN)).collect()).collect()),
        not_identifiable,
        correlated_pairs,
        residual_sd: unc.as_ref().map(|u| u.sigma),
        objective: (f0, f1),
        evaluations: (sa.evaluations, refine_evals),
        refine_termination,
        refine_rejected,
        trials: metrics,
        buchanan: params.buchanan(&x),
        mtc_values: params.mtc_values(model, &x),
        measurement: params.measurement(&x),
    })
}
