//! Parameters of MuJoCo's muscle actuator (MuJoCo 3.x, `<muscle>`;
//! `engine_util_misc.c`, `mju_muscleGain` / `mju_muscleBias`), in MuJoCo's
//! normalised form. The absolute scales are the MTC's Hill parameters: the
//! force F₀ is F_max, the length unit L₀ is l_opt and the rigid tendon is
//! l_ts long (what MuJoCo derives from `lengthrange` and `range`).

use serde::{Deserialize, Serialize};

/// Shape parameters of MuJoCo's muscle (`prm[4..9]` of `mju_muscleGain`).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct MujocoMuscleParams {
    /// Lower end of the active force–length curve, `lmin` (× L₀; MuJoCo 0.5).
    pub lmin: f64,
    /// Upper end of the active force–length curve, `lmax` (× L₀; MuJoCo 1.6).
    pub lmax: f64,
    /// Shortening speed at which the force vanishes, `vmax` (L₀ per second).
    /// Absent: the MTC's `max_contraction_velocity` (MuJoCo's own default,
    /// 1.5 L₀/s, is a sixth of the 10 l_opt/s the Hill models here use).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub vmax: Option<f64>,
    /// Passive force scale `fpmax` (× F₀; MuJoCo 1.3): the passive curve is a
    /// half-quadratic from L = 1 to b = (1 + lmax)/2, where it reaches fpmax/2,
    /// and linear beyond with slope fpmax/(b − 1).
    pub fpmax: f64,
    /// Force plateau when lengthening, `fvmax` (× F₀; MuJoCo 1.2).
    pub fvmax: f64,
}

impl Default for MujocoMuscleParams {
    /// MuJoCo's defaults (`mjs_defaultActuator`: lmin 0.5, lmax 1.6, fpmax
    /// 1.3, fvmax 1.2), `vmax` from the MTC.
    fn default() -> Self {
        Self { lmin: 0.5, lmax: 1.6, vmax: None, fpmax: 1.3, fvmax: 1.2 }
    }
}
