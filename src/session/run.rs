//! Running trials: isometric sweeps, one dynamometer trial, a protocol's
//! trial (constant levels, synthetic EMG or a measured trial's EMG), and a
//! measured trial with its measured columns beside the simulated ones.

use std::path::Path;
use std::sync::Arc;

use rayon::prelude::*;

use super::excitation::synthetic_excitation;
use super::levels::levels;
use crate::control::emg::EmgPlayback;
use crate::control::{Constant, Controller};
use crate::error::{Error, Result};
use crate::geometry::JointTable;
use crate::geometry::table_cache::TableCache;
use crate::model::Model;
use crate::protocol::files::{Drive, ProtocolFile, SimSection, TrialSpec};
use crate::protocol::trial::Trial;
use crate::protocol::{Dynamometer, DynamometerSettings, Mode};
use crate::sim::{SimOptions, Simulation, TrialResult};

/// Simulation options from a protocol's settings.
pub fn sim_options(s: &SimSection, shoulder: f64) -> SimOptions {
    let record_every = ((1.0 / s.record_hz) / s.dt_s).round().max(1.0) as usize;
    SimOptions { dt: s.dt_s, shoulder: Some(shoulder), record_every, muscle_model: s.muscle_model, exclude: s.exclude.clone(), coupling: s.coupling, ..Default::default() }
}

/// One steady isometric result.
#[derive(Debug, Clone)]
pub struct IsometricRow {
    /// Elbow angle (rad).
    pub elbow: f64,
    /// Net MTC torque about the elbow (N m).
    pub mtc_torque: f64,
    /// Torque on the dynamometer (N m).
    pub torque: f64,
    /// MTC forces (N).
    pub forces: Vec<f64>,
}

/// Hold each angle isometrically for `hold_s` with constant `values` (as
/// activations or excitations) and report the state at the end of the hold.
pub fn isometric(model: &Model, angles: &[f64], values: &[f64], as_activation: bool, hold_s: f64, opts: &SimOptions, settings: DynamometerSettings) -> Result<Vec<IsometricRow>> {
    if !(hold_s.is_finite() && hold_s > 0.0 && hold_s <= 600.0) {
        return Err(Error::invalid("isometric", "hold_s", format!("{hold_s} s"), "hold each angle for (0, 600] s; torque settles within a second"));
    }
    if !settings.shoulder_deg.is_finite() {
        return Err(Error::invalid("isometric", "shoulder_deg", format!("{}", settings.shoulder_deg), "give the shoulder angle in degrees"));
    }
    let elbow = model.elbow_coordinate();
    let mut cache = TableCache::default();
    let mut opts = opts.clone();
    if opts.table.is_none() {
        opts.table = Some(cache.get(model, opts.shoulder.unwrap_or(0.0))?);
    }
    angles
        .iter()
        .map(|&q| {
            let mut ctl = Constant { values: values.to_vec(), as_activation };
            let dyno = Dynamometer::new(Mode::Isometric { angle_deg: q.to_degrees() }, settings, model.coordinates[elbow].range);
            let mut sim = Simulation::new(model, opts.clone(), Some(dyno), q, &mut ctl)?;
            let steps = (hold_s / opts.dt).round().max(1.0) as usize;
            for _ in 0..steps {
                sim.step(&mut ctl);
            }
            Ok(IsometricRow { elbow: q, mtc_torque: sim.mtc_torque, torque: sim.dynamometer_torque(), forces: sim.mtc.iter().map(|m| m.applied_force).collect() })
        })
        .collect()
}

/// Run one dynamometer trial of `duration` seconds with controller `ctl`.
pub fn trial(model: &Model, name: &str, mode: Mode, settings: DynamometerSettings, duration: f64, opts: &SimOptions, ctl: &mut dyn Controller) -> Result<TrialResult> {
    let elbow = model.elbow_coordinate();
    let dyno = Dynamometer::new(mode, settings, model.coordinates[elbow].range);
    let start = dyno.start_angle().unwrap_or(model.coordinates[elbow].default_value);
    let mut opts = opts.clone();
    opts.shoulder = Some(settings.shoulder_deg.to_radians());
    let mut sim = Simulation::new(model, opts, Some(dyno), start, ctl)?;
    let mut res = TrialResult::new(name, model.mtcs.iter().map(|m| m.name.clone()).collect());
    sim.run(duration, ctl, &mut res);
    Ok(res)
}

/// Run one trial of a protocol (`dir`: where relative trial files are).
pub fn run_trial(model: &Model, p: &ProtocolFile, spec: &TrialSpec, dir: &Path, cache: &mut TableCache) -> Result<TrialResult> {
    let table = cache.get(model, p.dynamometer.shoulder_deg.to_radians())?;
    run_trial_on(model, p, spec, dir, table)
}

/// Run every trial of a protocol, in parallel (rayon) on one geometry table.
/// The trials are independent, so the results, in the protocol's order, are
/// the ones [`run_trial`] gives one by one, to the bit; of several failures
/// the first in the protocol's order is returned. `done` is told each trial's
/// name when it finishes (for a progress bar).
pub fn run_trials(model: &Model, p: &ProtocolFile, dir: &Path, cache: &mut TableCache, done: &(dyn Fn(&str) + Sync)) -> Result<Vec<TrialResult>> {
    let table = cache.get(model, p.dynamometer.shoulder_deg.to_radians())?;
    let results: Vec<Result<TrialResult>> = p
        .trials
        .par_iter()
        .map(|spec| {
            let r = run_trial_on(model, p, spec, dir, table.clone());
            done(&spec.name);
            r
        })
        .collect();
    results.into_iter().collect()
}

fn run_trial_on(model: &Model, p: &ProtocolFile, spec: &TrialSpec, dir: &Path, table: Arc<JointTable>) -> Result<TrialResult> {
    let shoulder = p.dynamometer.shoulder_deg.to_radians();
    let mut opts = sim_options(&p.sim, shoulder);
    opts.table = Some(table);
    let duration = spec.duration();
    match &spec.drive {
        Drive::Activation { levels: l } | Drive::Excitation { levels: l } => {
            let mut ctl = Constant { values: levels(model, l, 0.0)?, as_activation: matches!(spec.drive, Drive::Activation { .. }) };
            trial(model, &spec.name, spec.mode, p.dynamometer, duration, &opts, &mut ctl)
        }
        Drive::SyntheticEmg { .. } => {
            let mut ctl = synthetic_excitation(model, &spec.drive, duration)?;
            trial(model, &spec.name, spec.mode, p.dynamometer, duration, &opts, &mut ctl)
        }
        Drive::Trial { file } => run_measured_trial(model, &Trial::load(&dir.join(file), model)?, &opts, Some(&spec.name)),
    }
}

/// Simulate a measured trial: its protocol, its EMG; measured columns beside the simulated ones.
pub fn run_measured_trial(model: &Model, t: &Trial, opts: &SimOptions, name: Option<&str>) -> Result<TrialResult> {
    let mut ctl = EmgPlayback { envelopes: t.excitation.clone(), default: t.default_excitation };
    let mut opts = opts.clone();
    opts.shoulder = Some(t.file.dynamometer.shoulder_deg.to_radians());
    let mut res = trial(model, name.unwrap_or(&t.file.name), t.file.protocol, t.file.dynamometer, t.duration(), &opts, &mut ctl)?;
    let rate = t.rate();
    let at = |s: &[f64]| -> Vec<f64> { res.time.iter().map(|x| Trial::sample(s, rate, *x)).collect() };
    res.measured.push(("measured_elbow_deg".into(), at(&t.angle).iter().map(|a| a.to_degrees()).collect()));
    if let Some(v) = &t.velocity {
        res.measured.push(("measured_elbow_velocity_dps".into(), at(v).iter().map(|a| a.to_degrees()).collect()));
    }
    if let Some(tq) = &t.torque {
        res.measured.push(("measured_torque_nm".into(), at(tq)));
    }
    Ok(res)
}
