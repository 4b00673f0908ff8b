//! The Herzog & Leonard (1997) cat-soleus experiment (J Biomech 30:865,
//! Fig 1A, digitized by mjhmilla/DigitizedMusculotendonData, MIT): full
//! activation, 4 mm shortening (c01–c05) or stretch (c06–c10) at five speeds
//! from 1.52 s, all ending at the same length, held to 4.2 s; c11 is the
//! isometric reference at the final length. Reads the digitized files and
//! builds the matching ergometer protocols.

use std::path::Path;

use super::ergometer::{ERGOMETER_FORMAT, ErgometerProtocol, LengthProgram, Stimulus, StimulusMeaning};
use crate::error::{Error, Result, read_to_string};

/// Direction of the length change.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Direction {
    /// 4 mm shortening to the final length.
    Shortening,
    /// 4 mm stretch to the final length.
    Stretch,
}

/// One digitized trial.
#[derive(Debug, Clone, PartialEq)]
pub struct HlTrial {
    /// Series name (c01…c10).
    pub name: String,
    /// Direction.
    pub direction: Direction,
    /// Length change start (s).
    pub ramp_start_s: f64,
    /// Length change duration (s).
    pub ramp_duration_s: f64,
    /// Start length relative to the final length (m): +4 mm or −4 mm.
    pub start_offset_m: f64,
    /// Force samples (s, N).
    pub force: Vec<(f64, f64)>,
}

impl HlTrial {
    /// The last digitized force sample (s, N): the "steady state" after the length change.
    pub fn steady(&self) -> (f64, f64) {
        *self.force.last().expect("non-empty")
    }

    /// Passive force before activation (N): the first sample.
    pub fn passive_before(&self) -> f64 {
        self.force[0].1
    }

    /// Force at the start of the length change (N), interpolated.
    pub fn force_at(&self, t: f64) -> f64 {
        let f = &self.force;
        if t <= f[0].0 {
            return f[0].1;
        }
        for w in f.windows(2) {
            if t <= w[1].0 {
                let s = (t - w[0].0) / (w[1].0 - w[0].0);
                return w[0].1 + s * (w[1].1 - w[0].1);
            }
        }
        f[f.len() - 1].1
    }
}

/// The whole figure.
#[derive(Debug, Clone, PartialEq)]
pub struct HlData {
    /// c01–c10.
    pub trials: Vec<HlTrial>,
    /// Isometric reference force at the final length (c11), N.
    pub reference_force_n: f64,
}

/// One named block of (x, y) rows of the data file.
type Block = (String, Vec<(f64, f64)>);

fn blocks(text: &str, label: &str) -> Result<Vec<Block>> {
    let mut out: Vec<Block> = Vec::new();
    for (i, line) in text.lines().enumerate() {
        let line = line.trim();
        if line.is_empty() {
            continue;
        }
        if let Some(name) = line.strip_prefix("x,") {
            out.push((name.trim().to_string(), Vec::new()));
            continue;
        }
        let mut it = line.split(',').map(|v| v.trim().parse::<f64>());
        let (Some(Ok(a)), Some(Ok(b))) = (it.next(), it.next()) else {
            return Err(Error::invalid(label, format!("line {}", i + 1), format!("`{line}` is not two numbers"), "keep the digitized `x,<series>` blocks unchanged"));
        };
        match out.last_mut() {
            Some((_, v)) => v.push((a, b)),
            None => return Err(Error::invalid(label, format!("line {}", i + 1), "data before the first `x,<series>` header", "start each block with its header")),
        }
    }
    Ok(out)
}

/// Read `fig_HerzogLeonard1997Fig1A_forces.csv` and `…_length.csv` from `dir`.
pub fn load(dir: &Path) -> Result<HlData> {
    let fpath = dir.join("fig_HerzogLeonard1997Fig1A_forces.csv");
    let lpath = dir.join("fig_HerzogLeonard1997Fig1A_length.csv");
    let forces = blocks(&read_to_string(&fpath)?, &fpath.display().to_string())?;
    let lengths = blocks(&read_to_string(&lpath)?, &lpath.display().to_string())?;
    let mut trials = Vec::new();
    let mut reference = None;
    for (name, f) in forces {
        if name == "c11" {
            reference = f.first().map(|p| p.1);
            continue;
        }
        let l = lengths
            .iter()
            .find(|(n, _)| *n == name)
            .map(|(_, v)| v)
            .ok_or_else(|| Error::invalid(lpath.display().to_string(), &name, "no length block for this series", "keep both digitized files together"))?;
        if l.len() < 3 || f.len() < 5 {
            return Err(Error::invalid(fpath.display().to_string(), &name, "too few points", "use the complete digitized series"));
        }
        let offset_mm = l[1].1;
        trials.push(HlTrial {
            direction: if offset_mm > 0.0 { Direction::Shortening } else { Direction::Stretch },
            name,
            ramp_start_s: l[1].0,
            ramp_duration_s: l[2].0 - l[1].0,
            start_offset_m: offset_mm.round() * 1e-3,
            force: f,
        });
    }
    let reference_force_n = reference.ok_or_else(|| Error::invalid(fpath.display().to_string(), "c11", "the isometric reference is missing", "keep series c11"))?;
    Ok(HlData { trials, reference_force_n })
}

/// Activation onset of the recordings (s): the force leaves its passive level at ≈ 0.33 s.
pub const STIMULATION_ON_S: f64 = 0.33;

/// An ergometer protocol reproducing `trial` on an MTC whose final length is `final_length_m`.
pub fn protocol(trial: &HlTrial, final_length_m: f64, dt_s: f64) -> ErgometerProtocol {
    let (t_end, _) = trial.steady();
    ErgometerProtocol {
        format: ERGOMETER_FORMAT.into(),
        name: format!("Herzog & Leonard 1997 {}", trial.name),
        duration_s: t_end,
        dt_s,
        record_every: 1,
        stimulus_is: StimulusMeaning::Activation,
        length: LengthProgram::Ramp { from_m: final_length_m + trial.start_offset_m, to_m: final_length_m, start_s: trial.ramp_start_s, duration_s: trial.ramp_duration_s },
        stimulus: Stimulus::Step { on_s: STIMULATION_ON_S, off_s: f64::INFINITY, level: 1.0 },
    }
}
