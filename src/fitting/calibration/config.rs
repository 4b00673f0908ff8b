//! The calibration file (`brachium-calibration/1`, TOML): which trials
//! calibrate and which validate, which parameters are free (per MTC, per
//! group or shared), their bounds (absolute or relative to the model's
//! value), the objective's options and the optimisers' settings. Every field
//! has a default, so an empty file (format line only) calibrates seed 003's
//! parameter set.

use std::path::Path;

use serde::{Deserialize, Serialize};

use super::Parameter;

use crate::error::{Error, Result, read_to_string};
use crate::model::{BuchananParams, Model};

/// Version tag of calibration files.
pub const CALIBRATION_FORMAT: &str = "brachium-calibration/1";

/// One free parameter.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ParameterSpec {
    /// Which parameter (its name in the file, e.g. `strength`).
    pub name: Parameter,
    /// MTCs it applies to: `all`, a group (`flexors`, `extensors`, …) or an MTC
    /// name; ignored by the shared activation parameters.
    #[serde(default = "all")]
    pub group: String,
    /// Bounds [lo, hi].
    #[serde(deserialize_with = "crate::model::file::exact::array")]
    pub range: [f64; 2],
    /// Bounds (and the value) are multiples of the model's value.
    #[serde(default)]
    pub relative: bool,
    /// Start value (default: the model's value, 1 for relative parameters).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub start: Option<f64>,
    /// Held at `start` (or the model's value) and not fitted: the parameter
    /// keeps its row in the results, without a standard error.
    #[serde(default, skip_serializing_if = "std::ops::Not::not")]
    pub fixed: bool,
}

fn all() -> String {
    "all".into()
}

/// Simulated annealing settings (Corana et al. 1987, as CEINMS).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct AnnealingSettings {
    /// Initial temperature, relative to the objective at the start.
    #[serde(default = "t0")]
    pub t0: f64,
    /// Temperature reduction factor r_T.
    #[serde(default = "rt")]
    pub rt: f64,
    /// Cycles N_S between step adjustments.
    #[serde(default = "ns")]
    pub ns: usize,
    /// Step adjustments N_T per temperature.
    #[serde(default = "nt")]
    pub nt: usize,
    /// Stop after N_ε temperatures whose best changed by less than ε.
    #[serde(default = "n_eps")]
    pub n_eps: usize,
    /// ε (relative to the objective).
    #[serde(default = "eps")]
    pub eps: f64,
    /// Hard limit of objective evaluations.
    #[serde(default = "max_evals")]
    pub max_evals: usize,
}

fn t0() -> f64 {
    0.05
}
fn rt() -> f64 {
    0.5
}
fn ns() -> usize {
    5
}
fn nt() -> usize {
    2
}
fn n_eps() -> usize {
    3
}
fn eps() -> f64 {
    1e-3
}
fn max_evals() -> usize {
    800
}

impl Default for AnnealingSettings {
    fn default() -> Self {
        Self { t0: t0(), rt: rt(), ns: ns(), nt: nt(), n_eps: n_eps(), eps: eps(), max_evals: max_evals() }
    }
}

/// Local refinement settings (projected Levenberg–Marquardt).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct RefineSettings {
    /// Run the refinement.
    #[serde(default = "yes")]
    pub enabled: bool,
    /// Maximum objective evaluations of the refinement.
    #[serde(default = "refine_evals")]
    pub max_evals: usize,
    /// Stop when the objective's actual and predicted relative reductions
    /// fall below this (default MINPACK's √ε).
    #[serde(default = "refine_tolerance")]
    pub tolerance: f64,
}

fn yes() -> bool {
    true
}
fn refine_evals() -> usize {
    900
}
fn refine_tolerance() -> f64 {
    super::refine::MINPACK_TOLERANCE
}

impl Default for RefineSettings {
    fn default() -> Self {
        Self { enabled: true, max_evals: refine_evals(), tolerance: refine_tolerance() }
    }
}

/// A calibration file.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct CalibrationConfig {
    /// Always [`CALIBRATION_FORMAT`].
    pub format: String,
    /// Trials to calibrate on (names, `*` wildcards); default: the isometric and 60 °/s ones.
    #[serde(default = "calibrate_default")]
    pub calibrate: Vec<String>,
    /// Trials held out for validation; default: the faster isokinetic ones.
    #[serde(default = "validate_default")]
    pub validate: Vec<String>,
    /// Divide each trial's squared errors by its measured torque variance and sample count (CEINMS).
    #[serde(default = "yes")]
    pub normalise_by_variance: bool,
    /// Add CEINMS's penalty 100 (l/l_opt)² where |l/l_opt − 1| > 0.5. Off by
    /// default: in arm26 some fibres pass 1.5 l_opt at the ends of the elbow's
    /// range with any parameters, and the penalty then pulls the fit away from
    /// the data (measured on the synthetic recovery session).
    #[serde(default)]
    pub fiber_length_penalty: bool,
    /// Step of the kinematic replay (s).
    #[serde(default = "replay_dt")]
    pub replay_dt_s: f64,
    /// Seed of the annealing's random numbers.
    #[serde(default = "seed")]
    pub seed: u64,
    /// Starting Buchanan activation (shared by all MTCs).
    #[serde(default)]
    pub buchanan: BuchananParams,
    /// Annealing.
    #[serde(default)]
    pub annealing: AnnealingSettings,
    /// Refinement.
    #[serde(default)]
    pub refine: RefineSettings,
    /// Free parameters; default: [`CalibrationConfig::default_parameters`].
    #[serde(default = "CalibrationConfig::default_parameters")]
    pub parameters: Vec<ParameterSpec>,
}

fn calibrate_default() -> Vec<String> {
    vec!["isometric*".into(), "isokinetic_060*".into()]
}
fn validate_default() -> Vec<String> {
    vec!["isokinetic_120*".into(), "isokinetic_180*".into()]
}
fn replay_dt() -> f64 {
    0.002
}
fn seed() -> u64 {
    1
}

impl CalibrationConfig {
    /// Seed 003's / CEINMS's set: strength ×[0.5, 2.5] and tendon slack length
    /// ×[0.85, 1.15] per group (flexors, extensors), d in [0, 0.1] s, γ₁, γ₂ in
    /// [−0.95, −0.05], A in [−2.999, −0.001].
    pub fn default_parameters() -> Vec<ParameterSpec> {
        use Parameter as P;
        let p = |name: Parameter, group: &str, range: [f64; 2], relative: bool| ParameterSpec { name, group: group.into(), range, relative, start: None, fixed: false };
        vec![
            p(P::Strength, "flexors", [0.5, 2.5], true),
            p(P::Strength, "extensors", [0.5, 2.5], true),
            p(P::TendonSlackLength, "flexors", [0.85, 1.15], true),
            p(P::TendonSlackLength, "extensors", [0.85, 1.15], true),
            p(P::Delay, "all", [0.0, 0.1], false),
            p(P::Gamma1, "all", [-0.95, -0.05], false),
            p(P::Gamma2, "all", [-0.95, -0.05], false),
            p(P::ShapeFactor, "all", [-2.999, -0.001], false),
        ]
    }

    /// The defaults (the file `format = "brachium-calibration/1"` alone).
    pub fn default_config() -> Self {
        toml::from_str(&format!("format = \"{CALIBRATION_FORMAT}\"")).expect("defaults parse")
    }

    /// Read and check a calibration file against `model`.
    pub fn load(path: &Path, model: &Model) -> Result<Self> {
        let label = path.display().to_string();
        let c: CalibrationConfig = toml::from_str(&read_to_string(path)?).map_err(|e| Error::parse(&label, e))?;
        c.check(&label, model)?;
        Ok(c)
    }

    /// Check the values (`label` names the file in errors).
    pub fn check(&self, label: &str, model: &Model) -> Result<()> {
        if self.format != CALIBRATION_FORMAT {
            return Err(Error::invalid(label, "format", format!("unknown format `{}`", self.format), format!("set format = \"{CALIBRATION_FORMAT}\"")));
        }
        if !(self.replay_dt_s >= 1e-5 && self.replay_dt_s <= 0.01) {
            return Err(Error::invalid(label, "replay_dt_s", format!("{:e} s", self.replay_dt_s), "use a step in [1e-5, 0.01] s"));
        }
        if self.annealing.max_evals == 0 {
            return Err(Error::invalid(label, "annealing.max_evals", "0 evaluations calibrate nothing", "give at least 1 (1 evaluates the start only; the default searches)"));
        }
        if !(self.refine.tolerance > 0.0 && self.refine.tolerance < 1.0) {
            return Err(Error::invalid(label, "refine.tolerance", format!("{}", self.refine.tolerance), "give a relative tolerance in (0, 1), e.g. 1.5e-8 (the default)"));
        }
        if self.refine.enabled && self.refine.max_evals == 0 {
            return Err(Error::invalid(label, "refine.max_evals", "0 evaluations with refine.enabled = true", "give at least 1, or set refine.enabled = false"));
        }
        if self.parameters.is_empty() {
            return Err(Error::invalid(label, "parameters", "no free parameter", "free at least one parameter, or omit `parameters` for the defaults"));
        }
        for (i, p) in self.parameters.iter().enumerate() {
            let field = format!("parameters[{i}] ({})", p.name);
            if !(p.range[0].is_finite() && p.range[1].is_finite() && p.range[0] < p.range[1]) {
                return Err(Error::invalid(label, format!("{field}.range"), format!("{:?}", p.range), "give [lo, hi] with lo < hi"));
            }
            if p.relative && !(p.range[0] >= 1e-3 && p.range[1] <= 1e3) {
                return Err(Error::invalid(label, format!("{field}.range"), format!("{:?}: a relative range scales the model's value, within [0.001, 1000]", p.range), "e.g. [0.85, 1.15]"));
            }
            if p.name == Parameter::MaxContractionVelocity && !p.relative && p.range[0] <= 0.0 {
                return Err(Error::invalid(label, format!("{field}.range"), format!("{:?}: V_max (l_opt/s) must stay positive", p.range), "e.g. [5.0, 20.0], or relative = true with [0.5, 2.0]"));
            }
            if p.name.is_gamma() {
                if p.range[0] <= -1.0 || p.range[1] >= 1.0 {
                    return Err(Error::invalid(
                        label,
                        format!("{field}.range"),
                        format!("{:?} allows unstable activation filters (|γ| ≥ 1)", p.range),
                        "keep γ within (−1, 1); CEINMS uses [−0.95, −0.05]",
                    ));
                }
                if p.range[1] >= 0.0 && (self.replay_dt_s * self.buchanan.sample_rate_hz - 1.0).abs() > 1e-9 {
                    return Err(Error::invalid(label, format!("{field}.range"), "γ ≥ 0 has no equivalent at the replay step", "keep γ in (−1, 0) or set replay_dt_s = 1/buchanan.sample_rate_hz"));
                }
            }
            if p.name == Parameter::EmgFloor && (p.relative || p.range[0] < 0.0 || p.range[1] >= crate::model::EmgFloorParams::MAX_LEVEL) {
                return Err(Error::invalid(
                    label,
                    format!("{field}.range"),
                    format!("{:?}{}", p.range, if p.relative { " (relative)" } else { "" }),
                    "give the EMG floor as an absolute fraction of the MVC amplitude within [0, 0.5), e.g. [0, 0.1], relative = false",
                ));
            }
            if p.name == Parameter::VmaxActivationDependence {
                // ρ of Thelen eq 6 must stay within 0–1 for every MTC the parameter reaches.
                let members = model.members(&p.group);
                let highest =
                    model.mtcs.iter().zip(&members).filter(|(_, m)| **m).map(|(m, _)| if p.relative { p.range[1] * m.thelen2003.vmax_activation_dependence } else { p.range[1] }).fold(0.0, f64::max);
                if (!p.relative && p.range[0] < 0.0) || highest > 1.0 {
                    return Err(Error::invalid(
                        label,
                        format!("{field}.range"),
                        format!("{:?}{} reaches ρ = {highest:.3}", p.range, if p.relative { " (relative)" } else { "" }),
                        "keep ρ within 0–1 (relative to Thelen's 0.75: at most [0.001, 1.33])",
                    ));
                }
            }
            if let Some(s) = p.start
                && !(s >= p.range[0] && s <= p.range[1])
            {
                return Err(Error::invalid(label, format!("{field}.start"), format!("{s} is outside {:?}", p.range), "start inside the range"));
            }
            if !p.name.is_shared() && model.members(&p.group).iter().all(|m| !*m) {
                return Err(Error::invalid(label, format!("{field}.group"), format!("no MTC in `{}`", p.group), "use all, a group of the model (flexors, extensors, …) or an MTC name"));
            }
        }
        if self.parameters.iter().all(|p| p.fixed) {
            return Err(Error::invalid(label, "parameters", "every parameter is fixed: nothing would be fitted", "set fixed = false on at least one parameter"));
        }
        Ok(())
    }
}
