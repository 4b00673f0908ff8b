//! The calibratable parameters, by the names calibration files use.

use serde::{Deserialize, Serialize};

/// A parameter calibration can free.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Serialize, Deserialize)]
pub enum Parameter {
    /// F_max (per group; usually relative).
    #[serde(rename = "strength")]
    Strength,
    /// Tendon slack length l_ts.
    #[serde(rename = "tendon_slack_length")]
    TendonSlackLength,
    /// Optimal fibre length l_opt.
    #[serde(rename = "optimal_fiber_length")]
    OptimalFiberLength,
    /// Width of the active force–length curve, Thelen 2003's γ in
    /// f_L = exp(−(l̃ − 1)²/γ) (`kshape_active`; per group; usually
    /// relative): narrower or wider curves than 0.45 (other muscle models', a subject's).
    #[serde(rename = "active_force_length_width")]
    ActiveWidth,
    /// Tendon strain at F_max, Thelen 2003's ε₀ᵀ (`fmax_tendon_strain`;
    /// per group; usually relative): a stiffer or more compliant tendon.
    #[serde(rename = "tendon_strain")]
    TendonStrain,
    /// Force–velocity shape, Thelen 2003's A_f (`af`; per group; usually
    /// relative): a flatter or more curved concentric force–velocity curve.
    #[serde(rename = "force_velocity_shape")]
    ForceVelocityShape,
    /// Ratio κ of the lengthening to the shortening force–velocity slope at
    /// isometric (Thelen 2003 eq 7's 2, `eccentric_slope_ratio`; per group;
    /// usually relative): the eccentric branch steeper or flatter than Thelen's.
    #[serde(rename = "force_velocity_eccentric_slope")]
    EccentricSlope,
    /// How much V_max falls with activation, ρ in Thelen 2003 eq 6's
    /// (1 − ρ) + ρ a (`vmax_activation_dependence`, 0.75; per group; usually
    /// relative, 0 = the same V_max at every activation).
    #[serde(rename = "force_velocity_activation_dependence")]
    VmaxActivationDependence,
    /// Maximum contraction velocity V_max (`max_contraction_velocity`, 10
    /// l_opt/s in arm26; per group; usually relative): the force–velocity
    /// curve stretched or compressed along the velocity axis.
    #[serde(rename = "max_contraction_velocity")]
    MaxContractionVelocity,
    /// Passive fibre strain at F_max, Thelen 2003 eq 2's ε₀ᴹ
    /// (`fmax_muscle_strain`, 0.6; per group; usually relative): a passive
    /// force–length curve rising earlier or later than Thelen's.
    #[serde(rename = "passive_strain")]
    PassiveStrain,
    /// Normalised fibre length at which the passive fibre force sets in
    /// (`passive_onset`, Thelen 2003 eq 2's 1; Haeufle et al. 2014 eq A.4's
    /// 0.9; per group; usually relative): the whole passive curve shifted.
    #[serde(rename = "passive_onset")]
    PassiveOnset,
    /// Buchanan's electromechanical delay d (s).
    #[serde(rename = "delay")]
    Delay,
    /// Buchanan's first filter coefficient γ₁.
    #[serde(rename = "gamma1")]
    Gamma1,
    /// Buchanan's second filter coefficient γ₂.
    #[serde(rename = "gamma2")]
    Gamma2,
    /// One double pole γ = γ₁ = γ₂ (the critically damped filter).
    #[serde(rename = "gamma")]
    Gamma,
    /// Buchanan's nonlinearity A.
    #[serde(rename = "shape_factor")]
    ShapeFactor,
    /// History: force depression after shortening, k.
    #[serde(rename = "history.k_shortening")]
    HistoryShortening,
    /// History: force enhancement after stretch, k.
    #[serde(rename = "history.k_stretch")]
    HistoryStretch,
    /// Within-trial fatigue rate F.
    #[serde(rename = "fatigue.f")]
    Fatigue,
    /// Within-trial potentiation gain.
    #[serde(rename = "potentiation.gain")]
    Potentiation,
    /// First-order activation dynamics' activation time constant (s).
    #[serde(rename = "activation_dynamics.tau_act")]
    TauAct,
    /// First-order activation dynamics' deactivation time constant (s).
    #[serde(rename = "activation_dynamics.tau_deact")]
    TauDeact,
    /// Length-dependent activation λ (Lloyd & Besier 2003).
    #[serde(rename = "length_dependent_activation.lambda")]
    LengthDependence,
    /// Fatigue carried across the session's trials, rate F.
    #[serde(rename = "session_fatigue.f")]
    SessionFatigue,
    /// Potentiation carried across the session's trials, gain.
    #[serde(rename = "session_potentiation.gain")]
    SessionPotentiation,
    /// Dynamometer angle offset (deg).
    #[serde(rename = "angle_offset_deg")]
    AngleOffset,
    /// Dynamometer torque offset (N m).
    #[serde(rename = "torque_offset")]
    TorqueOffset,
    /// Dynamometer torque drift (N m/s).
    #[serde(rename = "torque_drift")]
    TorqueDrift,
    /// Fraction of the limb's weight torque the gravity correction missed.
    #[serde(rename = "gravity_correction_error")]
    GravityCorrectionError,
    /// The EMG's noise floor n (fraction of the MVC amplitude), removed from the excitation.
    #[serde(rename = "emg_floor.level")]
    EmgFloor,
}

impl Parameter {
    /// Every parameter, in a fixed order.
    pub const ALL: [Parameter; 30] = [
        Parameter::Strength,
        Parameter::TendonSlackLength,
        Parameter::OptimalFiberLength,
        Parameter::ActiveWidth,
        Parameter::TendonStrain,
        Parameter::ForceVelocityShape,
        Parameter::EccentricSlope,
        Parameter::VmaxActivationDependence,
        Parameter::MaxContractionVelocity,
        Parameter::PassiveStrain,
        Parameter::PassiveOnset,
        Parameter::Delay,
        Parameter::Gamma1,
        Parameter::Gamma2,
        Parameter::Gamma,
        Parameter::ShapeFactor,
        Parameter::HistoryShortening,
        Parameter::HistoryStretch,
        Parameter::Fatigue,
        Parameter::Potentiation,
        Parameter::TauAct,
        Parameter::TauDeact,
        Parameter::LengthDependence,
        Parameter::SessionFatigue,
        Parameter::SessionPotentiation,
        Parameter::AngleOffset,
        Parameter::TorqueOffset,
        Parameter::TorqueDrift,
        Parameter::GravityCorrectionError,
        Parameter::EmgFloor,
    ];

    /// The name calibration files and reports use.
    pub fn name(self) -> &'static str {
        use Parameter as P;
        match self {
            P::Strength => "strength",
            P::TendonSlackLength => "tendon_slack_length",
            P::OptimalFiberLength => "optimal_fiber_length",
            P::ActiveWidth => "active_force_length_width",
            P::TendonStrain => "tendon_strain",
            P::ForceVelocityShape => "force_velocity_shape",
            P::EccentricSlope => "force_velocity_eccentric_slope",
            P::VmaxActivationDependence => "force_velocity_activation_dependence",
            P::MaxContractionVelocity => "max_contraction_velocity",
            P::PassiveStrain => "passive_strain",
            P::PassiveOnset => "passive_onset",
            P::Delay => "delay",
            P::Gamma1 => "gamma1",
            P::Gamma2 => "gamma2",
            P::Gamma => "gamma",
            P::ShapeFactor => "shape_factor",
            P::HistoryShortening => "history.k_shortening",
            P::HistoryStretch => "history.k_stretch",
            P::Fatigue => "fatigue.f",
            P::Potentiation => "potentiation.gain",
            P::TauAct => "activation_dynamics.tau_act",
            P::TauDeact => "activation_dynamics.tau_deact",
            P::LengthDependence => "length_dependent_activation.lambda",
            P::SessionFatigue => "session_fatigue.f",
            P::SessionPotentiation => "session_potentiation.gain",
            P::AngleOffset => "angle_offset_deg",
            P::TorqueOffset => "torque_offset",
            P::TorqueDrift => "torque_drift",
            P::GravityCorrectionError => "gravity_correction_error",
            P::EmgFloor => "emg_floor.level",
        }
    }

    /// Shared by every MTC (the spec's `group` is ignored): Buchanan's
    /// activation and the dynamometer-side errors.
    pub fn is_shared(self) -> bool {
        use Parameter as P;
        matches!(self, P::Delay | P::Gamma1 | P::Gamma2 | P::Gamma | P::ShapeFactor | P::AngleOffset | P::TorqueOffset | P::TorqueDrift | P::GravityCorrectionError)
    }

    /// One of Buchanan's filter coefficients.
    pub fn is_gamma(self) -> bool {
        matches!(self, Parameter::Gamma1 | Parameter::Gamma2 | Parameter::Gamma)
    }

    /// The start of an effect's parameter when the model has none: the
    /// effect off (0), or the time constants of seed 001's first-order dynamics.
    pub fn effect_start(self) -> Option<f64> {
        use Parameter as P;
        match self {
            P::TauAct => Some(0.015),
            P::TauDeact => Some(0.050),
            P::HistoryShortening | P::HistoryStretch | P::Fatigue | P::Potentiation | P::LengthDependence | P::SessionFatigue | P::SessionPotentiation | P::EmgFloor => Some(0.0),
            _ => None,
        }
    }
}

impl std::fmt::Display for Parameter {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(self.name())
    }
}
