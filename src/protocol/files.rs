//! Protocol files (`brachium-protocol/1`, TOML): the trials of a session —
//! dynamometer mode, duration, and what drives the muscles.

use std::path::{Path, PathBuf};

use serde::{Deserialize, Serialize};

use super::dynamometer::{DynamometerSettings, Mode};
use crate::error::{Error, Result, read_to_string};

/// Version tag of protocol files.
pub const PROTOCOL_FORMAT: &str = "brachium-protocol/1";

/// What drives the MTCs in a trial.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(tag = "kind", rename_all = "snake_case", deny_unknown_fields)]
pub enum Drive {
    /// Activations held at levels (`GROUP=VALUE,…`; others 0).
    Activation {
        /// Levels, e.g. `flexors=1`.
        levels: String,
    },
    /// Excitations at levels, through each MTC's activation dynamics.
    Excitation {
        /// Levels, e.g. `flexors=1,extensors=0.05`.
        levels: String,
    },
    /// Built-in synthetic EMG following an effort profile, processed like
    /// recorded EMG (seed 003 chain, MVC-normalised).
    SyntheticEmg {
        /// Agonists (`GROUP` or MTC list, comma separated), e.g. `flexors`; empty: relaxed.
        agonists: String,
        /// Agonist effort (fraction of MVC).
        effort: f64,
        /// Antagonist co-contraction (fraction of MVC).
        #[serde(default = "co")]
        co_contraction: f64,
        /// When the effort starts rising (s).
        #[serde(default = "start")]
        start_s: f64,
        /// Rise and fall time (s).
        #[serde(default = "ramp")]
        ramp_s: f64,
        /// When the effort starts falling (s); default: 0.3 s before the end.
        #[serde(default)]
        end_s: Option<f64>,
        /// Random seed of the noise.
        #[serde(default = "seed")]
        seed: u64,
        /// Processing chain (`seed003`, `ceinms`, `hof1981`, `sanger2007`).
        #[serde(default = "chain")]
        chain: crate::emg::ChainPreset,
    },
    /// Recorded EMG (and measured data) from a trial file.
    Trial {
        /// Trial sidecar (`brachium-trial/1`), relative to the protocol file.
        file: PathBuf,
    },
}

fn co() -> f64 {
    0.05
}
fn start() -> f64 {
    0.2
}
fn ramp() -> f64 {
    0.2
}
fn seed() -> u64 {
    1
}
fn chain() -> crate::emg::ChainPreset {
    crate::emg::ChainPreset::Seed003
}

/// One trial of a protocol.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct TrialSpec {
    /// Trial name (file names of outputs).
    pub name: String,
    /// Duration (s); default: the mode's movement plus 0.5 s, or 3 s.
    #[serde(default)]
    pub duration_s: Option<f64>,
    /// Dynamometer mode.
    pub mode: Mode,
    /// Muscle drive.
    pub drive: Drive,
    /// Effort label for reports (e.g. 0.5 or 1.0).
    #[serde(default)]
    pub effort: Option<f64>,
}

impl TrialSpec {
    /// The trial's duration.
    pub fn duration(&self) -> f64 {
        self.duration_s.unwrap_or_else(|| {
            let d = super::Dynamometer::new(self.mode, DynamometerSettings::default(), [0.0, 3.0]).movement_duration();
            if d > 0.0 { d + 0.5 } else { 3.0 }
        })
    }
}

/// Simulation settings of a protocol.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct SimSection {
    /// Step (s).
    #[serde(default = "dt")]
    pub dt_s: f64,
    /// Contraction model for every MTC.
    #[serde(default)]
    pub muscle_model: Option<crate::model::ContractionModel>,
    /// MTCs that exert no force.
    #[serde(default)]
    pub exclude: Vec<String>,
    /// Rows recorded per second in results.
    #[serde(default = "record_hz")]
    pub record_hz: f64,
}

fn dt() -> f64 {
    0.5e-3
}
fn record_hz() -> f64 {
    1000.0
}

impl Default for SimSection {
    fn default() -> Self {
        SimSection { dt_s: dt(), muscle_model: None, exclude: Vec::new(), record_hz: record_hz() }
    }
}

/// A protocol file.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ProtocolFile {
    /// Always [`PROTOCOL_FORMAT`].
    pub format: String,
    /// Session name.
    #[serde(default)]
    pub name: String,
    /// Model directory (relative to the file); the CLI's `--model` overrides.
    #[serde(default)]
    pub model: Option<PathBuf>,
    /// Simulation settings.
    #[serde(default)]
    pub sim: SimSection,
    /// Dynamometer settings.
    #[serde(default)]
    pub dynamometer: DynamometerSettings,
    /// Trials in order.
    pub trials: Vec<TrialSpec>,
}

impl ProtocolFile {
    /// Read and check a protocol file.
    pub fn load(path: &Path) -> Result<ProtocolFile> {
        let label = path.display().to_string();
        let p: ProtocolFile = toml::from_str(&read_to_string(path)?).map_err(|e| Error::parse(&label, e))?;
        if p.format != PROTOCOL_FORMAT {
            return Err(Error::invalid(&label, "format", format!("unknown format `{}`", p.format), format!("set format = \"{PROTOCOL_FORMAT}\"")));
        }
        p.check(&label)?;
        Ok(p)
    }

    /// Check values a parser cannot.
    pub fn check(&self, label: &str) -> Result<()> {
        if !(self.sim.dt_s > 0.0 && self.sim.dt_s <= 5e-3) {
            return Err(Error::invalid(label, "sim.dt_s", format!("{} s", self.sim.dt_s), "use a step between 0 and 5 ms"));
        }
        if self.trials.is_empty() {
            return Err(Error::invalid(label, "trials", "no trials", "add [[trials]] entries"));
        }
        let mut names = std::collections::HashSet::new();
        for t in &self.trials {
            if !names.insert(&t.name) {
                return Err(Error::invalid(label, format!("trials[{}]", t.name), "duplicate trial name", "give every trial its own name"));
            }
            check_mode(&t.mode, label, &format!("trials[{}].mode", t.name))?;
            if let Some(d) = t.duration_s
                && !(d > 0.0 && d <= 600.0)
            {
                return Err(Error::invalid(label, format!("trials[{}].duration_s", t.name), format!("{d} s"), "use a duration between 0 and 600 s"));
            }
            if let Drive::SyntheticEmg { effort, co_contraction, .. } = &t.drive {
                for (f, v) in [("effort", effort), ("co_contraction", co_contraction)] {
                    if !(0.0..=1.0).contains(v) {
                        return Err(Error::invalid(label, format!("trials[{}].drive.{f}", t.name), format!("{v}"), "give a fraction of MVC in [0, 1]"));
                    }
                }
            }
        }
        Ok(())
    }
}

/// Check a dynamometer mode's numbers.
pub fn check_mode(mode: &Mode, label: &str, field: &str) -> Result<()> {
    let bad = |what: &str, fix: &str| Err(Error::invalid(label, format!("{field}.{what}"), "invalid value", fix));
    match *mode {
        Mode::Isokinetic { velocity_dps, ramp_s, preactivate_s, from_deg, to_deg, .. } => {
            if !(velocity_dps > 0.0 && velocity_dps <= 500.0) {
                return bad("velocity_dps", "give a speed in (0, 500] deg/s");
            }
            if ramp_s < 0.0 || preactivate_s < 0.0 {
                return bad("ramp_s", "times must not be negative");
            }
            if from_deg == to_deg {
                return bad("to_deg", "from and to must differ");
            }
        }
        Mode::Passive { velocity_dps, from_deg, to_deg } => {
            if !(velocity_dps > 0.0 && velocity_dps <= 100.0) {
                return bad("velocity_dps", "give a slow speed in (0, 100] deg/s");
            }
            if from_deg == to_deg {
                return bad("to_deg", "from and to must differ");
            }
        }
        Mode::Isotonic { torque_nm, .. } if !(torque_nm >= 0.0 && torque_nm.is_finite()) => {
            return bad("torque_nm", "give a non-negative resisting torque");
        }
        _ => {}
    }
    Ok(())
}
