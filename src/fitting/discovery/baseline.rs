//! Step 1 of discovery: the replays (EMG re-processed with the discovery's
//! chain), the baseline calibration without any candidate effect, and the
//! torque error model every later fit is weighted by (fitted after the
//! muscle model is chosen, [`super::muscle_model`]).

use super::DiscoveryOptions;
use super::candidates;
use crate::error::{Error, Result};
use crate::fitting::calibration::{CalibrationConfig, CalibrationResult, ErrorModel, Parameter, ParameterSet, ParameterSpec, ReplayTrial, calibrate_replays, matches, prepare};
use crate::model::Model;
use crate::protocol::trial::Trial;

/// The baseline calibration discovery starts from (see the module docs).
pub fn baseline_config(config: &CalibrationConfig, names: &[String]) -> CalibrationConfig {
    let owned = candidates::owned_parameters();
    let mut c = config.clone();
    let defaults = config.parameters == CalibrationConfig::default_parameters();
    c.parameters.retain(|p| !owned.contains(&p.name));
    // The pair γ₁, γ₂ enters the filter symmetrically (their correlation is
    // −1) and lets the fit wander into slow-pole optima: discovery's baseline
    // has one double pole γ; the asymmetric shapes are a candidate's.
    if let Some(i) = c.parameters.iter().position(|p| p.name == Parameter::Gamma1) {
        let (range, fixed) = (c.parameters[i].range, c.parameters[i].fixed);
        // A pole the file fixes stays fixed, at the mean of the starts it gives.
        let starts: Vec<f64> = c.parameters.iter().filter(|p| p.name.is_gamma()).filter_map(|p| p.start).collect();
        let start = (fixed && !starts.is_empty()).then(|| starts.iter().sum::<f64>() / starts.len() as f64);
        c.parameters.retain(|p| p.name != Parameter::Gamma1 && p.name != Parameter::Gamma2);
        c.parameters.insert(i.min(c.parameters.len()), ParameterSpec { name: Parameter::Gamma, group: "all".into(), range, relative: false, start, fixed });
    }
    if defaults {
        for g in ["flexors", "extensors"] {
            c.parameters.insert(4, ParameterSpec { name: Parameter::OptimalFiberLength, group: g.into(), range: [0.8, 1.25], relative: true, start: None, fixed: false });
        }
        // The EMG floor (`emg_floor.level`) stays out of the baseline: an
        // independent noise floor adds in power and changes a 2 % rest by
        // 0.2 % of MVC, while a fitted floor reshapes every muscle's low
        // forces with the angle and absorbed a gravity-correction error
        // whole (seed 1: floor 1.4 %, the error's held-out gain 1 %). A
        // calibration file can free it when a floor is known to matter.
    }
    c.buchanan.delay_s = 0.0;
    let validate: Vec<String> = names.iter().filter(|n| config.validate.iter().any(|p| matches(p, n))).cloned().collect();
    c.calibrate = names.iter().filter(|n| !validate.contains(n)).cloned().collect();
    c.validate = validate;
    c
}

/// The trials' replays, the EMG re-processed with `options.envelope` first.
pub(super) fn replays(model: &Model, trials: &[Trial], config: &CalibrationConfig, options: &DiscoveryOptions, progress: &dyn Fn(&str)) -> Result<Vec<ReplayTrial>> {
    match options.envelope {
        Some(chain) => {
            progress(&format!("EMG amplitude: {chain}"));
            let reprocessed: Vec<Trial> = trials.iter().map(|t| t.with_chain(model, chain)).collect::<Result<_>>()?;
            prepare(model, &reprocessed, config.replay_dt_s)
        }
        None => prepare(model, trials, config.replay_dt_s),
    }
}

/// Which replays calibrate (the others validate); at least three must, to cross-validate.
pub(super) fn fitted_trials(base_cfg: &CalibrationConfig, names: &[String]) -> Result<Vec<bool>> {
    let fitted: Vec<bool> = names.iter().map(|n| base_cfg.calibrate.contains(n)).collect();
    if !fitted.iter().any(|f| *f) {
        return Err(Error::invalid("calibration", "validate", "every trial is held out for validation", "leave some trials to calibrate on"));
    }
    if fitted.iter().filter(|f| **f).count() < 3 {
        return Err(Error::invalid("session", "trials", "discovery needs at least three calibration trials to cross-validate", "add trials, or hold fewer out for validation"));
    }
    Ok(fitted)
}

/// The baseline weighted: with `options.error_model`, the error model
/// (DISCOVERY.md §5, the EMG floor) is fitted to the residuals of the
/// unweighted baseline `unweighted` on the calibration trials, every step of
/// `replays` weighted by it, and the baseline refitted from where it ended.
pub(super) fn weighted(
    model: &Model,
    replays: &mut [ReplayTrial],
    base_cfg: &CalibrationConfig,
    fitted: &[bool],
    unweighted: CalibrationResult,
    options: &DiscoveryOptions,
    progress: &dyn Fn(&str),
) -> Result<(CalibrationResult, Option<ErrorModel>)> {
    if !options.error_model {
        return Ok((unweighted, None));
    }
    let sims = simulate_all(model, replays, base_cfg, &x_of(&unweighted))?;
    let series: Vec<Vec<(f64, f64)>> = replays.iter().zip(&sims).zip(fitted).filter(|(_, f)| **f).map(|((t, s), _)| ErrorModel::samples(t, s).collect()).collect();
    let Some(em) = ErrorModel::fit_with_noise(&series) else { return Ok((unweighted, None)) };
    progress(&format!("error model: σ = √({:.3}² + ({:.4}·τ)²) N m; baseline again, weighted", em.additive_nm, em.proportional));
    for (t, s) in replays.iter_mut().zip(&sims) {
        em.apply(t, s);
    }
    Ok((refit(model, replays, base_cfg, &unweighted)?, Some(em)))
}

/// `base_cfg` calibrated again on `replays`, started from the fit `from`.
pub(super) fn refit(model: &Model, replays: &[ReplayTrial], base_cfg: &CalibrationConfig, from: &CalibrationResult) -> Result<CalibrationResult> {
    let mut cfg = base_cfg.clone();
    for (p, e) in cfg.parameters.iter_mut().zip(&from.estimates) {
        p.start = Some(e.value.clamp(p.range[0], p.range[1]));
    }
    cfg.annealing.max_evals = 1;
    calibrate_replays(model, replays, &cfg, &|_, _| {})
}

/// The estimates of a fit, in the configuration's parameter order.
pub(super) fn x_of(r: &CalibrationResult) -> Vec<f64> {
    r.estimates.iter().map(|e| e.value).collect()
}

/// Simulated torque of every trial at a fit.
pub(super) fn simulate_all(model: &Model, replays: &[ReplayTrial], cfg: &CalibrationConfig, x: &[f64]) -> Result<Vec<Vec<f64>>> {
    let ps = ParameterSet::new(model, cfg);
    let units = ps.units(model, x, cfg.replay_dt_s)?;
    let m = ps.measurement(x);
    replays.iter().map(|t| t.run(&units, &m).map(|o| o.torque)).collect()
}
