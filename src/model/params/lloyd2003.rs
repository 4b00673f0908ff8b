//! Parameters of the Lloyd & Besier (2003) MTC as CEINMS implements it
//! (seed 003 §8.2.3; CEINMS `MTU.cpp`, `ElasticTendon*.cpp`): tabulated curves
//! interpolated by cubic splines, activation-dependent optimal fibre length,
//! fibre damping and a strength coefficient.

use serde::{Deserialize, Serialize};

/// A curve given by knots, interpolated by a Forsythe–Malcolm–Moler cubic spline.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct CurveTable {
    /// Abscissae, strictly increasing.
    pub x: Vec<f64>,
    /// Ordinates.
    pub y: Vec<f64>,
}

/// The Lloyd & Besier 2003 / CEINMS MTC parameters beyond the shared Hill set.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Lloyd2003Params {
    /// Activation-dependent shift of the optimal fibre length,
    /// l_opt(a) = l_opt (γ (1 − a) + 1) (Lloyd & Besier 2003; Huijing 1995). CEINMS default 0.15.
    pub percentage_change: f64,
    /// Normalised fibre damping (CEINMS default 0.1).
    pub damping: f64,
    /// Strength coefficient scaling F_max (CEINMS `strengthCoefficient`, default 1).
    pub strength_coefficient: f64,
    /// Active force–length f_A(l̃): Gordon et al. (1966) as tabulated in CEINMS.
    pub active_force_length: CurveTable,
    /// Passive force–length f_P(l̃).
    pub passive_force_length: CurveTable,
    /// Force–velocity f_V(ṽ), ṽ = v / (v_max l_opt), lengthening positive.
    pub force_velocity: CurveTable,
    /// Tendon force–strain f_T(ε): slack, quadratic toe, linear region.
    pub tendon_force_strain: CurveTable,
}

impl Default for Lloyd2003Params {
    /// CEINMS defaults: `mtuDefault` of `TestData/unix/uncalibratedSubject.xml`
    /// (CEINMS/CEINMS, commit be0ca4d) and the tendon table of `ElasticTendon_BiSec.cpp`.
    fn default() -> Self {
        let t = |x: &[f64], y: &[f64]| CurveTable { x: x.to_vec(), y: y.to_vec() };
        Self {
            percentage_change: 0.15,
            damping: 0.1,
            strength_coefficient: 1.0,
            active_force_length: t(
                &[-5.0, 0.0, 0.401, 0.402, 0.4035, 0.52725, 0.62875, 0.71875, 0.86125, 1.045, 1.2175, 1.43875, 1.61875, 1.62, 1.621, 2.2, 5.0],
                &[0.0, 0.0, 0.0, 0.0, 0.0, 0.226667, 0.636667, 0.856667, 0.95, 0.993333, 0.77, 0.246667, 0.0, 0.0, 0.0, 0.0, 0.0],
            ),
            passive_force_length: t(&[-5.0, 0.998, 0.999, 1.0, 1.1, 1.2, 1.3, 1.4, 1.5, 1.6, 1.601, 1.602, 5.0], &[0.0, 0.0, 0.0, 0.0, 0.035, 0.12, 0.26, 0.55, 1.17, 2.0, 2.0, 2.0, 2.0]),
            force_velocity: t(&[-10.0, -1.0, -0.6, -0.3, -0.1, 0.0, 0.1, 0.3, 0.6, 0.8, 10.0], &[0.0, 0.0, 0.08, 0.2, 0.55, 1.0, 1.4, 1.6, 1.7, 1.75, 1.75]),
            tendon_force_strain: t(
                &[-10.0, -0.002, -0.001, 0.0, 0.00131, 0.00281, 0.00431, 0.00581, 0.00731, 0.00881, 0.0103, 0.0118, 0.0123, 9.2, 9.201, 9.202, 20.0],
                &[0.0, 0.0, 0.0, 0.0, 0.0108, 0.0257, 0.0435, 0.0652, 0.0915, 0.123, 0.161, 0.208, 0.227, 345.0, 345.0, 345.0, 345.0],
            ),
        }
    }
}
