//! Plain-data parameter blocks of an MTC as they appear in the model file.
//!
//! The model description owns these types so that later stages (muscle,
//! fitting) can read them without the model depending on them. All values are
//! SI: metres, newtons, seconds, radians.

use serde::{Deserialize, Serialize};

use crate::error::{Error, Result};

pub mod activation;
pub mod contraction_model;
pub mod degroote2016;
pub mod effects;
pub mod haeufle2014;
pub mod hof1981;
pub mod lloyd2003;
pub mod measurement;
pub mod siebert2008;
pub mod vansoest1993;

pub use activation::{ActivationModel, ActivationSpec, BuchananParams, CalciumRelation, HatzeCalciumParams, HatzeGammaParams, HofActiveStateParams};
pub use contraction_model::ContractionModel;
pub use degroote2016::DeGroote2016Params;
pub use effects::{
    ActivationDynamicsParams, DelayParams, EffectsConfig, EmgFloorForm, EmgFloorParams, FatigueParams, HistoryParams, LengthDependenceForm, LengthDependentActivationParams, PotentiationParams,
};
pub use haeufle2014::Haeufle2014Params;
pub use hof1981::Hof1981Params;
pub use lloyd2003::{CurveTable, Lloyd2003Params};
pub use measurement::MeasurementParams;
pub use siebert2008::{Arrangement, PassiveModel, Siebert2008Params};
pub use vansoest1993::VanSoest1993Params;

/// The parameters every Hill-type MTC model shares (OpenSim `Muscle` names).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct HillParameters {
    /// Maximum isometric force F_max (N).
    pub max_isometric_force: f64,
    /// Optimal fibre length l_opt (m).
    pub optimal_fiber_length: f64,
    /// Tendon slack length l_ts (m).
    pub tendon_slack_length: f64,
    /// Pennation angle at optimal fibre length φ₀ (rad).
    pub pennation_angle_at_optimal: f64,
    /// Maximum contraction velocity v_max (optimal fibre lengths per second).
    pub max_contraction_velocity: f64,
}

impl HillParameters {
    /// Check that every value is usable; `prefix` names the block in errors (e.g. `mtcs[BRA]`).
    pub fn validate(&self, file: &str, prefix: &str) -> Result<()> {
        for (name, v) in [
            ("max_isometric_force", self.max_isometric_force),
            ("optimal_fiber_length", self.optimal_fiber_length),
            ("tendon_slack_length", self.tendon_slack_length),
            ("max_contraction_velocity", self.max_contraction_velocity),
        ] {
            if !(v.is_finite() && v > 0.0) {
                return Err(Error::invalid(file, format!("{prefix}.{name}"), format!("{v} is not a positive finite number"), "give a positive value in SI units"));
            }
        }
        if !(0.0..std::f64::consts::FRAC_PI_2).contains(&self.pennation_angle_at_optimal) {
            return Err(Error::invalid(
                file,
                format!("{prefix}.pennation_angle_at_optimal"),
                format!("{} rad is outside [0, π/2)", self.pennation_angle_at_optimal),
                "give the pennation angle in radians",
            ));
        }
        Ok(())
    }
}

/// Thelen (2003) curve parameters, OpenSim `Thelen2003Muscle` property names
/// (Thelen 2003, J Biomech Eng 125:70, eqs 1–7).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Thelen2003Curves {
    /// Tendon strain at F_max (OpenSim default 0.04; arm26 uses 0.033).
    pub fmax_tendon_strain: f64,
    /// Passive fibre strain at F_max, e₀ (0.6).
    pub fmax_muscle_strain: f64,
    /// Shape factor γ of the Gaussian active force–length curve.
    pub kshape_active: f64,
    /// Exponential shape factor k_PE of the passive force–length curve.
    pub kshape_passive: f64,
    /// Force–velocity shape factor A_f.
    pub af: f64,
    /// Maximum normalised lengthening force F_len.
    pub flen: f64,
}

impl Default for Thelen2003Curves {
    /// OpenSim 4 constructor defaults (`Thelen2003Muscle.cpp`).
    fn default() -> Self {
        Self { fmax_tendon_strain: 0.04, fmax_muscle_strain: 0.6, kshape_active: 0.45, kshape_passive: 5.0, af: 0.25, flen: 1.4 }
    }
}

/// Millard (2012) equilibrium-muscle parameters kept from an OpenSim import
/// (`Millard2012EquilibriumMuscle`). The Bézier curves themselves use
/// OpenSim's defaults unless the file overrides them.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Millard2012Params {
    /// Fibre damping β (normalised), OpenSim default 0.1.
    pub fiber_damping: f64,
    /// Minimum activation (default 0.01).
    pub minimum_activation: f64,
    /// Tendon strain at one normalised force, ε₀ (default 0.049).
    pub tendon_strain_at_one_norm_force: f64,
    /// Passive fibre strain at one normalised force (default 0.7).
    pub fiber_strain_at_one_norm_force: f64,
}

impl Default for Millard2012Params {
    fn default() -> Self {
        Self { fiber_damping: 0.1, minimum_activation: 0.01, tendon_strain_at_one_norm_force: 0.049, fiber_strain_at_one_norm_force: 0.7 }
    }
}

/// First-order excitation→activation dynamics as in OpenSim's
/// `Thelen2003Muscle` / `MuscleFirstOrderActivationDynamicModel`
/// (Thelen 2003, eqs 1–2; Zajac 1989).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct FirstOrderActivation {
    /// Activation time constant τ_a (s).
    pub tau_act: f64,
    /// Deactivation time constant τ_d (s).
    pub tau_deact: f64,
    /// Minimum activation a_min.
    pub a_min: f64,
}

impl FirstOrderActivation {
    /// Check the time constants and minimum activation; `field` names the block in errors.
    pub fn validate(&self, file: &str, field: &str) -> Result<()> {
        if !(self.tau_act > 0.0 && self.tau_deact > 0.0 && (0.0..1.0).contains(&self.a_min)) {
            return Err(Error::invalid(file, field, "time constants must be positive and a_min in [0, 1)", "e.g. tau_act = 0.01, tau_deact = 0.04, a_min = 0.01"));
        }
        Ok(())
    }
}

impl Default for FirstOrderActivation {
    /// arm26's values: 10 ms / 40 ms, a_min 0.01.
    fn default() -> Self {
        Self { tau_act: 0.010, tau_deact: 0.040, a_min: 0.01 }
    }
}

/// The model-specific parameter blocks an MTC may carry. A contraction model
/// whose block is absent derives its parameters from the Hill and Thelen
/// parameters (each model's `from_hill` documents how).
#[derive(Debug, Clone, PartialEq, Default)]
pub struct ContractionParams {
    /// `degroote2016`.
    pub degroote2016: Option<DeGroote2016Params>,
    /// `lloyd2003*`.
    pub lloyd2003: Option<Lloyd2003Params>,
    /// `haeufle2014`.
    pub haeufle2014: Option<Haeufle2014Params>,
    /// `vansoest1993`.
    pub vansoest1993: Option<VanSoest1993Params>,
    /// `hof1981` (required: a joint-level model has no Hill-parameter mapping).
    pub hof1981: Option<Hof1981Params>,
    /// `siebert2008*`.
    pub siebert2008: Option<Siebert2008Params>,
}
