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
pub mod mujoco;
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
pub use mujoco::MujocoMuscleParams;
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
        // Far outside any human muscle: a unit or typing mistake (the largest
        // muscles reach a few kN, fibres 0.5 m, tendons under 0.5 m; Ward et al. 2009).
        for (name, v, hi, fix) in [
            ("max_isometric_force", self.max_isometric_force, 1e5, "give F_max in newtons (human muscles: 10 N – 10 kN)"),
            ("optimal_fiber_length", self.optimal_fiber_length, 1.0, "give l_opt in metres (human fibres: 0.01–0.5 m)"),
            ("tendon_slack_length", self.tendon_slack_length, 2.0, "give the tendon slack length in metres"),
            ("max_contraction_velocity", self.max_contraction_velocity, 100.0, "give v_max in optimal fibre lengths per second (typically 10)"),
        ] {
            if v > hi {
                return Err(Error::invalid(file, format!("{prefix}.{name}"), format!("{v:e} is far outside physiology (at most {hi})"), fix));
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

/// Refuse a parameter block holding a non-finite number or one beyond
/// ±1e12 (no shape parameter, stiffness in N/m² included, comes near it: a
/// typing mistake or an overflow), naming the field.
pub fn check_numbers<T: Serialize>(block: &T, file: &str, prefix: &str) -> Result<()> {
    fn walk(v: &toml::Value, path: &str) -> Option<(String, f64)> {
        match v {
            toml::Value::Float(f) if !(f.is_finite() && f.abs() <= 1e12) => Some((path.to_string(), *f)),
            toml::Value::Integer(i) if i.unsigned_abs() > 1_000_000_000_000 => Some((path.to_string(), *i as f64)),
            toml::Value::Table(t) => t.iter().find_map(|(k, x)| walk(x, &format!("{path}.{k}"))),
            toml::Value::Array(a) => a.iter().enumerate().find_map(|(i, x)| walk(x, &format!("{path}[{i}]"))),
            _ => None,
        }
    }
    let v = toml::Value::try_from(block).map_err(|e| Error::invalid(file, prefix, e.to_string(), "check the block's values"))?;
    match walk(&v, prefix) {
        Some((field, x)) => Err(Error::invalid(file, field, format!("{x:e} is not a usable value"), "give a finite number of ordinary size (a typing or unit mistake?)")),
        None => Ok(()),
    }
}

/// Check an MTC's model-specific parameter blocks: every number finite and
/// of ordinary size ([`check_numbers`]), and the shape parameters that must be
/// positive (Thelen 2003's strains and shape factors, F_len > 1; every
/// Haeufle 2014 width, exponent, Hill and SEE/PEE parameter) positive.
pub fn check_blocks(p: &ContractionParams, thelen: &Option<Thelen2003Curves>, millard: &Option<Millard2012Params>, file: &str, prefix: &str) -> Result<()> {
    let positive = |block: &str, fields: &[(&str, f64)]| -> Result<()> {
        match fields.iter().find(|(_, v)| !(*v > 0.0)) {
            Some((n, v)) => Err(Error::invalid(file, format!("{prefix}.{block}.{n}"), format!("{v} is not positive"), "give a positive value (see the source paper's table)")),
            None => Ok(()),
        }
    };
    if let Some(t) = thelen {
        check_numbers(t, file, &format!("{prefix}.thelen2003"))?;
        positive(
            "thelen2003",
            &[
                ("fmax_tendon_strain", t.fmax_tendon_strain),
                ("fmax_muscle_strain", t.fmax_muscle_strain),
                ("kshape_active", t.kshape_active),
                ("kshape_passive", t.kshape_passive),
                ("af", t.af),
                ("flen", t.flen - 1.0),
                ("eccentric_slope_ratio", t.eccentric_slope_ratio),
                ("passive_onset", t.passive_onset),
            ],
        )?;
        let rho = t.vmax_activation_dependence;
        if !(0.0..=1.0).contains(&rho) {
            return Err(Error::invalid(
                file,
                format!("{prefix}.thelen2003.vmax_activation_dependence"),
                format!("{rho} is outside 0–1"),
                "give ρ within 0–1 (Thelen 2003 eq 6's 0.75; above 1 the maximum velocity turns negative at low activation)",
            ));
        }
    }
    if let Some(m) = millard {
        check_numbers(m, file, &format!("{prefix}.millard2012"))?;
    }
    if let Some(h) = &p.haeufle2014 {
        check_numbers(h, file, &format!("{prefix}.haeufle2014"))?;
        positive(
            "haeufle2014",
            &[
                ("dw_des", h.dw_des),
                ("dw_asc", h.dw_asc),
                ("nu_ce_des", h.nu_ce_des),
                ("nu_ce_asc", h.nu_ce_asc),
                ("a_rel0", h.a_rel0),
                ("b_rel0", h.b_rel0),
                ("s_ecc", h.s_ecc),
                ("f_ecc", h.f_ecc),
                ("l_pee0", h.l_pee0),
                ("nu_pee", h.nu_pee),
                ("f_pee", h.f_pee),
                ("du_see_nll", h.du_see_nll),
                ("du_see_l", h.du_see_l),
                ("df_see0", h.df_see0),
                ("r_se", h.r_se),
            ],
        )?;
        if !(h.d_se >= 0.0 && h.d_pe >= 0.0) {
            return Err(Error::invalid(file, format!("{prefix}.haeufle2014.d_se"), "damping must not be negative", "give d_se, d_pe ≥ 0"));
        }
    }
    if let Some(m) = &p.mujoco {
        check_numbers(m, file, &format!("{prefix}.mujoco"))?;
        positive("mujoco", &[("fpmax", m.fpmax), ("vmax", m.vmax.unwrap_or(1.0))])?;
        if !(m.lmin < 1.0 && 1.0 < m.lmax) {
            return Err(Error::invalid(
                file,
                format!("{prefix}.mujoco.lmin"),
                format!("lmin {} and lmax {} do not bracket 1", m.lmin, m.lmax),
                "give lmin < 1 < lmax (MuJoCo's 0.5 and 1.6): the curve peaks at L = 1",
            ));
        }
        if !(m.fvmax > 1.0) {
            return Err(Error::invalid(file, format!("{prefix}.mujoco.fvmax"), format!("{} is not above 1", m.fvmax), "give fvmax > 1 (MuJoCo's 1.2): the lengthening force plateau"));
        }
    }
    if let Some(b) = &p.degroote2016 {
        check_numbers(b, file, &format!("{prefix}.degroote2016"))?;
        if !(b.passive_onset > 0.2 && b.passive_onset < 2.0) {
            return Err(Error::invalid(
                file,
                format!("{prefix}.degroote2016.passive_onset"),
                format!("{} is outside (0.2, 2)", b.passive_onset),
                "give the normalised fibre length the passive curve starts from (De Groote 2016 eq S3's 1) above the curve's 0.2 minimum",
            ));
        }
    }
    if let Some(b) = &p.lloyd2003 {
        check_numbers(b, file, &format!("{prefix}.lloyd2003"))?;
    }
    if let Some(b) = &p.vansoest1993 {
        check_numbers(b, file, &format!("{prefix}.vansoest1993"))?;
    }
    if let Some(b) = &p.hof1981 {
        check_numbers(b, file, &format!("{prefix}.hof1981"))?;
    }
    if let Some(b) = &p.siebert2008 {
        check_numbers(b, file, &format!("{prefix}.siebert2008"))?;
    }
    Ok(())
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
    /// Ratio κ of the force–velocity slopes at isometric, lengthening to
    /// shortening: Thelen 2003 eq 7's factor 2 in b = (2 + 2/A_f)(…) = κ(1 + 1/A_f)(…)
    /// (Katz 1939, J Physiol 96:45, measured the lengthening slope steeper than
    /// the shortening one). Thelen's 2 unless the file (or a calibration) sets it;
    /// OpenSim has no such property.
    #[serde(default = "thelen_eccentric_slope_ratio", skip_serializing_if = "is_thelen_eccentric_slope_ratio")]
    pub eccentric_slope_ratio: f64,
    /// How much the maximum shortening velocity falls with activation, ρ in
    /// Thelen 2003 eq 6's (1 − ρ) + ρ a = 0.25 + 0.75 a (ρ = 0: the same
    /// V_max at every activation, as in De Groote 2016). Thelen's 0.75 unless set.
    #[serde(default = "thelen_vmax_activation_dependence", skip_serializing_if = "is_thelen_vmax_activation_dependence")]
    pub vmax_activation_dependence: f64,
    /// Normalised fibre length l̃₀ at which the passive fibre force sets in:
    /// Thelen 2003 eq 2's 1 (the passive element slack at the optimal fibre
    /// length); Haeufle et al. 2014 eq A.4 put it at L_PEE,0 = 0.9 (passive
    /// force below the optimum). Thelen's 1 unless the file (or a calibration)
    /// sets it; OpenSim has no such property.
    #[serde(default = "thelen_passive_onset", skip_serializing_if = "is_thelen_passive_onset")]
    pub passive_onset: f64,
}

/// Thelen 2003 eq 2's passive onset l̃₀ = 1.
pub const THELEN_PASSIVE_ONSET: f64 = 1.0;

fn thelen_passive_onset() -> f64 {
    THELEN_PASSIVE_ONSET
}

fn is_thelen_passive_onset(l: &f64) -> bool {
    *l == THELEN_PASSIVE_ONSET
}

/// Thelen 2003 eq 6's ρ = 0.75.
pub const THELEN_VMAX_ACTIVATION_DEPENDENCE: f64 = 0.75;

fn thelen_vmax_activation_dependence() -> f64 {
    THELEN_VMAX_ACTIVATION_DEPENDENCE
}

fn is_thelen_vmax_activation_dependence(r: &f64) -> bool {
    *r == THELEN_VMAX_ACTIVATION_DEPENDENCE
}

/// Thelen 2003 eq 7's κ = 2.
pub const THELEN_ECCENTRIC_SLOPE_RATIO: f64 = 2.0;

fn thelen_eccentric_slope_ratio() -> f64 {
    THELEN_ECCENTRIC_SLOPE_RATIO
}

fn is_thelen_eccentric_slope_ratio(k: &f64) -> bool {
    *k == THELEN_ECCENTRIC_SLOPE_RATIO
}

impl Default for Thelen2003Curves {
    /// OpenSim 4 constructor defaults (`Thelen2003Muscle.cpp`).
    fn default() -> Self {
        Self {
            fmax_tendon_strain: 0.04,
            fmax_muscle_strain: 0.6,
            kshape_active: 0.45,
            kshape_passive: 5.0,
            af: 0.25,
            flen: 1.4,
            eccentric_slope_ratio: THELEN_ECCENTRIC_SLOPE_RATIO,
            vmax_activation_dependence: THELEN_VMAX_ACTIVATION_DEPENDENCE,
            passive_onset: THELEN_PASSIVE_ONSET,
        }
    }
}

impl Thelen2003Curves {
    /// The curves of OpenSim's arm26 model (`arm26.osim`, every muscle):
    /// ε₀ᵀ 0.033, k_PE 4, γ 0.5, A_f 0.3, F_len 1.8, Thelen's κ and ρ.
    pub fn arm26() -> Self {
        Self { fmax_tendon_strain: 0.033, kshape_active: 0.5, kshape_passive: 4.0, af: 0.3, flen: 1.8, ..Self::default() }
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
    /// `mujoco`.
    pub mujoco: Option<MujocoMuscleParams>,
}
