//! The isolated-muscle file (`brachium-muscle/1`, TOML): one MTC without a
//! path, for ergometer experiments — the shared Hill parameters, the
//! contraction model and its parameter block, activation dynamics, and where
//! every number comes from.

use std::path::Path;

use serde::{Deserialize, Serialize};

use super::params::{
    ActivationModel, ContractionModel, ContractionParams, DeGroote2016Params, EffectsConfig, FirstOrderActivation, Haeufle2014Params, HillParameters, Hof1981Params, Lloyd2003Params,
    Siebert2008Params, Thelen2003Curves, VanSoest1993Params,
};
use crate::error::{Error, Result, read_to_string};

/// Version tag of isolated-muscle files.
pub const MUSCLE_FORMAT: &str = "brachium-muscle/1";

/// An isolated MTC as written in a muscle file.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct MuscleFile {
    /// Always [`MUSCLE_FORMAT`].
    pub format: String,
    /// Name.
    pub name: String,
    /// Where the parameters come from (paper, table, equation).
    #[serde(default)]
    pub source: Vec<String>,
    /// Contraction model (see [`ContractionModel`]).
    pub contraction: ContractionModel,
    /// Maximum isometric force F_max (N).
    pub max_isometric_force: f64,
    /// Optimal fibre (CE) length (m).
    pub optimal_fiber_length: f64,
    /// Tendon (SEE) slack length (m).
    pub tendon_slack_length: f64,
    /// Pennation angle at optimal fibre length (rad).
    #[serde(default)]
    pub pennation_angle_at_optimal: f64,
    /// Maximum contraction velocity (l_opt/s).
    pub max_contraction_velocity: f64,
    /// Thelen 2003 curves.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub thelen2003: Option<Thelen2003Curves>,
    /// DeGroote–Fregly 2016 block.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub degroote2016: Option<DeGroote2016Params>,
    /// Lloyd & Besier 2003 / CEINMS block.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub lloyd2003: Option<Lloyd2003Params>,
    /// Haeufle 2014 block.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub haeufle2014: Option<Haeufle2014Params>,
    /// van Soest & Bobbert 1993 block.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub vansoest1993: Option<VanSoest1993Params>,
    /// Hof & van den Berg 1981 block.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub hof1981: Option<Hof1981Params>,
    /// Siebert 2008 block.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub siebert2008: Option<Siebert2008Params>,
    /// Excitation → activation dynamics used when the ergometer is driven by excitation.
    #[serde(default)]
    pub activation: FirstOrderActivation,
    /// Excitation → activation model, when not the first-order one.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub activation_dynamics: Option<ActivationModel>,
    /// Physiological effects switched on.
    #[serde(default)]
    pub effects: EffectsConfig,
}

/// A checked isolated MTC.
#[derive(Debug, Clone, PartialEq)]
pub struct IsolatedMuscle {
    /// Name.
    pub name: String,
    /// Contraction model name.
    pub contraction: ContractionModel,
    /// Hill parameters.
    pub hill: HillParameters,
    /// Thelen curves (OpenSim defaults when absent).
    pub thelen2003: Thelen2003Curves,
    /// Model parameter blocks.
    pub contraction_params: ContractionParams,
    /// First-order activation constants.
    pub activation: FirstOrderActivation,
    /// Excitation → activation model.
    pub activation_model: ActivationModel,
    /// Effects switched on.
    pub effects: EffectsConfig,
    /// Provenance lines.
    pub source: Vec<String>,
}

impl MuscleFile {
    /// Read and check a muscle file.
    pub fn load(path: &Path) -> Result<IsolatedMuscle> {
        let label = path.display().to_string();
        let text = read_to_string(path)?;
        let file: MuscleFile = toml::from_str(&text).map_err(|e| Error::parse(&label, e))?;
        file.check(&label)
    }

    /// Check the values and build the isolated MTC (`label` names the file in errors).
    pub fn check(self, label: &str) -> Result<IsolatedMuscle> {
        if self.format != MUSCLE_FORMAT {
            return Err(Error::invalid(label, "format", format!("unknown format `{}`", self.format), format!("set `format = \"{MUSCLE_FORMAT}\"`")));
        }
        let hill = HillParameters {
            max_isometric_force: self.max_isometric_force,
            optimal_fiber_length: self.optimal_fiber_length,
            tendon_slack_length: self.tendon_slack_length,
            pennation_angle_at_optimal: self.pennation_angle_at_optimal,
            max_contraction_velocity: self.max_contraction_velocity,
        };
        hill.validate(label, "muscle")?;
        self.activation.validate(label, "activation")?;
        Ok(IsolatedMuscle {
            name: self.name,
            contraction: self.contraction,
            hill,
            thelen2003: self.thelen2003.unwrap_or_default(),
            contraction_params: ContractionParams {
                degroote2016: self.degroote2016,
                lloyd2003: self.lloyd2003,
                haeufle2014: self.haeufle2014,
                vansoest1993: self.vansoest1993,
                hof1981: self.hof1981,
                siebert2008: self.siebert2008,
            },
            activation: self.activation,
            activation_model: self.activation_dynamics.unwrap_or_default(),
            effects: self.effects,
            source: self.source,
        })
    }
}
