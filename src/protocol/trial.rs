//! Trial files (`brachium-trial/1`): what a lab exports from a dynamometer
//! session — a CSV of time, angle, velocity and torque (and optionally EMG),
//! with a TOML sidecar naming the columns, units, sample rates, the EMG
//! channels and the MTCs each drives, the protocol, side and subject. EMG may
//! also come from a separate CSV or a C3D file.

use std::collections::BTreeMap;
use std::path::{Path, PathBuf};

use serde::{Deserialize, Serialize};

use super::dynamometer::{DynamometerSettings, Mode};
use crate::emg::{self, Chain, ChainPreset, Channel, Normalisation};
use crate::error::{Error, Result, read_to_string};
use crate::model::Model;

/// Version tag of trial files.
pub const TRIAL_FORMAT: &str = "brachium-trial/1";

/// Column names of the measured data.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Columns {
    /// Time column.
    pub time: String,
    /// Elbow angle column (flexion positive, 0 = extended).
    pub angle: String,
    /// Elbow angular velocity column.
    #[serde(default)]
    pub velocity: Option<String>,
    /// Dynamometer torque column (flexion positive).
    #[serde(default)]
    pub torque: Option<String>,
}

/// Units of the measured data.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Units {
    /// `deg` or `rad`.
    #[serde(default = "deg")]
    pub angle: String,
    /// `deg/s` or `rad/s`.
    #[serde(default = "dps")]
    pub velocity: String,
    /// `N m`.
    #[serde(default = "nm")]
    pub torque: String,
}

fn deg() -> String {
    "deg".into()
}
fn dps() -> String {
    "deg/s".into()
}
fn nm() -> String {
    "N m".into()
}

impl Default for Units {
    fn default() -> Self {
        Units { angle: deg(), velocity: dps(), torque: nm() }
    }
}

/// How recorded EMG envelopes are normalised.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(tag = "to", rename_all = "snake_case", deny_unknown_fields)]
pub enum NormSpec {
    /// Each channel's maximum in this trial.
    TrialMax,
    /// The processed envelope of each channel's MVC, in the envelope's units.
    Mvc {
        /// Channel → MVC envelope value.
        values: BTreeMap<String, f64>,
    },
}

/// The EMG section of a trial file.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct EmgSection {
    /// File with the EMG (`.csv` or `.c3d`), relative to the sidecar; default: the data CSV.
    #[serde(default)]
    pub file: Option<PathBuf>,
    /// Time column of an EMG CSV (default: the data's time column).
    #[serde(default)]
    pub time_column: Option<String>,
    /// Declared EMG sample rate (Hz), checked against the file.
    pub sample_rate_hz: f64,
    /// Processing chain preset (`seed003`, `ceinms`, `hof1981`, `sanger2007`).
    #[serde(default = "seed003")]
    pub chain: ChainPreset,
    /// Normalisation.
    #[serde(default = "trial_max")]
    pub normalisation: NormSpec,
    /// Excitation of MTCs no channel drives.
    #[serde(default)]
    pub default_excitation: f64,
    /// Channel name → MTCs it drives (one biceps electrode may drive both heads).
    pub channels: BTreeMap<String, Vec<String>>,
}

fn seed003() -> ChainPreset {
    ChainPreset::Seed003
}
fn trial_max() -> NormSpec {
    NormSpec::TrialMax
}

/// A trial sidecar.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct TrialFile {
    /// Always [`TRIAL_FORMAT`].
    pub format: String,
    /// Trial name.
    pub name: String,
    /// Subject identifier.
    #[serde(default)]
    pub subject: Option<String>,
    /// `right` or `left`.
    #[serde(default = "right")]
    pub side: String,
    /// Measured data, relative to the sidecar: a CSV, or an OpenSim motion
    /// or storage file (`.mot`, `.sto`; its `inDegrees` must agree with `units.angle`).
    pub data: PathBuf,
    /// Declared sample rate of the data CSV (Hz), checked against its time column.
    pub sample_rate_hz: f64,
    /// Column names.
    pub columns: Columns,
    /// Units.
    #[serde(default)]
    pub units: Units,
    /// Dynamometer mode of the trial.
    pub protocol: Mode,
    /// Machine settings.
    #[serde(default)]
    pub dynamometer: DynamometerSettings,
    /// Effort label (fraction of MVC) for reports.
    #[serde(default)]
    pub effort: Option<f64>,
    /// When the trial started, in seconds since the session started (the
    /// trials' order and the rests between them). Effects that act across
    /// trials (session fatigue, potentiation) and the torque drift need it;
    /// trial files without it load, and those effects then see no history.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub session_time_s: Option<f64>,
    /// The parts of the trial calibration and discovery fit and score, as
    /// `[start, end]` pairs in seconds from the trial's start (e.g. the
    /// isokinetic load range, leaving out the lever's acceleration and
    /// deceleration, as Biodex users do). Default: the whole trial.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub analysis_windows_s: Option<Vec<[f64; 2]>>,
    /// EMG.
    pub emg: EmgSection,
}

fn right() -> String {
    "right".into()
}

/// A loaded trial: measured kinematics and torque in SI, and per-MTC excitation envelopes.
#[derive(Debug, Clone)]
pub struct Trial {
    /// The sidecar.
    pub file: TrialFile,
    /// Where it was read from.
    pub path: PathBuf,
    /// Time (s), from 0.
    pub time: Vec<f64>,
    /// Elbow angle (rad).
    pub angle: Vec<f64>,
    /// Elbow speed (rad/s), if recorded.
    pub velocity: Option<Vec<f64>>,
    /// Dynamometer torque (N m, flexion positive), if recorded.
    pub torque: Option<Vec<f64>>,
    /// Processed envelope driving each MTC (None: default excitation).
    pub excitation: Vec<Option<Channel>>,
    /// Default excitation.
    pub default_excitation: f64,
}

impl Trial {
    /// Load a trial sidecar and its data for `model`.
    pub fn load(path: &Path, model: &Model) -> Result<Trial> {
        Trial::load_with_chain(path, model, None)
    }

    /// The same trial, its raw EMG processed again with the chain preset
    /// `chain` instead of the sidecar's (read from its files again).
    pub fn with_chain(&self, model: &Model, chain: ChainPreset) -> Result<Trial> {
        if self.file.emg.chain == chain {
            return Ok(self.clone());
        }
        Trial::load_with_chain(&self.path, model, Some(chain))
    }

    /// Load a trial, processing its EMG with `chain` (a preset name) if given, else with the sidecar's `emg.chain`.
    pub fn load_with_chain(path: &Path, model: &Model, chain: Option<ChainPreset>) -> Result<Trial> {
        let label = path.display().to_string();
        let mut file: TrialFile = toml::from_str(&read_to_string(path)?).map_err(|e| Error::parse(&label, e))?;
        if let Some(c) = chain {
            file.emg.chain = c;
        }
        if file.format != TRIAL_FORMAT {
            return Err(Error::invalid(&label, "format", format!("unknown format `{}`", file.format), format!("set format = \"{TRIAL_FORMAT}\"")));
        }
        if file.side != "right" {
            return Err(Error::invalid(&label, "side", format!("`{}`", file.side), "the arm26 model is a right arm: mirror left-arm data (flexion stays positive) and set side = \"right\""));
        }
        super::files::check_mode(&file.protocol, &label, "protocol")?;
        super::files::check_settings(&file.dynamometer, &label, "dynamometer")?;
        let dir = path.parent().unwrap_or(Path::new("."));
        let (data, cols) = read_data(&file, &label, dir, model)?;
        let excitation = read_excitations(&file, &label, dir, model, &cols, data.time.last().copied().unwrap_or(0.0))?;
        check_timing(&file, &label, data.time.last().copied().unwrap_or(0.0))?;
        let default_excitation = file.emg.default_excitation;
        let Data { time, angle, velocity, torque } = data;
        Ok(Trial { path: path.to_path_buf(), file, time, angle, velocity, torque, excitation, default_excitation })
    }

    /// Duration of the measured data (s).
    pub fn duration(&self) -> f64 {
        self.time.last().copied().unwrap_or(0.0)
    }

    /// Measured value of a series at time `t` (linear interpolation).
    pub fn sample(series: &[f64], rate: f64, t: f64) -> f64 {
        crate::numerics::sample_at(series, rate, t)
    }

    /// Sample rate of the measured data (Hz).
    pub fn rate(&self) -> f64 {
        self.file.sample_rate_hz
    }
}

/// A trial's kinematics and torque, in SI units, on its own time base.
struct Data {
    time: Vec<f64>,
    angle: Vec<f64>,
    velocity: Option<Vec<f64>>,
    torque: Option<Vec<f64>>,
}

/// The data CSV: the declared sample rate checked against the time column,
/// units converted to SI, angles inside the model's range. Also returns every
/// column (the EMG may be among them).
fn read_data(file: &TrialFile, label: &str, dir: &Path, model: &Model) -> Result<(Data, Vec<Channel>)> {
    let data_path = dir.join(&file.data);
    let dlabel = data_path.display().to_string();
    let storage = data_path.extension().and_then(|x| x.to_str()).is_some_and(|x| x.eq_ignore_ascii_case("mot") || x.eq_ignore_ascii_case("sto"));
    let cols = if storage {
        // An OpenSim motion or storage file: its header says whether angles are in degrees.
        let (cols, in_degrees) = emg::read_storage(&data_path, &file.columns.time)?;
        let declared = file.units.angle.as_str();
        if let Some(deg) = in_degrees
            && (deg != (declared == "deg"))
        {
            return Err(Error::invalid(
                label,
                "units.angle",
                format!("`{declared}`, but {dlabel} says inDegrees={}", if deg { "yes" } else { "no" }),
                format!("set units.angle = \"{}\" (and units.velocity to match)", if deg { "deg" } else { "rad" }),
            ));
        }
        cols
    } else {
        emg::read_csv(&data_path, &file.columns.time)?
    };
    let get = |name: &str, field: &str| -> Result<&Channel> {
        cols.iter()
            .find(|c| c.name == name)
            .ok_or_else(|| Error::invalid(label, field, format!("column `{name}` is not in {dlabel}"), format!("columns are: {}", cols.iter().map(|c| c.name.as_str()).collect::<Vec<_>>().join(", "))))
    };
    let rate = cols.first().map(|c| c.rate).unwrap_or(0.0);
    if (rate - file.sample_rate_hz).abs() > 1e-6 * file.sample_rate_hz {
        return Err(Error::invalid(
            label,
            "sample_rate_hz",
            format!("{} Hz declared, but the time column of {dlabel} steps at {rate:.6} Hz", file.sample_rate_hz),
            "correct sample_rate_hz or the time column",
        ));
    }
    let to_rad = |unit: &str, field: &str| -> Result<f64> {
        match unit {
            "deg" | "deg/s" => Ok(std::f64::consts::PI / 180.0),
            "rad" | "rad/s" => Ok(1.0),
            other => Err(Error::invalid(label, field, format!("unknown unit `{other}`"), "use deg, rad, deg/s or rad/s")),
        }
    };
    let a_scale = to_rad(&file.units.angle, "units.angle")?;
    let raw_angle = &get(&file.columns.angle, "columns.angle")?.samples;
    // Radians declared as degrees: a motion of more than half a degree that stays within 0–2.8 "degrees".
    let (lo, hi) = raw_angle.iter().fold((f64::INFINITY, f64::NEG_INFINITY), |(l, h), v| (l.min(*v), h.max(*v)));
    if file.units.angle == "deg" && lo >= -0.2 && hi <= 2.8 && hi - lo > 0.5 {
        return Err(Error::invalid(
            label,
            "units.angle",
            format!("`deg`, but the angle column of {dlabel} spans {lo:.3}–{hi:.3}: radians, not degrees"),
            "set units.angle = \"rad\" (and units.velocity = \"rad/s\" if the velocity is in rad/s too)",
        ));
    }
    let angle: Vec<f64> = raw_angle.iter().map(|v| v * a_scale).collect();
    let range = model.coordinates[model.elbow_coordinate()].range;
    if let Some((i, a)) = angle.iter().enumerate().find(|(_, a)| !(**a >= range[0] - 0.2 && **a <= range[1] + 0.2)) {
        return Err(Error::invalid(
            label,
            "columns.angle",
            format!("row {} has an elbow angle of {:.1}°, far outside the model's {:.0}°–{:.0}°", i + 2, a.to_degrees(), range[0].to_degrees(), range[1].to_degrees()),
            "check the angle units and the zero (0° = full extension, flexion positive)",
        ));
    }
    let velocity = match &file.columns.velocity {
        Some(c) => {
            let s = to_rad(&file.units.velocity, "units.velocity")?;
            let v: Vec<f64> = get(c, "columns.velocity")?.samples.iter().map(|v| v * s).collect();
            check_velocity(&v, &angle, rate, label, &dlabel)?;
            Some(v)
        }
        None => None,
    };
    let torque = match &file.columns.torque {
        Some(c) => {
            if !matches!(file.units.torque.as_str(), "N m" | "Nm" | "N·m" | "N.m") {
                return Err(Error::invalid(label, "units.torque", format!("unknown unit `{}`", file.units.torque), "give torque in N m"));
            }
            let t = get(c, "columns.torque")?.samples.clone();
            if let Some((i, v)) = t.iter().enumerate().find(|(_, v)| !(v.abs() <= MAX_TORQUE_NM)) {
                return Err(Error::invalid(
                    label,
                    "columns.torque",
                    format!("row {} of {dlabel} has a torque of {v:e} N m, beyond what a dynamometer measures (±{MAX_TORQUE_NM} N m)", i + 2),
                    "check the torque column and its units (N m)",
                ));
            }
            Some(t)
        }
        None => None,
    };
    let time: Vec<f64> = (0..angle.len()).map(|k| k as f64 / rate).collect();
    Ok((Data { time, angle, velocity, torque }, cols))
}

/// Refuse an EMG channel holding a sample 10⁴ times its median magnitude (a
/// corrupted sample or a unit change mid-file: surface EMG bursts reach some
/// hundred times the resting level), naming the channel, the row and the value.
fn check_spikes(raw: &Channel, label: &str, ch: &str) -> Result<()> {
    let mut mags: Vec<f64> = raw.samples.iter().map(|v| v.abs()).collect();
    let mid = mags.len() / 2;
    let median = *mags.select_nth_unstable_by(mid, f64::total_cmp).1;
    if median > 0.0
        && let Some((i, v)) = raw.samples.iter().enumerate().find(|(_, v)| v.abs() > 1e4 * median)
    {
        return Err(Error::invalid(
            label,
            format!("emg.channels.{ch}"),
            format!("sample {i} (t = {:.4} s) is {v:e}, {:.0e} times the channel's median magnitude {median:.3e}", i as f64 / raw.rate, v.abs() / median),
            "remove the corrupted samples, or check that the channel has one unit throughout",
        ));
    }
    Ok(())
}

/// Largest torque a trial may hold (N m): a Biodex System 4 measures up to 680 N m.
pub const MAX_TORQUE_NM: f64 = 1000.0;
/// Largest elbow speed a trial may hold (rad/s, about 2900 °/s; a Biodex drives at most 500 °/s).
pub const MAX_SPEED_RAD_S: f64 = 50.0;

/// Refuse a velocity column out of range, or one that disagrees with the
/// angle's derivative. Where the elbow moves (RMS of dθ/dt above 0.1 rad/s),
/// the derivative is taken over ±20 ms (so encoder noise does not dominate
/// it) and regressed on the column: the column is Σv²/Σv·dθ times the
/// derivative, which must lie in [0.5, 2] — a wrong unit gives 1/57 or 57, a
/// flipped sign −1. (Noise in dθ/dt does not bias this ratio; noise in the
/// column raises it a little.)
fn check_velocity(v: &[f64], angle: &[f64], rate: f64, label: &str, dlabel: &str) -> Result<()> {
    if let Some((i, w)) = v.iter().enumerate().find(|(_, w)| !(w.abs() <= MAX_SPEED_RAD_S)) {
        return Err(Error::invalid(label, "columns.velocity", format!("row {} of {dlabel} has a speed of {w:e} rad/s", i + 2), "check the velocity column and units.velocity (deg/s or rad/s)"));
    }
    let h = ((0.02 * rate).round() as usize).max(1);
    if v.len() != angle.len() || angle.len() < 2 * h + 1 {
        return Ok(());
    }
    let d: Vec<f64> = (h..angle.len() - h).map(|k| (angle[k + h] - angle[k - h]) * rate / (2 * h) as f64).collect();
    let moving = (d.iter().map(|x| x * x).sum::<f64>() / d.len() as f64).sqrt() >= 0.1;
    if !moving {
        return Ok(());
    }
    let col = &v[h..v.len() - h];
    let vv = col.iter().map(|x| x * x).sum::<f64>();
    let ratio = if vv == 0.0 { 0.0 } else { vv / col.iter().zip(&d).map(|(a, b)| a * b).sum::<f64>() };
    if !(0.5..=2.0).contains(&ratio) {
        return Err(Error::invalid(
            label,
            "columns.velocity",
            format!("the velocity column of {dlabel} is {ratio:.3} × the angle's derivative: they disagree"),
            "check units.velocity (deg/s or rad/s) and the sign (flexion positive), or leave columns.velocity out",
        ));
    }
    Ok(())
}

/// Each MTC's excitation: the `[emg]` channels (from the data CSV's `cols`,
/// a separate CSV or a C3D) checked for rate, values and length
/// (`data_end`, s), processed with the chain and mapped to their MTCs.
fn read_excitations(file: &TrialFile, label: &str, dir: &Path, model: &Model, cols: &[Channel], data_end: f64) -> Result<Vec<Option<Channel>>> {
    let e = &file.emg;
    let emg_channels: Vec<Channel> = match &e.file {
        None => cols.to_vec(),
        Some(f) => {
            let p = dir.join(f);
            if p.extension().and_then(|x| x.to_str()).map(|x| x.eq_ignore_ascii_case("c3d")).unwrap_or(false) {
                emg::c3d::read(&p)?
            } else {
                emg::read_csv(&p, e.time_column.as_deref().unwrap_or(&file.columns.time))?
            }
        }
    };
    let mut excitation: Vec<Option<Channel>> = vec![None; model.mtcs.len()];
    for (ch, mtcs) in &e.channels {
        let raw = emg_channels.iter().find(|c| &c.name == ch).ok_or_else(|| {
            Error::invalid(label, format!("emg.channels.{ch}"), "no EMG channel of that name", format!("channels are: {}", emg_channels.iter().map(|c| c.name.as_str()).collect::<Vec<_>>().join(", ")))
        })?;
        if (raw.rate - e.sample_rate_hz).abs() > 1e-6 * e.sample_rate_hz {
            return Err(Error::invalid(label, "emg.sample_rate_hz", format!("{} Hz declared, channel `{ch}` is sampled at {} Hz", e.sample_rate_hz, raw.rate), "correct emg.sample_rate_hz"));
        }
        raw.validate(&format!("{label} (emg channel `{ch}`)"))?;
        check_spikes(raw, label, ch)?;
        let emg_end = (raw.samples.len() - 1) as f64 / raw.rate;
        if emg_end + 0.01 < data_end {
            return Err(Error::invalid(
                label,
                format!("emg.channels.{ch}"),
                format!("the EMG ends at {emg_end:.3} s, the data at {data_end:.3} s"),
                "give EMG for the whole trial, or cut the data to the EMG's length (brachium does not extrapolate EMG)",
            ));
        }
        let norm = match &e.normalisation {
            NormSpec::TrialMax => Normalisation::TrialMax,
            NormSpec::Mvc { values } => {
                Normalisation::Mvc { value: *values.get(ch).ok_or_else(|| Error::invalid(label, format!("emg.normalisation.values.{ch}"), "no MVC value for this channel", "add one"))? }
            }
        };
        let env = Chain::preset(e.chain, norm).apply(raw)?;
        for m in mtcs {
            let k = model.mtc_index(m).ok_or_else(|| {
                Error::invalid(
                    label,
                    format!("emg.channels.{ch}"),
                    format!("no MTC `{m}` in the model"),
                    format!("MTCs are: {}", model.mtcs.iter().map(|x| x.name.as_str()).collect::<Vec<_>>().join(", ")),
                )
            })?;
            excitation[k] = Some(env.clone());
        }
    }
    if !(0.0..=1.0).contains(&e.default_excitation) {
        return Err(Error::invalid(label, "emg.default_excitation", format!("{}", e.default_excitation), "give a value in [0, 1]"));
    }
    Ok(excitation)
}

/// The analysis windows lie inside the trial's 0–`end` s, and the session time is plausible.
fn check_timing(file: &TrialFile, label: &str, end: f64) -> Result<()> {
    if let Some(ws) = &file.analysis_windows_s {
        if ws.is_empty() {
            return Err(Error::invalid(label, "analysis_windows_s", "an empty list leaves nothing to fit", "give at least one [start, end] window, or remove the field to use the whole trial"));
        }
        for (i, w) in ws.iter().enumerate() {
            if !(w[0].is_finite() && w[1].is_finite() && w[0] >= 0.0 && w[0] < w[1] && w[1] <= end + 1e-9) {
                return Err(Error::invalid(label, format!("analysis_windows_s[{i}]"), format!("[{}, {}] s", w[0], w[1]), format!("give start < end within the trial's 0–{end:.3} s")));
            }
        }
    }
    if let Some(ts) = file.session_time_s
        && !(ts.is_finite() && (0.0..=86_400.0).contains(&ts))
    {
        return Err(Error::invalid(label, "session_time_s", format!("{ts}"), "give the trial's start in seconds since the session started, within a day"));
    }
    Ok(())
}

/// Load the trial sidecars of a session: each path is a sidecar or a
/// directory, searched for `*.toml` (sorted by name); the EMG processed with
/// `chain` (a preset) instead of each file's own when given. An empty
/// session is an error.
pub fn load_session(session: &[PathBuf], model: &Model, chain: Option<ChainPreset>) -> Result<Vec<Trial>> {
    let mut sidecars = Vec::new();
    for p in session {
        if p.is_dir() {
            let mut v: Vec<PathBuf> = std::fs::read_dir(p).map_err(|e| Error::io(p, e))?.filter_map(|e| e.ok().map(|e| e.path())).filter(|p| p.extension().is_some_and(|x| x == "toml")).collect();
            v.sort();
            sidecars.extend(v);
        } else {
            sidecars.push(p.clone());
        }
    }
    if sidecars.is_empty() {
        return Err(Error::invalid("<cli>", "session", "no trial sidecar (*.toml) found", "give a directory of brachium-trial/1 sidecars or the files"));
    }
    sidecars.iter().map(|p| Trial::load_with_chain(p, model, chain)).collect()
}
