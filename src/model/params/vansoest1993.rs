//! Parameters of the van Soest & Bobbert (1993) MTC as used by van Zandwijk
//! et al. (1996, seed 000 §2.1.1, Fig 2, Table 1): parabolic CE force–length of
//! width w, Hill hyperbola (a_rel, b_rel) with an eccentric hyperbola towards
//! 1.5 F_max, quadratic SEE and PEE.

use serde::{Deserialize, Serialize};

use super::{HillParameters, Thelen2003Curves};

/// The van Soest & Bobbert 1993 parameters (SI, absolute).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct VanSoest1993Params {
    /// Width w of the parabolic force–length relation (seed 000: 0.47).
    pub width: f64,
    /// Hill constant a / F_max.
    pub a_rel: f64,
    /// Hill constant b / l_CE,opt (Hz).
    pub b_rel: f64,
    /// Eccentric force asymptote (× isometric force); seed 000: 1.5.
    #[serde(default = "fasymp")]
    pub fasymp: f64,
    /// Ratio of eccentric to concentric slope at v = 0 (van Soest & Bobbert 1993: 2).
    #[serde(default = "slopfac")]
    pub slopfac: f64,
    /// SEE spring constant k_SEE (N/m²): F = k_SEE (l_SEE − l_SEE,0)².
    pub k_see: f64,
    /// SEE slack length (m).
    pub l_see0: f64,
    /// PEE spring constant k_PEE (N/m²): F = k_PEE (l_CE − l_PEE,0)².
    pub k_pee: f64,
    /// PEE slack length (m).
    pub l_pee0: f64,
}

fn fasymp() -> f64 {
    1.5
}
fn slopfac() -> f64 {
    2.0
}

impl VanSoest1993Params {
    /// Seed 000 Table 1, animal `n` (1–3): rat gastrocnemius medialis. Returns
    /// the Hill block (F_max, l_CE,opt) and the model parameters.
    pub fn van_zandwijk1996_rat(n: usize) -> Option<(HillParameters, Self)> {
        // Columns: k_SEE (N/m²), l_SEE,0, k_PEE (N/m²), l_PEE,0, l_CE,opt (m), F_max (N), a_rel, b_rel (Hz).
        const T: [[f64; 8]; 3] = [
            [4.22e6, 2.83e-2, 2.13e5, 1.39e-2, 1.32e-2, 13.39, 0.20, 3.15],
            [3.64e6, 3.03e-2, 1.65e5, 1.32e-2, 1.23e-2, 13.81, 0.13, 2.02],
            [3.47e6, 2.65e-2, 5.11e5, 1.34e-2, 1.12e-2, 12.28, 0.21, 3.73],
        ];
        let r = T.get(n.checked_sub(1)?)?;
        let hill = HillParameters { max_isometric_force: r[5], optimal_fiber_length: r[4], tendon_slack_length: r[1], pennation_angle_at_optimal: 0.0, max_contraction_velocity: r[7] / r[6] };
        Some((hill, Self { width: 0.47, a_rel: r[6], b_rel: r[7], fasymp: 1.5, slopfac: 2.0, k_see: r[0], l_see0: r[1], k_pee: r[2], l_pee0: r[3] }))
    }

    /// Parameters for an MTC that has only Hill and Thelen parameters. Mapping:
    /// a_rel = A_f (both are Hill's a/F₀), b_rel = A_f · v_max; parabola width
    /// with the same half-maximum width as Thelen's Gaussian (w = √(2 γ ln 2));
    /// SEE at 4 % strain at F_max (van Soest & Bobbert 1993); PEE slack at
    /// l_opt reaching F_max at Thelen's passive strain e₀.
    pub fn from_hill(hill: &HillParameters, thelen: &Thelen2003Curves) -> Self {
        let lts = hill.tendon_slack_length;
        let lopt = hill.optimal_fiber_length;
        let fmax = hill.max_isometric_force;
        Self {
            width: (2.0 * thelen.kshape_active * std::f64::consts::LN_2).sqrt(),
            a_rel: thelen.af,
            b_rel: thelen.af * hill.max_contraction_velocity,
            fasymp: 1.5,
            slopfac: 2.0,
            k_see: fmax / (0.04 * lts).powi(2),
            l_see0: lts,
            k_pee: fmax / (thelen.fmax_muscle_strain * lopt).powi(2),
            l_pee0: lopt,
        }
    }
}
