//! Synthetic measured sessions for calibration and discovery checks: a "true"
//! subject (the model with changed strength, tendon slack and optimal fibre
//! lengths, Buchanan activation, any named effect and dynamometer-side
//! errors) is simulated by the full closed loop on a Biodex session driven by
//! synthetic raw EMG, in session order with the rests between trials (effects
//! that act across trials carry their state over), measurement errors and
//! noise are added to the recorded signals, and the result is written as
//! ordinary trial files (`brachium-trial/1` sidecar with `session_time_s`,
//! data CSV at 500 Hz, raw EMG CSV at 1–2 kHz) that `brachium calibrate` and
//! `brachium discover` read like a lab's.

use std::collections::BTreeMap;
use std::path::{Path, PathBuf};

use rand::{RngExt, SeedableRng};
use rand_chacha::ChaCha8Rng;

use crate::control::emg::EmgPlayback;
use crate::emg::synthetic::synthetic_channel;
use crate::emg::{self, Chain, ChainPreset, Normalisation};
use crate::error::{Error, Result};
use crate::model::{
    ActivationDynamicsParams, ActivationModel, BuchananParams, ContractionModel, EffectsConfig, FatigueParams, HistoryParams, LengthDependentActivationParams, MeasurementParams, Model,
    PotentiationParams,
};
use crate::protocol::Dynamometer;
use crate::protocol::trial::{Columns, EmgSection, NormSpec, TRIAL_FORMAT, TrialFile, Units};
use crate::protocol::{DynamometerSettings, Mode};
use crate::sim::{SimOptions, Simulation, TrialResult};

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
    /// Optimal fibre length scale of the flexors.
    pub optimal_fiber_flexors: f64,
    /// Optimal fibre length scale of the extensors.
    pub optimal_fiber_extensors: f64,
    /// Activation dynamics.
    pub buchanan: BuchananParams,
    /// Physiological effects the subject has (on every MTC).
    pub effects: EffectsConfig,
    /// Dynamometer-side errors in the recording.
    pub measurement: MeasurementParams,
    /// Gaussian torque noise SD (N m).
    pub torque_noise_nm: f64,
    /// Sample rate of the raw EMG (Hz).
    pub emg_rate_hz: f64,
    /// What drives the true subject's muscles.
    pub drive: TruthDrive,
    /// Seed of EMG and noise.
    pub seed: u64,
    /// The true muscles' contraction model (`None`: the model file's own). A
    /// different one than the model discovery fits makes the session come
    /// from "another simulator": the fitted model is then structurally wrong
    /// by the difference of the two models' curves and dynamics.
    pub truth_contraction: Option<ContractionModel>,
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
            optimal_fiber_flexors: 1.0,
            optimal_fiber_extensors: 1.0,
            buchanan: BuchananParams { gamma1: -0.6, gamma2: -0.4, shape_factor: -1.5, delay_s: 0.060, sample_rate_hz: 100.0 },
            effects: EffectsConfig::default(),
            measurement: MeasurementParams::default(),
            torque_noise_nm: 1.0,
            emg_rate_hz: 2000.0,
            drive: TruthDrive::ProcessedEmg,
            seed: 7,
            truth_contraction: None,
        }
    }
}

/// What drives the true subject's muscles in a synthetic session.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum TruthDrive {
    /// The processed envelope of the very EMG written to the trial files: a
    /// model with the true parameters reproduces the torque up to the noise
    /// (the easy case, for checking parameter recovery).
    ProcessedEmg,
    /// The neural drive the EMG was generated from: the recorded EMG is a
    /// noisy measurement of it (surface-EMG amplitude fluctuation, the
    /// zero-phase envelope's early onset), as in a lab, so even the true
    /// model leaves a floor above the torque noise (DISCOVERY.md §5).
    NeuralDrive,
}

/// The true subject's model.
pub fn true_model(model: &Model, s: &SyntheticSubject) -> Model {
    let mut m = model.clone();
    for mtc in &mut m.mtcs {
        let flexor = mtc.groups.iter().any(|g| g == "flexors");
        mtc.hill.max_isometric_force *= if flexor { s.strength_flexors } else { s.strength_extensors };
        mtc.hill.tendon_slack_length *= if flexor { s.tendon_slack_flexors } else { s.tendon_slack_extensors };
        mtc.hill.optimal_fiber_length *= if flexor { s.optimal_fiber_flexors } else { s.optimal_fiber_extensors };
        mtc.activation_model = ActivationModel::Buchanan(s.buchanan);
        mtc.effects = s.effects;
        if let Some(c) = s.truth_contraction {
            mtc.contraction = c;
        }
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
    /// Rest before the trial (s): the session clock runs on by this much after the previous trial.
    pub rest_before_s: f64,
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
        out.push(SyntheticTrial { name: format!("isometric_{a:03.0}"), mode: Mode::Isometric { angle_deg: a }, duration_s: 4.0, efforts, rest_before_s: 0.0 });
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
                rest_before_s: 0.0,
            });
        }
    }
    out
}

/// The discovery benchmark's session, as labs run it (30 trials): a slow
/// passive sweep; isometric holds at 30, 60, 90 and 120° (a flexion then an
/// extension effort each) at 50 % and 100 % effort; isokinetic flexion and
/// extension at 60, 120 and 180 °/s at both efforts; ramp-then-hold trials at
/// 60 °/s between 30° and 90° with the flexors and with the extensors active,
/// each once shortening and once stretched, at both efforts; and a final
/// 100 % isometric hold at 90°. Rests of 45–75 s (drawn from `seed`) separate
/// the trials, so a session lasts about half an hour.
pub fn discovery_session(model: &Model, seed: u64) -> Vec<SyntheticTrial> {
    let range = model.coordinates[model.elbow_coordinate()].range;
    let d = SessionDesign { lo: range[0].to_degrees().max(15.0), hi: range[1].to_degrees().min(125.0) };
    let mut out = vec![SyntheticTrial {
        name: "passive_010".into(),
        mode: Mode::Passive { from_deg: d.lo, to_deg: d.hi, velocity_dps: 10.0 },
        duration_s: (d.hi - d.lo) / 10.0 + 0.5,
        efforts: CHANNELS.iter().map(|c| (c.to_string(), vec![(0.0, REST_LEVEL)])).collect(),
        rest_before_s: 0.0,
    }];
    d.isometric_trials(&mut out);
    d.isokinetic_trials(&mut out);
    d.ramp_trials(&mut out);
    let b = 90.0f64.clamp(d.lo, d.hi);
    let efforts = CHANNELS.iter().map(|ch| (ch.to_string(), plateau(0.3, 3.0, if FLEXOR_CHANNELS.contains(ch) { 1.0 } else { CO_CONTRACTION }))).collect();
    out.push(SyntheticTrial { name: "isometric_090_final".into(), mode: Mode::Isometric { angle_deg: b }, duration_s: 3.8, efforts, rest_before_s: 60.0 });
    // Rests drawn from the seed: 45–75 s.
    let mut rng = ChaCha8Rng::seed_from_u64(seed ^ 0x4e57);
    for t in out.iter_mut().skip(1) {
        t.rest_before_s = 45.0 + 30.0 * rng.random::<f64>();
    }
    out
}

/// The benchmark session's EMG electrodes, and those over flexors.
const CHANNELS: [&str; 4] = ["biceps", "triceps", "BRA", "BRD"];
const FLEXOR_CHANNELS: [&str; 3] = ["biceps", "BRA", "BRD"];
/// Effort at rest and the antagonists' co-contraction (fractions of MVC).
const REST_LEVEL: f64 = 0.02;
const CO_CONTRACTION: f64 = 0.05;

/// An effort that rises over 0.25 s at `t0` to `level` and falls back at `t1`.
fn plateau(t0: f64, t1: f64, level: f64) -> Vec<(f64, f64)> {
    vec![(0.0, REST_LEVEL), (t0, REST_LEVEL), (t0 + 0.25, level), (t1, level), (t1 + 0.25, REST_LEVEL)]
}

/// The benchmark session's range of motion (deg).
struct SessionDesign {
    lo: f64,
    hi: f64,
}

impl SessionDesign {
    /// Isometric holds at 30, 60, 90 and 120°, a flexion then an extension effort each, at 50 % and 100 %.
    fn isometric_trials(&self, out: &mut Vec<SyntheticTrial>) {
        for effort in [0.5, 1.0] {
            let pct = (effort * 100.0) as u32;
            for a in [30.0f64, 60.0, 90.0, 120.0] {
                let a = a.clamp(self.lo, self.hi);
                let efforts = CHANNELS
                    .iter()
                    .map(|ch| {
                        let is_flex = FLEXOR_CHANNELS.contains(ch);
                        let (first, second) = if is_flex { (effort, CO_CONTRACTION) } else { (CO_CONTRACTION, effort) };
                        // "As fast and as hard as you can" at 100 % (a 0.1 s rise), a steady 0.25 s rise at 50 %.
                        let rise = if effort >= 1.0 { 0.1 } else { 0.25 };
                        (
                            ch.to_string(),
                            vec![
                                (0.0, REST_LEVEL),
                                (0.3, REST_LEVEL),
                                (0.3 + rise, first),
                                (1.6, first),
                                (1.6 + rise, REST_LEVEL),
                                (2.3, REST_LEVEL),
                                (2.3 + rise, second),
                                (3.6, second),
                                (3.6 + rise, REST_LEVEL),
                            ],
                        )
                    })
                    .collect();
                out.push(SyntheticTrial { name: format!("isometric_{a:03.0}_{pct:03}"), mode: Mode::Isometric { angle_deg: a }, duration_s: 4.2, efforts, rest_before_s: 60.0 });
            }
        }
    }

    /// Isokinetic flexion and extension over the range at 60, 120 and 180 °/s, at both efforts.
    fn isokinetic_trials(&self, out: &mut Vec<SyntheticTrial>) {
        let (lo, hi) = (self.lo, self.hi);
        for v in [60.0, 120.0, 180.0] {
            for effort in [0.5, 1.0] {
                let pct = (effort * 100.0) as u32;
                for (dir, from, to) in [("flexion", lo, hi), ("extension", hi, lo)] {
                    let pre = 0.4;
                    let dur = pre + (hi - lo) / v + 0.4;
                    let efforts = CHANNELS
                        .iter()
                        .map(|ch| {
                            let agonist = FLEXOR_CHANNELS.contains(ch) == (dir == "flexion");
                            (ch.to_string(), plateau(0.05, dur - 0.45, if agonist { effort } else { CO_CONTRACTION }))
                        })
                        .collect();
                    out.push(SyntheticTrial {
                        name: format!("isokinetic_{v:03.0}_{dir}_{pct:03}"),
                        mode: Mode::Isokinetic { from_deg: from, to_deg: to, velocity_dps: v, ramp_s: 0.05, preactivate_s: pre, free_when_slower: true },
                        duration_s: dur,
                        efforts,
                        rest_before_s: 60.0,
                    });
                }
            }
        }
    }

    /// Ramp-then-hold at 60 °/s between 30° and 90°, flexors or extensors
    /// active, once shortening and once stretched, at both efforts.
    fn ramp_trials(&self, out: &mut Vec<SyntheticTrial>) {
        let (a, b) = (30.0f64.clamp(self.lo, self.hi), 90.0f64.clamp(self.lo, self.hi));
        for effort in [0.5, 1.0] {
            let pct = (effort * 100.0) as u32;
            for (group, flexors_active) in [("flexors", true), ("extensors", false)] {
                // Flexors shorten in flexion; extensors in extension.
                let (short_from, short_to) = if flexors_active { (a, b) } else { (b, a) };
                for (kind, from, to) in [("shortening", short_from, short_to), ("stretch", short_to, short_from)] {
                    let pre = 0.6;
                    let ramp = (to - from).abs() / 60.0;
                    let dur = pre + ramp + 1.8;
                    let efforts = CHANNELS
                        .iter()
                        .map(|ch| {
                            let agonist = FLEXOR_CHANNELS.contains(ch) == flexors_active;
                            (ch.to_string(), plateau(0.1, dur - 0.5, if agonist { effort } else { CO_CONTRACTION }))
                        })
                        .collect();
                    out.push(SyntheticTrial {
                        name: format!("ramp_{group}_{kind}_{pct:03}"),
                        mode: Mode::Isokinetic { from_deg: from, to_deg: to, velocity_dps: 60.0, ramp_s: 0.05, preactivate_s: pre, free_when_slower: false },
                        duration_s: dur,
                        efforts,
                        rest_before_s: 60.0,
                    });
                }
            }
        }
    }
}

/// A hidden effect or control of the discovery benchmark: its name, what
/// its value means and the value used when none is given.
#[derive(Debug, Clone, Copy)]
pub struct HiddenEffect {
    /// Name, as `synth-session --effect` and the discovery report spell it.
    pub name: &'static str,
    /// The value's meaning and unit.
    pub value_meaning: &'static str,
    /// Default value.
    pub default_value: f64,
    /// Whether it is a control (the answer is "no missing effect").
    pub control: bool,
    /// Whether a value is usable.
    pub valid: fn(f64) -> bool,
    /// The usable values, in words.
    pub valid_range: &'static str,
}

/// Every effect and control `synth-session --effect` can hide.
pub const HIDDEN_EFFECTS: &[HiddenEffect] = &[
    HiddenEffect { name: "none", value_meaning: "unused", default_value: 0.0, control: true, valid: |_| true, valid_range: "any" },
    HiddenEffect { name: "strength", value_meaning: "flexor F_max scale (extensors 1/value)", default_value: 1.25, control: true, valid: |v| (0.2..=5.0).contains(&v), valid_range: "0.2–5" },
    HiddenEffect {
        name: "tendon_slack", value_meaning: "flexor l_ts scale (extensors 2 − value)", default_value: 1.04, control: true, valid: |v| (0.8..=1.2).contains(&v), valid_range: "0.8–1.2"
    },
    HiddenEffect {
        name: "optimal_fiber", value_meaning: "flexor l_opt scale (extensors 2 − value)", default_value: 1.10, control: true, valid: |v| (0.8..=1.2).contains(&v), valid_range: "0.8–1.2"
    },
    HiddenEffect { name: "delay", value_meaning: "electromechanical delay d (s)", default_value: 0.050, control: false, valid: |v| (0.0..=0.1).contains(&v), valid_range: "0–0.1 s" },
    HiddenEffect { name: "activation_nonlinearity", value_meaning: "Buchanan shape factor A", default_value: -1.5, control: false, valid: |v| (-3.0..0.0).contains(&v), valid_range: "[−3, 0)" },
    HiddenEffect {
        name: "activation_dynamics", value_meaning: "τ_deact (s), τ_act = τ_deact/4", default_value: 0.10, control: false, valid: |v| (0.005..=0.3).contains(&v), valid_range: "5–300 ms"
    },
    HiddenEffect { name: "length_dependent_activation", value_meaning: "Lloyd & Besier λ", default_value: 0.15, control: false, valid: |v| (0.0..=0.5).contains(&v), valid_range: "0–0.5" },
    HiddenEffect { name: "history", value_meaning: "K for shortening and stretch work (1/m)", default_value: -3.0, control: false, valid: |v| (-50.0..=50.0).contains(&v), valid_range: "±50 1/m" },
    HiddenEffect { name: "fatigue", value_meaning: "3CC fatigue rate F within trials (1/s)", default_value: 0.05, control: false, valid: |v| (0.0..=0.5).contains(&v), valid_range: "0–0.5 1/s" },
    HiddenEffect {
        name: "session_fatigue",
        value_meaning: "3CC fatigue rate F carried across the session (1/s)",
        default_value: 0.02,
        control: false,
        valid: |v| (0.0..=0.5).contains(&v),
        valid_range: "0–0.5 1/s",
    },
    HiddenEffect {
        name: "session_potentiation",
        value_meaning: "potentiation gain P_max carried across the session",
        default_value: 0.7,
        control: false,
        valid: |v| (0.0..=3.0).contains(&v),
        valid_range: "0–3",
    },
    HiddenEffect { name: "angle_offset", value_meaning: "recorded − anatomical elbow angle (deg)", default_value: 6.0, control: false, valid: |v| v.abs() <= 20.0, valid_range: "±20°" },
    HiddenEffect { name: "torque_offset", value_meaning: "torque offset c₀ (N m)", default_value: 1.5, control: false, valid: |v| v.abs() <= 20.0, valid_range: "±20 N m" },
    HiddenEffect { name: "gravity_correction_error", value_meaning: "fraction of the limb's weight torque left in", default_value: 0.3, control: false, valid: |v| v.abs() <= 1.0, valid_range: "±1" },
];

/// Parse `NAME[=VALUE]` into the hidden effect and its value.
pub fn parse_hidden_effect(spec: &str) -> Result<(HiddenEffect, f64)> {
    let (name, value) = match spec.split_once('=') {
        Some((n, v)) => (n.trim(), Some(v.trim())),
        None => (spec.trim(), None),
    };
    let h = HIDDEN_EFFECTS
        .iter()
        .find(|h| h.name == name)
        .ok_or_else(|| Error::invalid("<hidden effect>", name, "unknown effect", format!("use one of: {}", HIDDEN_EFFECTS.iter().map(|h| h.name).collect::<Vec<_>>().join(", "))))?;
    let v = match value {
        None => h.default_value,
        Some(v) => {
            let x: f64 = v.parse().map_err(|_| Error::invalid("<hidden effect>", spec, format!("`{v}` is not a number"), format!("give {}", h.value_meaning)))?;
            if !x.is_finite() {
                return Err(Error::invalid("<hidden effect>", spec, "the value is not finite", format!("give {}", h.value_meaning)));
            }
            x
        }
    };
    Ok((*h, v))
}

/// The subject of a discovery benchmark session: the model's own parameters
/// but for its activation filter (γ₁ −0.6, γ₂ −0.4 at 100 Hz; d = 0, A = the
/// model's preset −0.1) and the hidden effect at `value`; 0.3 N m torque
/// noise and raw EMG at 1 or 2 kHz (by seed), as the labs' sessions.
pub fn benchmark_subject(effect: &HiddenEffect, value: f64, seed: u64) -> Result<SyntheticSubject> {
    let mut s = SyntheticSubject {
        strength_flexors: 1.0,
        strength_extensors: 1.0,
        tendon_slack_flexors: 1.0,
        tendon_slack_extensors: 1.0,
        optimal_fiber_flexors: 1.0,
        optimal_fiber_extensors: 1.0,
        buchanan: BuchananParams { gamma1: -0.6, gamma2: -0.4, shape_factor: BuchananParams::default().shape_factor, delay_s: 0.0, sample_rate_hz: 100.0 },
        effects: EffectsConfig::default(),
        measurement: MeasurementParams::default(),
        torque_noise_nm: 0.3,
        emg_rate_hz: if seed.is_multiple_of(2) { 2000.0 } else { 1000.0 },
        drive: TruthDrive::NeuralDrive,
        seed,
        truth_contraction: None,
    };
    if !(effect.valid)(value) {
        return Err(Error::invalid("<hidden effect>", effect.name, format!("{value}: outside {}", effect.valid_range), format!("give {}", effect.value_meaning)));
    }
    hide(effect.name, value, &mut s)?;
    Ok(s)
}

/// Give the synthetic subject `s` the hidden effect `name` at `value` (checked against the effect's range).
fn hide(name: &str, value: f64, s: &mut SyntheticSubject) -> Result<()> {
    match name {
        "none" => {}
        "strength" => {
            s.strength_flexors = value;
            s.strength_extensors = 1.0 / value;
        }
        "tendon_slack" | "optimal_fiber" => {
            if name == "tendon_slack" {
                s.tendon_slack_flexors = value;
                s.tendon_slack_extensors = 2.0 - value;
            } else {
                s.optimal_fiber_flexors = value;
                s.optimal_fiber_extensors = 2.0 - value;
            }
        }
        "delay" => {
            s.buchanan.delay_s = value;
        }
        "activation_nonlinearity" => {
            s.buchanan.shape_factor = value;
        }
        "activation_dynamics" => {
            s.effects.activation_dynamics = Some(ActivationDynamicsParams { tau_act_s: value / 4.0, tau_deact_s: value });
        }
        "length_dependent_activation" => {
            s.effects.length_dependent_activation = Some(LengthDependentActivationParams::lloyd_besier(value));
        }
        "history" => {
            s.effects.history = Some(HistoryParams { k_shortening: value, k_stretch: value, tau_shortening_s: None, tau_stretch_s: None, ignore_stretch_before_shortening: false });
        }
        "fatigue" | "session_fatigue" => {
            s.effects.fatigue = Some(FatigueParams { f: value, across_trials: name == "session_fatigue", ..FatigueParams::default() });
        }
        "session_potentiation" => {
            s.effects.potentiation = Some(PotentiationParams { gain: value, tau_on_s: 1.0, tau_off_s: 60.0, across_trials: true });
        }
        "angle_offset" => {
            s.measurement.angle_offset_deg = value;
        }
        "torque_offset" => {
            s.measurement.torque_offset_nm = value;
        }
        "gravity_correction_error" => {
            s.measurement.gravity_correction_error = value;
        }
        other => return Err(Error::invalid("<hidden effect>", other, "unknown effect", "see --help")),
    }
    Ok(())
}

fn fmt(v: f64) -> String {
    format!("{v:.9e}")
}

/// Simulate one trial on the true subject, each MTC's across-trial effects
/// starting from `carry` (the end states of the previous trial and the rest
/// since), and return the result, the end states and the weight torque g(q)
/// at each recorded sample.
fn simulate_trial(
    truth: &Model,
    t: &SyntheticTrial,
    opts: &SimOptions,
    ctl: &mut EmgPlayback,
    carry: Option<(&[crate::muscle::effects::EffectsState], f64)>,
) -> Result<(TrialResult, Vec<crate::muscle::effects::EffectsState>, Vec<f64>)> {
    let elbow = truth.elbow_coordinate();
    let settings = DynamometerSettings::default();
    let dyno = Dynamometer::new(t.mode, settings, truth.coordinates[elbow].range);
    let start = dyno.start_angle().unwrap_or(truth.coordinates[elbow].default_value);
    let mut opts = opts.clone();
    opts.shoulder = Some(settings.shoulder_deg.to_radians());
    let mut sim = Simulation::new(truth, opts, Some(dyno), start, ctl)?;
    if let Some((previous, rest)) = carry {
        for k in 0..sim.mtc.len() {
            let fx = sim.units[k].effects;
            fx.carry_over(&mut sim.mtc[k].unit.effects, &previous[k], rest);
        }
    }
    let mut res = TrialResult::new(&t.name, truth.mtcs.iter().map(|m| m.name.clone()).collect());
    sim.run(t.duration_s, ctl, &mut res);
    let hinge = sim.hinge().copied();
    let weight: Vec<f64> = res.elbow.iter().map(|q| hinge.map(|h| h.gravity_torque(*q)).unwrap_or(0.0)).collect();
    Ok((res, sim.mtc.iter().map(|m| m.unit.effects.clone()).collect(), weight))
}

/// Simulate `trials` on the true subject and write them into `dir`; returns the sidecar paths.
pub fn write_session(model: &Model, subject: &SyntheticSubject, trials: &[SyntheticTrial], dir: &Path, force: bool) -> Result<Vec<PathBuf>> {
    let truth = true_model(model, subject);
    // Every target is checked before the first write: a refusal writes nothing.
    for t in trials {
        crate::safe_write::check_overwrite_data(&dir.join(format!("{}_emg.csv", t.name)), force)?;
        crate::safe_write::check_overwrite_data(&dir.join(format!("{}.csv", t.name)), force)?;
        crate::safe_write::check_overwrite(&dir.join(format!("{}.toml", t.name)), force)?;
    }
    std::fs::create_dir_all(dir).map_err(|e| Error::io(dir, e))?;
    let rate = subject.emg_rate_hz;
    let mut paths = Vec::new();
    let mut rng = ChaCha8Rng::seed_from_u64(subject.seed ^ 0x7e57);
    let mut session_time = 0.0;
    let mut carry: Option<Vec<crate::muscle::effects::EffectsState>> = None;
    for (ti, t) in trials.iter().enumerate() {
        session_time += if ti == 0 { 0.0 } else { t.rest_before_s };
        let trial_start = session_time;
        let (raw, mvc) = raw_emg(subject, ti, t)?;
        // Write the raw EMG with 9 significant digits, then process what was written, as the loader will.
        let emg_name = format!("{}_emg.csv", t.name);
        let written = write_emg_csv(&dir.join(&emg_name), &raw, rate)?;
        let envelopes: BTreeMap<String, emg::Channel> = written
            .iter()
            .map(|(ch, v)| Ok((ch.clone(), Chain::preset(ChainPreset::Seed003, Normalisation::Mvc { value: mvc[ch] }).apply(&emg::Channel { name: ch.clone(), rate, samples: v.clone() })?)))
            .collect::<Result<_>>()?;
        let drive = match subject.drive {
            TruthDrive::ProcessedEmg => envelopes,
            TruthDrive::NeuralDrive => neural_drive(t),
        };
        let mut ctl = EmgPlayback { envelopes: (0..truth.mtcs.len()).map(|k| drive.get(&synthetic_channel(&truth, k)).cloned()).collect(), default: 0.0 };
        let opts = SimOptions { record_every: (1.0 / (RECORD_HZ * 0.5e-3)).round() as usize, ..Default::default() };
        let (res, end_state, weight) = simulate_trial(&truth, t, &opts, &mut ctl, carry.as_deref().map(|c| (c, t.rest_before_s)))?;
        carry = Some(end_state);
        session_time += t.duration_s;
        let data_name = format!("{}.csv", t.name);
        write_data_csv(&dir.join(&data_name), &res, &weight, subject, trial_start, &mut rng)?;
        let sidecar = sidecar(&truth, subject, t, &data_name, &emg_name, mvc, trial_start);
        let side_path = dir.join(format!("{}.toml", t.name));
        let text = format!("# generated by brachium synthetic session (true subject: see the calibration docs)\n{}", toml::to_string(&sidecar).map_err(|e| Error::parse("trial sidecar", e))?);
        crate::safe_write::write_atomic(&side_path, text.as_bytes())?;
        paths.push(side_path);
    }
    Ok(paths)
}

/// Rows per second of the synthetic sessions' data CSVs.
const RECORD_HZ: f64 = 500.0;

/// Trial `ti`'s raw EMG per channel, and each channel's MVC envelope value (seed 003 chain).
fn raw_emg(subject: &SyntheticSubject, ti: usize, t: &SyntheticTrial) -> Result<(BTreeMap<String, emg::Channel>, BTreeMap<String, f64>)> {
    let rate = subject.emg_rate_hz;
    let mut raw = BTreeMap::new();
    let mut mvc = BTreeMap::new();
    for (ci, (ch, knots)) in t.efforts.iter().enumerate() {
        let seed = subject.seed.wrapping_mul(7919).wrapping_add((ti * 16 + ci) as u64);
        let mvc_raw = emg::synthetic::emg(ch, &emg::synthetic::Profile { knots: vec![(0.0, 1.0)] }, 3.0, rate, seed ^ 0x5eed, 0.0);
        let env = Chain::preset(ChainPreset::Seed003, Normalisation::Mvc { value: 1.0 }).apply(&mvc_raw)?;
        let (a, b) = ((1.0 * rate) as usize, (2.0 * rate) as usize);
        let mut mid: Vec<f64> = env.samples[a..b].to_vec();
        mid.sort_by(|a, b| a.total_cmp(b));
        mvc.insert(ch.clone(), mid[mid.len() / 2]);
        raw.insert(ch.clone(), emg::synthetic::emg(ch, &emg::synthetic::Profile { knots: knots.clone() }, t.duration_s + 0.1, rate, seed, 0.01));
    }
    Ok((raw, mvc))
}

/// Write the raw EMG CSV (9 significant digits); returns the values as written.
fn write_emg_csv(path: &Path, raw: &BTreeMap<String, emg::Channel>, rate: f64) -> Result<BTreeMap<String, Vec<f64>>> {
    let n = raw.values().next().map(|c| c.samples.len()).unwrap_or(0);
    let mut s = String::from("# generated by brachium synth-session: synthetic raw EMG (V), not a measurement\ntime_s");
    for ch in raw.keys() {
        s.push(',');
        s.push_str(ch);
    }
    s.push('\n');
    let mut written: BTreeMap<String, Vec<f64>> = raw.keys().map(|k| (k.clone(), Vec::with_capacity(n))).collect();
    for i in 0..n {
        s.push_str(&fmt(i as f64 / rate));
        for (ch, c) in raw {
            let v = fmt(c.samples[i]);
            written.get_mut(ch).unwrap().push(v.parse().unwrap());
            s.push(',');
            s.push_str(&v);
        }
        s.push('\n');
    }
    crate::safe_write::write_atomic(path, s.as_bytes())?;
    Ok(written)
}

/// The neural drive itself (the effort profiles at 1 kHz), as the true subject's excitation.
fn neural_drive(t: &SyntheticTrial) -> BTreeMap<String, emg::Channel> {
    t.efforts
        .iter()
        .map(|(ch, knots)| {
            let p = emg::synthetic::Profile { knots: knots.clone() };
            let samples = (0..=((t.duration_s + 0.1) * 1000.0) as usize).map(|i| p.at(i as f64 / 1000.0)).collect();
            (ch.clone(), emg::Channel { name: ch.clone(), rate: 1000.0, samples })
        })
        .collect()
}

/// Write the data CSV as the machine records it: angle offset, torque
/// offset and drift, the weight torque its correction missed, and Gaussian
/// torque noise (Box–Muller from `rng`).
fn write_data_csv(path: &Path, res: &TrialResult, weight: &[f64], subject: &SyntheticSubject, trial_start: f64, rng: &mut ChaCha8Rng) -> Result<()> {
    let me = &subject.measurement;
    let mut d = String::from("# generated by brachium synth-session: synthetic dynamometer data, not a measurement\ntime_s,elbow_deg,elbow_velocity_dps,torque_nm\n");
    for i in 0..res.len() {
        let (u1, u2): (f64, f64) = (rng.random::<f64>().max(1e-300), rng.random::<f64>());
        let noise = subject.torque_noise_nm * (-2.0 * u1.ln()).sqrt() * (2.0 * std::f64::consts::PI * u2).cos();
        let recorded = res.torque[i] + me.torque_offset_nm + me.torque_drift_nm_per_s * (trial_start + res.time[i]) + me.gravity_correction_error * weight[i];
        d.push_str(&format!("{},{},{},{}\n", fmt(res.time[i]), fmt(res.elbow[i].to_degrees() + me.angle_offset_deg), fmt(res.elbow_velocity[i].to_degrees()), fmt(recorded + noise)));
    }
    crate::safe_write::write_atomic(path, d.as_bytes())
}

/// The trial's sidecar: its files, protocol, session time and EMG mapping.
fn sidecar(truth: &Model, subject: &SyntheticSubject, t: &SyntheticTrial, data_name: &str, emg_name: &str, mvc: BTreeMap<String, f64>, trial_start: f64) -> TrialFile {
    let mut channels: BTreeMap<String, Vec<String>> = BTreeMap::new();
    for (k, m) in truth.mtcs.iter().enumerate() {
        channels.entry(synthetic_channel(truth, k)).or_default().push(m.name.clone());
    }
    TrialFile {
        format: TRIAL_FORMAT.into(),
        name: t.name.clone(),
        subject: Some(format!("synthetic subject (seed {})", subject.seed)),
        side: "right".into(),
        data: PathBuf::from(data_name),
        sample_rate_hz: RECORD_HZ,
        columns: Columns { time: "time_s".into(), angle: "elbow_deg".into(), velocity: Some("elbow_velocity_dps".into()), torque: Some("torque_nm".into()) },
        units: Units::default(),
        protocol: t.mode,
        dynamometer: DynamometerSettings::default(),
        effort: None,
        session_time_s: Some(trial_start),
        analysis_windows_s: None,
        emg: EmgSection {
            file: Some(PathBuf::from(emg_name)),
            time_column: Some("time_s".into()),
            sample_rate_hz: subject.emg_rate_hz,
            chain: ChainPreset::Seed003,
            normalisation: NormSpec::Mvc { values: mvc },
            default_excitation: 0.0,
            channels,
        },
    }
}
