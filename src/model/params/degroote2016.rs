//! Parameters of the De Groote et al. (2016) MTC (Ann Biomed Eng 44:2922),
//! with OpenSim's `DeGrooteFregly2016Muscle` property names and defaults.

use serde::{Deserialize, Serialize};

/// The DeGroote–Fregly 2016 parameters beyond the shared Hill set.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct DeGroote2016Params {
    /// Tendon strain at one normalised force, ε₀ (OpenSim default 0.049 → k_T = 36.57).
    #[serde(default = "tendon_strain")]
    pub tendon_strain_at_one_norm_force: f64,
    /// Passive fibre strain at one normalised force, e₀ (default 0.6).
    #[serde(default = "passive_strain")]
    pub passive_fiber_strain_at_one_norm_force: f64,
    /// Normalised fibre damping β (OpenSim default 0; > 0 recommended).
    #[serde(default)]
    pub fiber_damping: f64,
    /// Width scale of the active force–length curve (default 1).
    #[serde(default = "one")]
    pub active_force_width_scale: f64,
    /// Normalised fibre length l̃₀ the passive curve is measured from: eq S3's
    /// 1, the curve shifted by l̃₀ − 1 (default 1, the paper's curve;
    /// discovery's structural candidate frees it per group, as Thelen's).
    #[serde(default = "one")]
    pub passive_onset: f64,
}

fn tendon_strain() -> f64 {
    0.049
}
fn passive_strain() -> f64 {
    0.6
}
fn one() -> f64 {
    1.0
}

impl Default for DeGroote2016Params {
    /// OpenSim 4 defaults (`DeGrooteFregly2016Muscle.h`).
    fn default() -> Self {
        Self { tendon_strain_at_one_norm_force: 0.049, passive_fiber_strain_at_one_norm_force: 0.6, fiber_damping: 0.0, active_force_width_scale: 1.0, passive_onset: 1.0 }
    }
}
