//! Top-level runs built from the stages: isometric sweeps, dynamometer
//! trials, protocol files and the built-in Biodex session of seed 003. The
//! CLI calls these; a library user calls them the same way.

use std::collections::BTreeMap;
use std::path::Path;
use std::sync::Arc;

use crate::control::emg::EmgPlayback;
use crate::control::{Constant, Controller};
use crate::emg::{self, Chain, Normalisation};
use crate::error::{Error, Result};
use crate::geometry::JointTable;
use crate::model::Model;
use crate::protocol::files::{Drive, PROTOCOL_FORMAT, ProtocolFile, SimSection, TrialSpec};
use crate::protocol::trial::Trial;
use crate::protocol::{Dynamometer, DynamometerSettings, Mode};
use crate::sim::{SimOptions, Simulation, TABLE_STEP, TrialResult};

/// Which MTCs a spec selects (`GROUP`, MTC names, `all`, comma separated).
pub fn select(model: &Model, spec: &str, field: &str) -> Result<Vec<bool>> {
    let mut v = vec![false; model.mtcs.len()];
    for g in spec.split(',').map(str::trim).filter(|s| !s.is_empty()) {
        let m = model.members(g);
        if !m.iter().any(|x| *x) {
            return Err(Error::invalid(field, g, "no MTC or group of that name", "use all, an MTC name or a group of the model (flexors, extensors, …)"));
        }
        for (a, b) in v.iter_mut().zip(m) {
            *a |= b;
        }
    }
    Ok(v)
}

/// Activation or excitation level per MTC from `GROUP=VALUE` items
/// (GROUP: an MTC name, a group of the model such as `flexors`, or `all`).
pub fn levels(model: &Model, spec: &str, default: f64) -> Result<Vec<f64>> {
    let mut v = vec![default; model.mtcs.len()];
    for item in spec.split(',').map(str::trim).filter(|s| !s.is_empty()) {
        let (g, val) = item.split_once('=').ok_or_else(|| Error::invalid("<cli --activation>", item, "expected GROUP=VALUE", "e.g. flexors=1,extensors=0"))?;
        let val: f64 = val.trim().parse().map_err(|_| Error::invalid("<cli --activation>", item, "value is not a number", "give a value in [0, 1]"))?;
        if !(0.0..=1.0).contains(&val) {
            return Err(Error::invalid("<cli --activation>", item, "value outside [0, 1]", "give a value in [0, 1]"));
        }
        for (k, on) in select(model, g.trim(), "<cli --activation>")?.iter().enumerate() {
            if *on {
                v[k] = val;
            }
        }
    }
    Ok(v)
}

/// Geometry tables shared by the trials of a run (one per shoulder angle).
#[derive(Default)]
pub struct TableCache {
    tables: BTreeMap<u64, Arc<JointTable>>,
}

impl TableCache {
    /// The table for `model` with the shoulder at `shoulder` (rad).
    pub fn get(&mut self, model: &Model, shoulder: f64) -> Result<Arc<JointTable>> {
        if let Some(t) = self.tables.get(&shoulder.to_bits()) {
            return Ok(t.clone());
        }
        let e = model.elbow_coordinate();
        let mut q = model.default_pose();
        if let Some(s) = model.shoulder_coordinate() {
            q[s] = shoulder;
        }
        let t = Arc::new(crate::geometry::table_cache::build_cached(model, &q, e, model.coordinates[e].range, TABLE_STEP)?);
        self.tables.insert(shoulder.to_bits(), t.clone());
        Ok(t)
    }
}

/// Simulation options from a protocol's settings.
pub fn sim_options(s: &SimSection, shoulder: f64) -> SimOptions {
    let record_every = ((1.0 / s.record_hz) / s.dt_s).round().max(1.0) as usize;
    SimOptions { dt: s.dt_s, shoulder: Some(shoulder), record_every, muscle_model: s.muscle_model.clone(), exclude: s.exclude.clone(), ..Default::default() }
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

/// The EMG channel that drives MTC `k` in synthetic sessions: the biceps and
/// triceps heads share one electrode, as in seed 003.
pub fn synthetic_channel(model: &Model, k: usize) -> String {
    let m = &model.mtcs[k];
    for g in ["biceps", "triceps"] {
        if m.groups.iter().any(|x| x == g) {
            return g.to_string();
        }
    }
    m.name.clone()
}

/// Excitation envelopes from synthetic EMG for a trial, normalised to the
/// processed envelope of a synthetic MVC.
pub fn synthetic_excitation(model: &Model, drive: &Drive, duration: f64) -> Result<EmgPlayback> {
    let Drive::SyntheticEmg { agonists, effort, co_contraction, start_s, ramp_s, end_s, seed, chain } = drive else {
        return Err(Error::invalid("<drive>", "kind", "not synthetic EMG", "use kind = \"synthetic_emg\""));
    };
    let rate = 2000.0;
    let ag = select(model, agonists, "drive.agonists")?;
    let relaxed = !ag.iter().any(|x| *x);
    let mut channels: Vec<String> = (0..model.mtcs.len()).map(|k| synthetic_channel(model, k)).collect();
    channels.sort();
    channels.dedup();
    let end = end_s.unwrap_or(duration - 0.3).max(*start_s + *ramp_s);
    let mut env_of: BTreeMap<String, emg::Channel> = BTreeMap::new();
    for (ci, ch) in channels.iter().enumerate() {
        let members: Vec<usize> = (0..model.mtcs.len()).filter(|k| &synthetic_channel(model, *k) == ch).collect();
        let level = if relaxed {
            0.0
        } else if members.iter().any(|k| ag[*k]) {
            *effort
        } else {
            *co_contraction
        };
        let s = seed.wrapping_mul(1000).wrapping_add(ci as u64);
        let mvc_raw = emg::synthetic::emg(ch, &emg::synthetic::Profile { knots: vec![(0.0, 1.0)] }, 3.0, rate, s ^ 0x5eed, 0.0);
        let mvc_env = Chain::preset(chain, Normalisation::Mvc { value: 1.0 })?.apply(&mvc_raw)?;
        let mut mid: Vec<f64> = mvc_env.samples[2000..4000].to_vec();
        mid.sort_by(|a, b| a.total_cmp(b));
        let mvc = mid[mid.len() / 2];
        let profile = emg::synthetic::Profile::plateau(*start_s, *ramp_s, end, level, 0.0);
        let raw = emg::synthetic::emg(ch, &profile, duration + 0.1, rate, s, 0.01);
        env_of.insert(ch.clone(), Chain::preset(chain, Normalisation::Mvc { value: mvc })?.apply(&raw)?);
    }
    let envelopes = (0..model.mtcs.len()).map(|k| Some(env_of[&synthetic_channel(model, k)].clone())).collect();
    Ok(EmgPlayback { envelopes, default: 0.0 })
}

/// Run one trial of a protocol (`dir`: where relative trial files are).
pub fn run_trial(model: &Model, p: &ProtocolFile, spec: &TrialSpec, dir: &Path, cache: &mut TableCache) -> Result<TrialResult> {
    let shoulder = p.dynamometer.shoulder_deg.to_radians();
    let mut opts = sim_options(&p.sim, shoulder);
    opts.table = Some(cache.get(model, shoulder)?);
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

/// The Biodex session of seed 003, with synthetic EMG: isometric holds at
/// ten angles from 1° to 140° (clamped to the model's elbow range), each a
/// flexion then an extension effort; isokinetic 60, 120 and 180 °/s in
/// flexion (flexors) and in extension (extensors); each at 50 % and 100 %
/// effort; and one passive 10 °/s sweep with relaxed muscles.
pub fn builtin_session(model: &Model, seed: u64) -> ProtocolFile {
    let range = model.coordinates[model.elbow_coordinate()].range;
    let (lo, hi) = (range[0].to_degrees(), range[1].to_degrees());
    let clamp = |d: f64| d.clamp(lo, hi);
    let mut trials = Vec::new();
    let mut s = seed;
    let mut next_seed = || {
        s += 1;
        s
    };
    for effort in [0.5, 1.0] {
        let pct = (effort * 100.0) as u32;
        for i in 0..10 {
            let a = clamp(1.0 + (140.0 - 1.0) * i as f64 / 9.0).round();
            for (dir, agonists) in [("flex", "flexors"), ("ext", "extensors")] {
                trials.push(TrialSpec {
                    name: format!("isometric_{a:03.0}deg_{dir}_{pct}"),
                    duration_s: Some(2.0),
                    mode: Mode::Isometric { angle_deg: a },
                    drive: Drive::SyntheticEmg { agonists: agonists.into(), effort, co_contraction: 0.05, start_s: 0.2, ramp_s: 0.3, end_s: Some(1.5), seed: next_seed(), chain: "seed003".into() },
                    effort: Some(effort),
                });
            }
        }
        for v in [60.0, 120.0, 180.0] {
            for (dir, agonists, from, to) in [("flexion", "flexors", lo.max(10.0), hi), ("extension", "extensors", hi, lo.max(10.0))] {
                let pre = 0.4;
                let mode = Mode::Isokinetic { from_deg: from, to_deg: to, velocity_dps: v, ramp_s: 0.05, preactivate_s: pre, free_when_slower: true };
                let dur = pre + (to - from).abs() / v + 0.4;
                trials.push(TrialSpec {
                    name: format!("isokinetic_{v:.0}dps_{dir}_{pct}"),
                    duration_s: Some(dur),
                    mode,
                    drive: Drive::SyntheticEmg {
                        agonists: agonists.into(),
                        effort,
                        co_contraction: 0.05,
                        start_s: 0.05,
                        ramp_s: 0.25,
                        end_s: Some(dur - 0.2),
                        seed: next_seed(),
                        chain: "seed003".into(),
                    },
                    effort: Some(effort),
                });
            }
        }
    }
    trials.push(TrialSpec {
        name: "passive_10dps".into(),
        duration_s: Some((hi - lo) / 10.0 + 0.5),
        mode: Mode::Passive { from_deg: lo, to_deg: hi, velocity_dps: 10.0 },
        drive: Drive::SyntheticEmg { agonists: String::new(), effort: 0.0, co_contraction: 0.0, start_s: 0.2, ramp_s: 0.2, end_s: None, seed: next_seed(), chain: "seed003".into() },
        effort: None,
    });
    ProtocolFile {
        format: PROTOCOL_FORMAT.into(),
        name: "seed003_biodex".into(),
        model: None,
        sim: SimSection { dt_s: 0.5e-3, muscle_model: None, exclude: Vec::new(), record_hz: 500.0 },
        dynamometer: DynamometerSettings::default(),
        trials,
    }
}

/// Peak torques of a trial for the summary table.
#[derive(Debug, Clone)]
pub struct Peaks {
    /// Largest flexion torque (N m) and the angle it occurs at (deg).
    pub flexion: (f64, f64),
    /// Largest extension torque (N m, negative) and its angle (deg).
    pub extension: (f64, f64),
}

/// Peak flexion and extension torque of a result.
pub fn peaks(res: &TrialResult) -> Peaks {
    let mut f = (f64::NEG_INFINITY, 0.0);
    let mut e = (f64::INFINITY, 0.0);
    for (i, t) in res.torque.iter().enumerate() {
        if *t > f.0 {
            f = (*t, res.elbow[i].to_degrees());
        }
        if *t < e.0 {
            e = (*t, res.elbow[i].to_degrees());
        }
    }
    Peaks { flexion: f, extension: e }
}
