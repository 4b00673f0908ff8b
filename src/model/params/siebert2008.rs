//! Parameters of the Siebert et al. (2008) Hill models [CE+PE] and [CE+SE] as
//! written in seed 004 (eqs 3–9): Hill force–velocity with an eccentric branch,
//! piecewise-linear force–length, exponential–linear SE (Winters et al.) and
//! exponential PE (Brown et al. 1996).
//!
//! Siebert 2008's cat-soleus table (seed 004 Table 1) is not in the seeds nor
//! in any stored source, so no cat-soleus file is shipped; MTCs use
//! [`Siebert2008Params::from_hill`], which builds every element from the MTC's
//! own Hill and Thelen parameters.

use serde::{Deserialize, Serialize};

use super::{HillParameters, Thelen2003Curves};

/// How the passive elements are modelled (seed 004 §2.1).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum PassiveModel {
    /// The nonlinear SE (eq 7) and PE (eq 8).
    Nonlinear,
    /// Linear springs with the slope of eqs 7–8 at the start length (eq 9).
    Linearised,
}

/// Element arrangement (seed 004 Fig 1).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Arrangement {
    /// PE parallel to the CE, SE in series with both.
    CePe,
    /// SE in series with the CE, PE parallel to the whole MTC.
    CeSe,
}

/// Siebert et al. 2008 parameters (SI, lengths in m, forces in N).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Siebert2008Params {
    /// Element arrangement.
    pub arrangement: Arrangement,
    /// Passive elements nonlinear or linearised at the start length.
    pub passive: PassiveModel,
    /// Maximum CE shortening speed |v_CE,max| (m/s).
    pub v_max: f64,
    /// Hill curvature `curv` (a/F_max) of eq 3.
    pub curv: f64,
    /// Eccentric force limit p (× F_max; seed 004: 1.8).
    pub p: f64,
    /// Ratio n of eccentric to concentric slope at v = 0 that sets k_ec (eq 5).
    pub n_ecc: f64,
    /// End of the descending limb, l₁ (m, relative to l_opt).
    pub l1: f64,
    /// End of the plateau, l₂ (m, relative to l_opt).
    pub l2: f64,
    /// Slope change of the ascending limb, l₃ (m, relative to l_opt; negative).
    pub l3: f64,
    /// Start of the ascending limb, l₄ (m, relative to l_opt; negative).
    pub l4: f64,
    /// Normalised force f_c at l₃.
    pub fc: f64,
    /// SE force F₁ at the end of the exponential part (N).
    pub f1: f64,
    /// SE elongation Δl_SE1 at the end of the exponential part (m).
    pub dl_se1: f64,
    /// SE shape factor k_sh.
    pub k_sh: f64,
    /// SE slack length (m).
    pub l_se0: f64,
    /// PE factor k₁ (N).
    pub k1: f64,
    /// PE exponent k₂ (1/m).
    pub k2: f64,
    /// PE slack length (m): along the CE for [CE+PE], along the whole MTC for [CE+SE].
    pub l_pe0: f64,
}

impl Siebert2008Params {
    /// Elements from an MTC's Hill and Thelen parameters. Mapping: v_max =
    /// v_max·l_opt, curv = 1/A_f (seed 004 eq 3, F_v = (v_max − v)/(v_max + curv·v),
    /// is Hill's hyperbola with curv = F₀/a; Thelen's A_f is a/F₀), p = F_len; n = 2 (van Soest & Bobbert 1993's
    /// eccentric slope factor); linear force–length limbs through the Gaussian's
    /// half-maximum points (no plateau, f_c = 0.5 on a straight ascending limb);
    /// SE = Thelen's tendon, which is exactly Winters' exponential–linear form
    /// (F₁ = 0.33 F_max, Δl_SE1 = ε_toe l_ts, k_sh = 3); PE = Thelen's passive
    /// curve (k₁ = F_max/(e^{k_PE} − 1), k₂ = k_PE/(e₀ l_opt), slack at l_opt).
    pub fn from_hill(hill: &HillParameters, thelen: &Thelen2003Curves, arrangement: Arrangement, passive: PassiveModel) -> Self {
        let lopt = hill.optimal_fiber_length;
        let fmax = hill.max_isometric_force;
        let xh = (thelen.kshape_active * std::f64::consts::LN_2).sqrt() * lopt;
        let e0 = thelen.fmax_tendon_strain;
        let t1 = 3f64.exp();
        let e_toe = 99.0 * e0 * t1 / (166.0 * t1 - 67.0);
        Self {
            arrangement,
            passive,
            v_max: hill.max_contraction_velocity * lopt,
            curv: 1.0 / thelen.af,
            p: thelen.flen,
            n_ecc: 2.0,
            l1: 2.0 * xh,
            l2: 0.0,
            l3: -xh,
            l4: -2.0 * xh,
            fc: 0.5,
            f1: 0.33 * fmax,
            dl_se1: e_toe * hill.tendon_slack_length,
            k_sh: 3.0,
            l_se0: hill.tendon_slack_length,
            k1: fmax / (thelen.kshape_passive.exp() - 1.0),
            k2: thelen.kshape_passive / (thelen.fmax_muscle_strain * lopt),
            // The PE of [CE+SE] spans the whole MTC: taut once the fibre passes l_opt at a slack tendon.
            l_pe0: match arrangement {
                Arrangement::CePe => lopt,
                Arrangement::CeSe => lopt + hill.tendon_slack_length,
            },
        }
    }
}
