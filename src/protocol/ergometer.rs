//! The isolated-muscle ergometer protocol (`brachium-ergometer/1`, TOML): what
//! the ergometer does to one MTC — its length over time, or a load it holds
//! after a release — and the stimulus it gets, as in the source papers'
//! experiments (isometric tetani, ramps, isovelocity stretches and
//! shortenings, quick releases, isotonic contractions).

use std::path::Path;

use serde::{Deserialize, Serialize};

use crate::error::{Error, Result, read_to_string};

/// Longest ergometer run (s).
pub const MAX_DURATION_S: f64 = 3600.0;
/// Most rows an ergometer run records (each a few hundred bytes in memory).
pub const MAX_RECORDED_ROWS: f64 = 5.0e6;
/// Most integration steps of one run (an hour at 36 µs): bounds its time.
pub const MAX_STEPS: f64 = 1e8;

/// Version tag of ergometer protocol files.
pub const ERGOMETER_FORMAT: &str = "brachium-ergometer/1";

/// MTC length program.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(tag = "kind", rename_all = "snake_case", deny_unknown_fields)]
pub enum LengthProgram {
    /// Constant length.
    Isometric {
        /// MTC length (m).
        length_m: f64,
    },
    /// Linear ramp from `from_m` to `to_m` between `start_s` and `start_s + duration_s`, held before and after.
    Ramp {
        /// Length before the ramp (m).
        from_m: f64,
        /// Length after the ramp (m).
        to_m: f64,
        /// Ramp start (s).
        start_s: f64,
        /// Ramp duration (s).
        duration_s: f64,
    },
    /// Piecewise-linear length table (held beyond its ends).
    Table {
        /// Times (s), increasing.
        time_s: Vec<f64>,
        /// Lengths (m).
        length_m: Vec<f64>,
    },
    /// Held at `length_m` until `release_s`, then released against a constant
    /// load carried by a lever of equivalent mass `mass_kg` (Hill's afterloaded
    /// lever): isotonic from the release on.
    QuickRelease {
        /// Length until the release (m).
        length_m: f64,
        /// Release time (s).
        release_s: f64,
        /// Load after the release (N, pulling the MTC longer).
        load_n: f64,
        /// Equivalent mass of lever and load (kg).
        #[serde(default = "lever_mass")]
        mass_kg: f64,
        /// Shortest length the stop allows (m); the lever rests on it.
        #[serde(default)]
        stop_m: f64,
    },
}

fn lever_mass() -> f64 {
    0.01
}

/// Stimulus program: the activation (or excitation) over time.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(tag = "kind", rename_all = "snake_case", deny_unknown_fields)]
pub enum Stimulus {
    /// Constant level.
    Constant {
        /// Level (0..1).
        level: f64,
    },
    /// `level` from `on_s` to `off_s`, 0 elsewhere.
    Step {
        /// Onset (s).
        on_s: f64,
        /// Offset (s).
        off_s: f64,
        /// Level (0..1).
        level: f64,
    },
    /// Linear rise from 0 at `on_s` to `level` at `on_s + rise_s`, held until `off_s`
    /// (seed 004 eq 2: t_max = 0.1 s).
    Ramp {
        /// Onset (s).
        #[serde(default)]
        on_s: f64,
        /// Rise time (s).
        rise_s: f64,
        /// Offset (s); absent means never.
        #[serde(default = "forever")]
        off_s: f64,
        /// Level (0..1).
        level: f64,
    },
    /// Piecewise-linear table.
    Table {
        /// Times (s), increasing.
        time_s: Vec<f64>,
        /// Levels (0..1).
        level: Vec<f64>,
    },
    /// Neural pulse train (seed 000 eq A3): half-sine pulses of `pulse_s`
    /// (1 ms) at `rate_hz` from `on_s`, the last one starting before `off_s`.
    /// A single pulse (a twitch) is `rate_hz` with `off_s` just after `on_s`.
    PulseTrain {
        /// Stimulation rate (Hz).
        rate_hz: f64,
        /// First pulse (s).
        on_s: f64,
        /// No pulse starts at or after this time (s).
        off_s: f64,
        /// Pulse width: half a sine period (s); seed 000: 1 ms.
        #[serde(default = "pulse_width")]
        pulse_s: f64,
        /// Pulse amplitude.
        #[serde(default = "unit_amplitude")]
        amplitude: f64,
    },
}

fn pulse_width() -> f64 {
    1e-3
}
fn unit_amplitude() -> f64 {
    1.0
}

fn forever() -> f64 {
    f64::INFINITY
}

/// Whether the stimulus is the activation itself or an excitation passed
/// through the muscle's activation dynamics.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize, Default)]
#[serde(rename_all = "snake_case")]
pub enum StimulusMeaning {
    /// The stimulus is the activation.
    #[default]
    Activation,
    /// The stimulus is the excitation.
    Excitation,
}

/// An ergometer protocol file.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ErgometerProtocol {
    /// Always [`ERGOMETER_FORMAT`].
    pub format: String,
    /// Protocol name.
    pub name: String,
    /// Duration (s).
    pub duration_s: f64,
    /// Time step (s).
    #[serde(default = "step")]
    pub dt_s: f64,
    /// Record every n-th step.
    #[serde(default = "one")]
    pub record_every: usize,
    /// What the stimulus means.
    #[serde(default)]
    pub stimulus_is: StimulusMeaning,
    /// Length program.
    pub length: LengthProgram,
    /// Stimulus program.
    pub stimulus: Stimulus,
}

fn step() -> f64 {
    1e-4
}
fn one() -> usize {
    1
}

fn check_table(label: &str, field: &str, t: &[f64], v: &[f64]) -> Result<()> {
    if t.is_empty() || t.len() != v.len() {
        return Err(Error::invalid(label, field, format!("{} times and {} values", t.len(), v.len()), "give one value per time, at least one"));
    }
    if let Some(i) = (1..t.len()).find(|&i| !(t[i] > t[i - 1])) {
        return Err(Error::invalid(label, field, format!("time_s[{i}] = {} does not follow {}", t[i], t[i - 1]), "give strictly increasing times"));
    }
    if t.iter().chain(v).any(|x| !x.is_finite()) {
        return Err(Error::invalid(label, field, "a value is NaN or infinite", "give finite numbers"));
    }
    Ok(())
}

fn interp(t: &[f64], v: &[f64], x: f64) -> f64 {
    if x <= t[0] {
        return v[0];
    }
    if x >= t[t.len() - 1] {
        return v[v.len() - 1];
    }
    let k = t.partition_point(|&s| s <= x) - 1;
    let w = (x - t[k]) / (t[k + 1] - t[k]);
    v[k] + w * (v[k + 1] - v[k])
}

impl ErgometerProtocol {
    /// Read and check a protocol file.
    pub fn load(path: &Path) -> Result<Self> {
        let label = path.display().to_string();
        let p: ErgometerProtocol = toml::from_str(&read_to_string(path)?).map_err(|e| Error::parse(&label, e))?;
        p.check(&label)?;
        Ok(p)
    }

    /// Check the values (`label` names the file in errors).
    pub fn check(&self, label: &str) -> Result<()> {
        if self.format != ERGOMETER_FORMAT {
            return Err(Error::invalid(label, "format", format!("unknown format `{}`", self.format), format!("set `format = \"{ERGOMETER_FORMAT}\"`")));
        }
        if !(self.duration_s.is_finite() && self.duration_s > 0.0) {
            return Err(Error::invalid(label, "duration_s", format!("{} is not a positive duration", self.duration_s), "give the duration in seconds"));
        }
        if !(self.dt_s.is_finite() && self.dt_s > 0.0 && self.dt_s <= 0.01) {
            return Err(Error::invalid(label, "dt_s", format!("{} s is not a usable step", self.dt_s), "use a step in (0, 0.01] s; 1e-4 s is the default"));
        }
        if self.duration_s > MAX_DURATION_S {
            return Err(Error::invalid(label, "duration_s", format!("{} s", self.duration_s), format!("an ergometer run is at most {MAX_DURATION_S} s (one hour); split longer experiments")));
        }
        let steps = self.duration_s / self.dt_s;
        if steps > MAX_STEPS {
            return Err(Error::invalid(
                label,
                "dt_s",
                format!("{:e} steps ({} s at {:e} s)", steps, self.duration_s, self.dt_s),
                format!("a run takes at most {MAX_STEPS:e} steps: a larger dt_s or a shorter duration_s"),
            ));
        }
        if self.record_every == 0 {
            return Err(Error::invalid(label, "record_every", "0", "record every n ≥ 1 steps"));
        }
        let rows = self.duration_s / self.dt_s / self.record_every as f64;
        if rows > MAX_RECORDED_ROWS {
            return Err(Error::invalid(
                label,
                "record_every",
                format!("{rows:.0} recorded rows ({} s at {} s steps, every {} steps)", self.duration_s, self.dt_s, self.record_every),
                format!("record at most {MAX_RECORDED_ROWS:.0} rows: raise record_every to ≥ {:.0}", (self.duration_s / self.dt_s / MAX_RECORDED_ROWS).ceil()),
            ));
        }
        let positive = |field: &str, v: f64| {
            if v.is_finite() && v > 0.0 { Ok(()) } else { Err(Error::invalid(label, field, format!("{v} is not a positive finite number"), "give a positive value in SI units")) }
        };
        // An MTC on an ergometer (human or animal) is shorter than 2 m; a quick-release mass lighter than 1000 kg.
        let bounded = |field: &str, v: f64, hi: f64, unit: &str| {
            positive(field, v)?;
            if v <= hi { Ok(()) } else { Err(Error::invalid(label, field, format!("{v:e} {unit}"), format!("give at most {hi} {unit} (SI units: metres, kilograms)"))) }
        };
        let start = |field: &str, v: f64| {
            if v.is_finite() && (0.0..=MAX_DURATION_S).contains(&v) { Ok(()) } else { Err(Error::invalid(label, field, format!("{v}"), "give a time ≥ 0 s within the run")) }
        };
        match &self.length {
            LengthProgram::Isometric { length_m } => bounded("length.length_m", *length_m, 2.0, "m")?,
            LengthProgram::Ramp { from_m, to_m, start_s, duration_s } => {
                bounded("length.from_m", *from_m, 2.0, "m")?;
                bounded("length.to_m", *to_m, 2.0, "m")?;
                positive("length.duration_s", *duration_s)?;
                if !(start_s.is_finite() && *start_s >= 0.0) {
                    return Err(Error::invalid(label, "length.start_s", format!("{start_s}"), "give a start time ≥ 0 s"));
                }
            }
            LengthProgram::Table { time_s, length_m } => {
                check_table(label, "length", time_s, length_m)?;
                if length_m.iter().any(|l| !(*l > 0.0 && *l <= 2.0)) {
                    return Err(Error::invalid(label, "length.length_m", "a length is not positive", "give MTC lengths in metres"));
                }
            }
            LengthProgram::QuickRelease { length_m, release_s, load_n, mass_kg, stop_m } => {
                bounded("length.length_m", *length_m, 2.0, "m")?;
                bounded("length.mass_kg", *mass_kg, 1000.0, "kg")?;
                start("length.release_s", *release_s)?;
                if !(load_n.abs() <= 1e5) || !(stop_m.is_finite() && (0.0..=2.0).contains(stop_m)) {
                    return Err(Error::invalid(label, "length", "load_n or stop_m is not a usable number", "give |load_n| ≤ 1e5 N and 0 ≤ stop_m ≤ 2 m"));
                }
            }
        }
        let level = |field: &str, v: f64| {
            if (0.0..=1.0).contains(&v) { Ok(()) } else { Err(Error::invalid(label, field, format!("{v} is outside [0, 1]"), "give stimulus levels between 0 and 1")) }
        };
        match &self.stimulus {
            Stimulus::Constant { level: l } => level("stimulus.level", *l)?,
            Stimulus::Step { on_s, off_s, level: l } => {
                level("stimulus.level", *l)?;
                start("stimulus.on_s", *on_s)?;
                if !(off_s > on_s) {
                    return Err(Error::invalid(label, "stimulus.off_s", format!("{off_s} is not after on_s = {on_s}"), "give off_s > on_s"));
                }
            }
            Stimulus::Ramp { rise_s, level: l, on_s, off_s } => {
                level("stimulus.level", *l)?;
                positive("stimulus.rise_s", *rise_s)?;
                start("stimulus.on_s", *on_s)?;
                if !(off_s > on_s) {
                    return Err(Error::invalid(label, "stimulus.off_s", format!("{off_s} is not after on_s = {on_s}"), "give off_s > on_s, or leave it out"));
                }
            }
            Stimulus::Table { time_s, level: l } => {
                check_table(label, "stimulus", time_s, l)?;
                for v in l {
                    level("stimulus.level", *v)?;
                }
            }
            Stimulus::PulseTrain { rate_hz, on_s, off_s, pulse_s, amplitude } => {
                bounded("stimulus.rate_hz", *rate_hz, 1e4, "Hz")?;
                start("stimulus.on_s", *on_s)?;
                positive("stimulus.pulse_s", *pulse_s)?;
                level("stimulus.amplitude", *amplitude)?;
                if !(off_s > on_s) {
                    return Err(Error::invalid(label, "stimulus.off_s", format!("{off_s} is not after on_s = {on_s}"), "give off_s > on_s"));
                }
                if *pulse_s >= 1.0 / rate_hz {
                    return Err(Error::invalid(label, "stimulus.pulse_s", format!("{pulse_s} s pulses overlap at {rate_hz} Hz"), "use pulses shorter than the period"));
                }
                if self.dt_s > pulse_s / 10.0 {
                    return Err(Error::invalid(label, "dt_s", format!("{} s does not resolve {} s pulses", self.dt_s, pulse_s), format!("use dt_s ≤ {:.1e} s (a tenth of the pulse)", pulse_s / 10.0)));
                }
            }
        }
        Ok(())
    }

    /// Stimulus level at time `t`.
    pub fn stimulus_at(&self, t: f64) -> f64 {
        match &self.stimulus {
            Stimulus::Constant { level } => *level,
            Stimulus::Step { on_s, off_s, level } => {
                if t >= *on_s && t < *off_s {
                    *level
                } else {
                    0.0
                }
            }
            Stimulus::Ramp { on_s, rise_s, off_s, level } => {
                if t < *on_s || t >= *off_s {
                    0.0
                } else {
                    level * ((t - on_s) / rise_s).min(1.0)
                }
            }
            Stimulus::Table { time_s, level } => interp(time_s, level, t),
            Stimulus::PulseTrain { rate_hz, on_s, off_s, pulse_s, amplitude } => {
                if t < *on_s || t >= off_s + pulse_s {
                    return 0.0;
                }
                let period = 1.0 / rate_hz;
                let k = ((t - on_s) / period).floor();
                let t0 = on_s + k * period;
                if t0 >= *off_s {
                    return 0.0;
                }
                let s = t - t0;
                if s < *pulse_s { amplitude * (std::f64::consts::PI * s / pulse_s).sin() } else { 0.0 }
            }
        }
    }

    /// Prescribed MTC length and lengthening speed at time `t`, or `None` once
    /// the MTC is load-controlled (after a quick release).
    pub fn length_at(&self, t: f64) -> Option<(f64, f64)> {
        match &self.length {
            LengthProgram::Isometric { length_m } => Some((*length_m, 0.0)),
            LengthProgram::Ramp { from_m, to_m, start_s, duration_s } => {
                let s = ((t - start_s) / duration_s).clamp(0.0, 1.0);
                let v = if t > *start_s && t < start_s + duration_s { (to_m - from_m) / duration_s } else { 0.0 };
                Some((from_m + s * (to_m - from_m), v))
            }
            LengthProgram::Table { time_s, length_m } => {
                let l = interp(time_s, length_m, t);
                let v = if t <= time_s[0] || t >= time_s[time_s.len() - 1] {
                    0.0
                } else {
                    let k = time_s.partition_point(|&s| s <= t) - 1;
                    (length_m[k + 1] - length_m[k]) / (time_s[k + 1] - time_s[k])
                };
                Some((l, v))
            }
            LengthProgram::QuickRelease { length_m, release_s, .. } => (t < *release_s).then_some((*length_m, 0.0)),
        }
    }
}
