//! Parameters of the Günther, Schmitt & Wank (2007) / Haeufle et al. (2014)
//! MTC (J Biomech 47:1531, Appendix; `macroscopic-muscle-model`
//! `muscle_param_mus01.m`), in the dimensionless form of the papers. The
//! absolute scales F_max, l_CE,opt and l_SEE,0 are the MTC's Hill parameters.

use serde::{Deserialize, Serialize};

/// Shape parameters of the Haeufle 2014 MTC.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Haeufle2014Params {
    /// Width of the descending limb of the bell-shaped force–length curve, ΔW_des.
    pub dw_des: f64,
    /// Width of the ascending limb, ΔW_asc.
    pub dw_asc: f64,
    /// Exponent of the descending limb, ν_CE,des.
    pub nu_ce_des: f64,
    /// Exponent of the ascending limb, ν_CE,asc.
    pub nu_ce_asc: f64,
    /// Hill parameter A_rel,0.
    pub a_rel0: f64,
    /// Hill parameter B_rel,0 (1/s).
    pub b_rel0: f64,
    /// Eccentric slope ratio S_ecc.
    pub s_ecc: f64,
    /// Eccentric force asymptote F_ecc (× isometric force).
    pub f_ecc: f64,
    /// PEE slack length relative to l_CE,opt, L_PEE,0.
    pub l_pee0: f64,
    /// PEE exponent ν_PEE.
    pub nu_pee: f64,
    /// PEE force at l_CE = (1 + ΔW_des) l_CE,opt relative to F_max, F_PEE.
    pub f_pee: f64,
    /// Relative SEE stretch at the end of the nonlinear part, ΔU_SEE,nll.
    pub du_see_nll: f64,
    /// Relative additional SEE stretch of the linear part per ΔF_SEE,0, ΔU_SEE,l.
    pub du_see_l: f64,
    /// SEE force at the transition, relative to F_max, ΔF_SEE,0 / F_max.
    pub df_see0: f64,
    /// Dimensionless serial damping D_SE.
    pub d_se: f64,
    /// Minimum serial damping ratio R_SE.
    pub r_se: f64,
    /// Parallel damping of the PEE relative to F_max (s/m): d_PE = d_pe · F_max
    /// (Kosterina et al. 2012, eq 7 and Table 1: 6 · F₀; 0 in Haeufle 2014).
    #[serde(default)]
    pub d_pe: f64,
    /// Serial damping coefficient d_SE,max (N s/m) given directly instead of
    /// D_SE · F_max · A_rel,0 / (l_CE,opt · B_rel,0) (Kosterina et al. 2012 Table 1: 6 N s/m).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub d_se_max: Option<f64>,
}

impl Haeufle2014Params {
    /// Haeufle et al. (2014) ESM `muscle_param_mus01.m` (arm extensor after
    /// Kistemaker 2006): with F_max 1420 N, l_opt 0.092 m, l_SEE,0 0.172 m.
    pub fn mus01() -> Self {
        Self {
            dw_des: 0.35,
            dw_asc: 0.35,
            nu_ce_des: 1.5,
            nu_ce_asc: 3.0,
            a_rel0: 0.25,
            b_rel0: 2.25,
            s_ecc: 2.0,
            f_ecc: 1.5,
            l_pee0: 0.9,
            nu_pee: 2.5,
            f_pee: 2.0,
            du_see_nll: 0.0425,
            du_see_l: 0.017,
            df_see0: 0.4,
            d_se: 0.3,
            r_se: 0.01,
            d_pe: 0.0,
            d_se_max: None,
        }
    }

    /// The newer "standard" set of the demoa Simulink library
    /// (`Library_mtu_simulink_mtu_standard_parameters.m`).
    pub fn standard() -> Self {
        Self { dw_des: 0.45, dw_asc: 0.45, a_rel0: 0.2, b_rel0: 2.0, l_pee0: 0.95, ..Self::mus01() }
    }

    /// Kosterina et al. (2012) Table 1, mouse soleus (NMRI, adult male).
    pub fn kosterina2012_soleus() -> Self {
        Self {
            dw_des: 0.3,
            dw_asc: 0.39,
            nu_ce_des: 2.0,
            nu_ce_asc: 2.7,
            a_rel0: 0.1,
            b_rel0: 1.0,
            s_ecc: 2.0,
            f_ecc: 1.8,
            l_pee0: 0.9,
            nu_pee: 2.5,
            f_pee: 1.0,
            du_see_nll: 0.1825,
            du_see_l: 0.073,
            df_see0: 2.0,
            d_se: 0.3,
            r_se: 0.01,
            d_pe: 6.0,
            d_se_max: Some(6.0),
        }
    }
}

impl Default for Haeufle2014Params {
    /// The standard set, for MTCs that give only Hill parameters.
    fn default() -> Self {
        Self::standard()
    }
}
