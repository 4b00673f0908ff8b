//! Parameters of the excitation → activation models a model file can choose
//! per MTC (`[mtcs.activation_dynamics]`, tagged by `model`).

use serde::{Deserialize, Serialize};

use super::FirstOrderActivation;

/// Which active-state–calcium relation Hatze's calcium dynamics use (seed 000 Appendix A).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(tag = "relation", rename_all = "snake_case", deny_unknown_fields)]
pub enum CalciumRelation {
    /// Hatze (1977, 1981), seed 000 eq A4, length dependence ρ*(m).
    Standard {
        /// q₀ (Table A1: 0.005).
        q0: f64,
        /// ρ₂ (Table A1: 1.05).
        rho2: f64,
        /// m̂ (Table A1: 2.90).
        m_hat: f64,
        /// s (Table A1: 1.0).
        s: f64,
    },
    /// Stephenson & Williams (1982) sigmoid, seed 000 eqs A5–A7 with c₀(m) = b₁(m − b₂).
    Modified {
        /// b₁ (Table A1: −1.07e-6).
        b1: f64,
        /// b₂ (Table A1: 2.34).
        b2: f64,
        /// r = A/ln 10 (Table A1: −3.04).
        r: f64,
    },
}

impl CalciumRelation {
    /// Seed 000 Table A1, standard model.
    pub fn standard() -> Self {
        CalciumRelation::Standard { q0: 0.005, rho2: 1.05, m_hat: 2.90, s: 1.0 }
    }
    /// Seed 000 Table A1, modified model.
    pub fn modified() -> Self {
        CalciumRelation::Modified { b1: -1.07e-6, b2: 2.34, r: -3.04 }
    }
}

/// Hatze's calcium dynamics (seed 000 eqs A1–A2): b̈ + h₁ḃ + h₂b = a(t), c̈ + h₃ċ + h₄c = b(t), q = q(h₅ c, m).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct HatzeCalciumParams {
    /// h₁ (1/s).
    pub h1: f64,
    /// h₂ (1/s²).
    pub h2: f64,
    /// h₃ (1/s).
    pub h3: f64,
    /// h₄ (1/s²).
    pub h4: f64,
    /// h₅ (scale of c in q; its meaning differs between the relations).
    pub h5: f64,
    /// Active-state–calcium relation.
    pub relation: CalciumRelation,
}

impl HatzeCalciumParams {
    /// Seed 000 Table 2 (one animal, fitted on a twitch), standard model, with Table A1.
    pub fn van_zandwijk1996_standard() -> Self {
        Self { h1: 7.7e4, h2: 6.9e6, h3: 1.3e4, h4: 1.2e6, h5: 4.2e14, relation: CalciumRelation::standard() }
    }
    /// Seed 000 Table 2, modified model, with Table A1.
    pub fn van_zandwijk1996_modified() -> Self {
        Self { h1: 3.7e4, h2: 6.5e6, h3: 1.8e4, h4: 7.3e5, h5: 3.2e8, relation: CalciumRelation::modified() }
    }
}

/// Hatze's first-order γ dynamics with q(γ, l) as used with the Günther/Haeufle
/// MTC (REFERENCE §3; Kistemaker et al. 2006 form of ρ).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct HatzeGammaParams {
    /// Rate m (1/s); 11.3 (Hatze: 3.67 slow, 11.25 fast fibres).
    pub m: f64,
    /// c (mol/l), 1.37e-4.
    pub c: f64,
    /// η (l/mol), 5.27e4.
    pub eta: f64,
    /// k, 2.9.
    pub k: f64,
    /// q₀, 0.005.
    pub q0: f64,
    /// ν, 3 (Kistemaker 2006).
    pub nu: f64,
    /// β_q: the deactivation rate is β_q m while γ falls (σ < γ). Kosterina et
    /// al. 2012 Table 1 set β_q = τ₀/τ₁ (after Günther et al. 2007 eq 1); 1
    /// (the default) is Hatze's single rate.
    #[serde(default = "unit_ratio")]
    pub beta_q: f64,
}

fn unit_ratio() -> f64 {
    1.0
}

impl Default for HatzeGammaParams {
    /// The demoa Simulink standard set (`Library_mtu_simulink_actdyn_standard_parameters.m`).
    fn default() -> Self {
        Self { m: 11.3, c: 1.37e-4, eta: 5.27e4, k: 2.9, q0: 0.005, nu: 3.0, beta_q: 1.0 }
    }
}

impl HatzeGammaParams {
    /// Kosterina et al. 2012 (seed 001) Table 1: rate m = 1/τ₀ while γ rises and
    /// β_q m = 1/τ₁ while it falls (β_q = τ₀/τ₁), the other constants as the default.
    pub fn kosterina2012(tau0_s: f64, tau1_s: f64) -> Self {
        Self { m: 1.0 / tau0_s, beta_q: tau0_s / tau1_s, ..Self::default() }
    }
}

/// Buchanan et al. (2004) / seed 003 eqs 8.9–8.11: u_n = α e_{n−d} − β₁ u_{n−1} − β₂ u_{n−2},
/// β₁ = γ₁ + γ₂, β₂ = γ₁γ₂, α = 1 + β₁ + β₂ (unity gain, as CEINMS), then
/// a = (e^{A u} − 1)/(e^{A} − 1).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct BuchananParams {
    /// γ₁ (per sample at `sample_rate_hz`), in (−1, 1) for stability.
    pub gamma1: f64,
    /// γ₂ (per sample at `sample_rate_hz`), in (−1, 1).
    pub gamma2: f64,
    /// Shape factor A in [−3, 0); A → 0 is linear.
    pub shape_factor: f64,
    /// Electromechanical delay d (s).
    pub delay_s: f64,
    /// Sample rate the γ's are defined at (Hz); at another rate the filter's
    /// poles are mapped so that its time constants stay the same.
    pub sample_rate_hz: f64,
}

impl Default for BuchananParams {
    /// Seed 003's presets (after Buchanan et al. 2004): d = 40 ms, γ₁ = γ₂ = −0.5, A = −0.1.
    /// Neither names the rate the γ's apply at; brachium takes 100 Hz, where the
    /// poles at 0.5 give 14 ms time constants, within the range of activation
    /// dynamics (at the 1–2 kHz EMG rate they would be ~1 ms and invisible).
    fn default() -> Self {
        Self { gamma1: -0.5, gamma2: -0.5, shape_factor: -0.1, delay_s: 0.040, sample_rate_hz: 100.0 }
    }
}

/// Hof & van den Berg's (1981) EMG → active state conversion: follows the
/// smoothed EMG while it rises, holds each maximum for τ₂, then decays with τ₃.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct HofActiveStateParams {
    /// Plateau duration τ₂ (s); Fig 11: 30 ms.
    pub tau2: f64,
    /// Decay time constant τ₃ (s); Fig 11: 60 ms.
    pub tau3: f64,
}

impl Default for HofActiveStateParams {
    /// Seed 002 Fig 11: τ₂ 30 ms, τ₃ 60 ms.
    fn default() -> Self {
        Self { tau2: 0.030, tau3: 0.060 }
    }
}

/// The excitation → activation model of an MTC.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(tag = "model", rename_all = "snake_case", deny_unknown_fields)]
#[derive(Default)]
pub enum ActivationModel {
    /// Activation equals excitation.
    Direct,
    /// OpenSim's first-order model (the `[mtcs.activation]` constants).
    #[default]
    FirstOrder,
    /// Buchanan 2004 recursive filter and shape factor.
    Buchanan(BuchananParams),
    /// Hatze calcium dynamics driven by a neural pulse train.
    HatzeCalcium(HatzeCalciumParams),
    /// Hatze first-order γ with q(γ, l).
    HatzeGamma(HatzeGammaParams),
    /// Hof's active-state converter.
    Hof(HofActiveStateParams),
}

/// The activation settings of one MTC: the model and OpenSim's first-order constants.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ActivationSpec {
    /// Model.
    pub model: ActivationModel,
    /// First-order constants (used by `first_order`, and a_min by the contraction models).
    pub first_order: FirstOrderActivation,
}
