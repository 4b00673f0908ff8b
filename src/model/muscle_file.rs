//! The isolated-muscle file (`brachium-muscle/1`, TOML): one MTC without a
//! path, for ergometer experiments — the shared Hill parameters, the
//! contraction model and its parameter block, activation dynamics, and where
//! every number comes from.

use std::path::Path;

use serde::{Deserialize, Serialize};

use super::params::{ActivationModel, ContractionModel, ContractionParams, EffectsConfig, FirstOrderActivation, HillParameters, Thelen2003Curves};
use crate::error::{Error, Result, read_to_string};

/// Version tag of isolated-muscle files.
pub const MUSCLE_FORMAT: &str = "brachium-muscle/1";

super::muscle_fields::muscle_file_struct! {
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
    }
    then {
        /// Physiological effects switched on.
        #[serde(default)]
        pub effects: EffectsConfig,
    }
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
        let hill = self.hill();
        let contraction_params = self.contraction_params();
        hill.validate(label, "muscle")?;
        crate::model::params::check_blocks(&contraction_params, &self.thelen2003, &None, label, "muscle")?;
        crate::model::params::check_numbers(&self.effects, label, "effects")?;
        self.activation.validate(label, "activation")?;
        Ok(IsolatedMuscle {
            name: self.name,
            contraction: self.contraction,
            hill,
            thelen2003: self.thelen2003.unwrap_or_default(),
            contraction_params,
            activation: self.activation,
            activation_model: self.activation_dynamics.unwrap_or_default(),
            effects: self.effects,
            source: self.source,
        })
    }
}
