//! Synthetic measured sessions for calibration checks: a "true" subject (the
//! model with changed strength, tendon slack lengths and Buchanan activation)
//! is simulated by the full closed loop on a Biodex session driven by
//! synthetic EMG, measurement noise is added to the torque, and the result is
//! written as ordinary trial files (`brachium-trial/1` sidecar, data CSV at
//! 500 Hz, raw EMG CSV at 2 kHz) that `brachium calibrate` reads like a lab's.

use std::collections::BTreeMap;
use std::path::{Path, PathBuf};

use rand::{RngExt, SeedableRng};
use rand_chacha::ChaCha8Rng;

use crate::control::emg::EmgPlayback;
use crate::emg::{self, Chain, Normalisation};
use crate::error::{Error, Result};
use crate::model::{ActivationModel, BuchananParams, EffectsConfig, Model};
use crate::protocol::trial::{Columns, EmgSection, NormSpec, TrialFile, Units, TRIAL_FORMAT};
use crate::protocol::{DynamometerSettings, Mode};
use crate::session::{synthetic_channel, trial};
use crate::sim::SimOptions;

/// The true subject and the measurement.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SyntheticSubject {
    /// Strength (F_max scale) of the flexors.
    pub strength_flexors: f64,
    /// Strength of the extensors.
    pub strength_extensors: f64,
    /// Tendon slack length scale of the flexors.
    pub tendon_slack_flexors: f64,
    /// Tendon slack length scale of the extensors.
    pub tendon_slack_extensors: f64,
    /// Activation dynamics.
    pub buchanan: BuchananParams,
    /// Physiological effects the subject has (on every MTC).
    pub effects: EffectsConfig,
    /// Gaussian torque noise SD (N m).
    pub torque_noise_nm: f64,
    /// Seed of EMG and noise.
    pub seed: u64,
}

impl Default for SyntheticSubject {
    /// A subject away from the defaults in every calibrated parameter: strength
    /// +25 % / −20 %, tendon slack +6 % / −5 %, d 60 ms, γ₁ −0.6, γ₂ −0.4 (at
    /// 100 Hz), A −1.5; 1 N m torque noise.
    fn default() -> Self {
        Self {
            strength_flexors: 1.25,
            strength_extensors: 0.8,
            tendon_slack_flexors: 1.06,
            tendon_slack_extensors: 0.95,
            buchanan: BuchananParams { gamma1: -0.6, gamma2: -0.4, shape_factor: -1.5, delay_s: 0.060, sample_rate_hz: 100.0 },
            effects: EffectsConfig::default(),
            torque_noise_nm: 1.0,
            seed: 7,
        }
    }
}

/// The true subject's model.
pub fn true_model(model: &Model, s: &SyntheticSubject) -> Model {
    let mut m = model.clone();
    for mtc in &mut m.mtcs {
        let flexor = mtc.groups.iter().any(|g| g == "flexors");
        mtc.hill.max_isometric_force *= if flexor { s.strength_flexors } else { s.strength_extensors };
        mtc.hill.tendon_slack_length *= if flexor { s.tendon_slack_flexors } else { s.tendon_slack_extensors };
        mtc.activation_model = ActivationModel::Buchanan(s.buchanan);
        mtc.effects = s.effects;
    }
    m
}

/// One trial of the synthetic session.
#[derive(Debug, Clone, PartialEq)]
pub struct SyntheticTrial {
    /// Name.
    pub name: String,
    /// Dynamometer mode.
    pub mode: Mode,
    /// Duration (s).
    pub duration_s: f64,
    /// Effort of each EMG channel over time: (channel, knots of (s, level)).
    pub efforts: Vec<(String, Vec<(f64, f64)>)>,
}

/// The calibration session: isometric holds at five angles (a flexion then an
/// extension effort each) and isokinetic flexion and extension at 60, 120 and
/// 180 °/s.
pub fn calibration_session(model: &Model) -> Vec<SyntheticTrial> {
    let range = model.coordinates[model.elbow_coordinate()].range;
    let (lo, hi) = (range[0].to_degrees().max(15.0), range[1].to_degrees().min(125.0));
    let flex = ["biceps", "BRA", "BRD"];
    let profile = |t0: f64, t1: f64, level: f64| vec![(0.0, 0.02), (t0, 0.02), (t0 + 0.3, level), (t1, level), (t1 + 0.3, 0.02)];
    let mut out = Vec::new();
    for a in [20.0, 45.0, 70.0, 95.0, 120.0] {
        let efforts = ["biceps", "triceps", "BRA", "BRD"]
            .iter()
            .map(|ch| {
                let is_flex = flex.contains(ch);
                let knots = vec![
                    (0.0, 0.02),
                    (0.3, 0.02),
                    (0.6, if is_flex { 0.7 } else { 0.05 }),
                    (1.5, if is_flex { 0.7 } else { 0.05 }),
                    (1.8, 0.02),
                    (2.2, 0.02),
                    (2.5, if is_flex { 0.05 } else { 0.7 }),
                    (3.4, if is_flex { 0.05 } else { 0.7 }),
                    (3.7, 0.02),
                ];
                (ch.to_string(), knots)
            })
            .collect();
        out.push(SyntheticTrial { name: format!("isometric_{a:03.0}"), mode: Mode::Isometric { angle_deg: a }, duration_s: 4.0, efforts });
    }
    for v in [60.0, 120.0, 180.0] {
        for (dir, from, to) in [("flexion", lo, hi), ("extension", hi, lo)] {
            let pre = 0.4;
            let dur = pre + (hi - lo) / v + 0.4;
            let efforts = ["biceps", "triceps", "BRA", "BRD"]
                .iter()
                .map(|ch| {
                    let agonist = flex.contains(ch) == (dir == "flexion");
                    (ch.to_string(), profile(0.05, dur - 0.5, if agonist { 0.8 } else { 0.05 }))
                })
                .collect();
            out.push(SyntheticTrial {
                name: format!("isokinetic_{v:03.0}_{dir}"),
                mode: Mode::Isokinetic { from_deg: from, to_deg: to, velocity_dps: v, ramp_s: 0.05, preactivate_s: pre, free_when_slower: true },
                duration_s: dur,
                efforts,
            });
        }
    }
    out
}

fn fmt(v: f64) -> String {
    format!("{v:.9e}")
}

/// Simulate `trials` on the true subject and write them into `dir`; returns the sidecar paths.
pub fn write_session(model: &Model, subject: &SyntheticSubject, trials: &[SyntheticTrial], dir: &Path, force: bool) -> Result<Vec<PathBuf>> {
    let truth = true_model(model, subject);
    std::fs::create_dir_all(dir).map_err(|e| Error::io(dir, e))?;
    let rate = 2000.0;
    let record_hz: f64 = 500.0;
    let mut paths = Vec::new();
    let mut rng = ChaCha8Rng::seed_from_u64(subject.seed ^ 0x7e57);
    for (ti, t) in trials.iter().enumerate() {
        // Raw EMG per channel and its MVC envelope value (seed 003 chain).
        let mut raw = BTreeMap::new();
        let mut mvc = BTreeMap::new();
        for (ci, (ch, knots)) in t.efforts.iter().enumerate() {
            let seed = subject.seed.wrapping_mul(7919).wrapping_add((ti * 16 + ci) as u64);
            let mvc_raw = emg::synthetic::emg(ch, &emg::synthetic::Profile { knots: vec![(0.0, 1.0)] }, 3.0, rate, seed ^ 0x5eed, 0.0);
            let env = Chain::preset("seed003", Normalisation::Mvc { value: 1.0 })?.apply(&mvc_raw)?;
            let mut mid: Vec<f64> = env.samples[2000..4000].to_vec();
            mid.sort_by(|a, b| a.total_cmp(b));
            mvc.insert(ch.clone(), mid[mid.len() / 2]);
            raw.insert(ch.clone(), emg::synthetic::emg(ch, &emg::synthetic::Profile { knots: knots.clone() }, t.duration_s + 0.1, rate, seed, 0.01));
        }
        // Write the raw EMG with 9 significant digits, then process what was written, as the loader will.
        let emg_name = format!("{}_emg.csv", t.name);
        let emg_path = dir.join(&emg_name);
        crate::model::write::check_overwrite_data(&emg_path, force)?;
        let n = raw.values().next().map(|c| c.samples.len()).unwrap_or(0);
        let mut s = String::from("time_s");
        for ch in raw.keys() {
            s.push(',');
            s.push_str(ch);
        }
        s.push('\n');
        let mut written: BTreeMap<String, Vec<f64>> = raw.keys().map(|k| (k.clone(), Vec::with_capacity(n))).collect();
        for i in 0..n {
            s.push_str(&fmt(i as f64 / rate));
            for (ch, c) in &raw {
                let v = fmt(c.samples[i]);
                written.get_mut(ch).unwrap().push(v.parse().unwrap());
                s.push(',');
                s.push_str(&v);
            }
            s.push('\n');
        }
        std::fs::write(&emg_path, s).map_err(|e| Error::io(&emg_path, e))?;
        let envelopes: BTreeMap<String, emg::Channel> = written
            .iter()
            .map(|(ch, v)| Ok((ch.clone(), Chain::preset("seed003", Normalisation::Mvc { value: mvc[ch] })?.apply(&emg::Channel { name: ch.clone(), rate, samples: v.clone() })?)))
            .collect::<Result<_>>()?;
        let mut ctl = EmgPlayback { envelopes: (0..truth.mtcs.len()).map(|k| envelopes.get(&synthetic_channel(&truth, k)).cloned()).collect(), default: 0.0 };
        let opts = SimOptions { record_every: (1.0 / (record_hz * 0.5e-3)).round() as usize, ..Default::default() };
        let res = trial(&truth, &t.name, t.mode, DynamometerSettings::default(), t.duration_s, &opts, &mut ctl)?;
        // Data CSV with torque noise.
        let data_name = format!("{}.csv", t.name);
        let data_path = dir.join(&data_name);
        crate::model::write::check_overwrite_data(&data_path, force)?;
        let mut d = String::from("time_s,elbow_deg,elbow_velocity_dps,torque_nm\n");
        for i in 0..res.len() {
            let (u1, u2): (f64, f64) = (rng.random::<f64>().max(1e-300), rng.random::<f64>());
            let noise = subject.torque_noise_nm * (-2.0 * u1.ln()).sqrt() * (2.0 * std::f64::consts::PI * u2).cos();
            d.push_str(&format!("{},{},{},{}\n", fmt(res.time[i]), fmt(res.elbow[i].to_degrees()), fmt(res.elbow_velocity[i].to_degrees()), fmt(res.torque[i] + noise)));
        }
        std::fs::write(&data_path, d).map_err(|e| Error::io(&data_path, e))?;
        let mut channels: BTreeMap<String, Vec<String>> = BTreeMap::new();
        for (k, m) in truth.mtcs.iter().enumerate() {
            channels.entry(synthetic_channel(&truth, k)).or_default().push(m.name.clone());
        }
        let sidecar = TrialFile {
            format: TRIAL_FORMAT.into(),
            name: t.name.clone(),
            subject: Some(format!("synthetic subject (seed {})", subject.seed)),
            side: "right".into(),
            data: PathBuf::from(&data_name),
            sample_rate_hz: record_hz,
            columns: Columns { time: "time_s".into(), angle: "elbow_deg".into(), velocity: Some("elbow_velocity_dps".into()), torque: Some("torque_nm".into()) },
            units: Units::default(),
            protocol: t.mode,
            dynamometer: DynamometerSettings::default(),
            effort: None,
            emg: EmgSection {
                file: Some(PathBuf::from(&emg_name)),
                time_column: Some("time_s".into()),
                sample_rate_hz: rate,
                chain: "seed003".into(),
                normalisation: NormSpec::Mvc { values: mvc.clone() },
                default_excitation: 0.0,
                channels,
            },
        };
        let side_path = dir.join(format!("{}.toml", t.name));
        crate::model::write::check_overwrite(&side_path, force)?;
        let text = format!("# generated by brachium synthetic session (true subject: see the calibration docs)\n{}", toml::to_string(&sidecar).map_err(|e| Error::parse("trial sidecar", e))?);
        std::fs::write(&side_path, text).map_err(|e| Error::io(&side_path, e))?;
        paths.push(side_path);
    }
    Ok(paths)
}
