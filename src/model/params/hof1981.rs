//! Parameters of the Hof & van den Berg (1981) muscle model (J Biomech
//! 14:747, seed 002): a joint-level Hill model in torque–angle units.

use serde::{Deserialize, Serialize};

/// Hof & van den Berg 1981 contraction parameters. Angles follow the paper:
/// the joint angle φ grows as the muscle shortens (plantar flexion).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Hof1981Params {
    /// Active state at full activation (N m): the paper's active state M₀ is
    /// the gain-scaled EMG, so brachium's activation a ∈ [0, 1] maps to a·M₀.
    pub max_active_state: f64,
    /// CC angle φ₁ above which the CC produces no torque (eq 3; Fig 7: 159°).
    pub phi1: f64,
    /// Width φ₁ − φ₂ of the falling part of the torque–angle relation (Fig 7: 31°).
    pub phi1_minus_phi2: f64,
    /// Hill velocity constant b (rad/s; Fig 11: 2.25).
    pub b: f64,
    /// Hill constant n = a / M₀ (Fig 11: 0.75; Fig 8 used 0.25).
    pub n: f64,
    /// Eccentric cap: M_c ≤ (1 + c) M₀ f(φ_c) (eq 6; Fig 11: 0.2).
    pub c: f64,
    /// SEC logarithmic elasticity β (rad⁻¹, eqs 7–8; Fig 11: 10).
    pub beta: f64,
    /// SEC linear elasticity K (N m/rad, eqs 7–8; Fig 11: 1000).
    pub k: f64,
    /// SEC constant M_m keeping the compliance finite at zero torque (N m; 1 N m).
    pub m_m: f64,
    /// PEC proportionality factor M_p0 (N m, eq 9); 0 switches the PEC off.
    #[serde(default)]
    pub pec_m0: f64,
    /// PEC exponential constant φ_p (rad, eq 9).
    #[serde(default = "one")]
    pub pec_phi0: f64,
    /// Moment arm r (m) that turns the MTC's length and force into the
    /// model's angle and torque: φ = φ_ref − (L − L_ref)/r, F = M/r.
    #[serde(default = "one")]
    pub moment_arm: f64,
    /// MTC length L_ref (m) at the joint angle `reference_angle`.
    #[serde(default)]
    pub reference_length: f64,
    /// Joint angle φ_ref (rad) at `reference_length`.
    #[serde(default)]
    pub reference_angle: f64,
}

fn one() -> f64 {
    1.0
}

impl Hof1981Params {
    /// The paper's Fig 11 settings (b 2.25 rad/s, n 0.75, c 0.2, β 10 rad⁻¹,
    /// K 1000 N m/rad, M_m 1 N m) with the Fig 7 torque–angle relation
    /// (φ₁ 159°, φ₁ − φ₂ 31°). Fig 11 gives no active-state gain and no PEC:
    /// the gain is the argument, the PEC is off. With `moment_arm` 1 m and the
    /// reference at φ = 0, an MTC length of x m is a joint angle of −x rad.
    pub fn fig11(max_active_state: f64) -> Self {
        Self {
            max_active_state,
            phi1: 159f64.to_radians(),
            phi1_minus_phi2: 31f64.to_radians(),
            b: 2.25,
            n: 0.75,
            c: 0.2,
            beta: 10.0,
            k: 1000.0,
            m_m: 1.0,
            pec_m0: 0.0,
            pec_phi0: 1.0,
            moment_arm: 1.0,
            reference_length: 0.0,
            reference_angle: 0.0,
        }
    }
}
