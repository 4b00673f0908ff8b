//! `length_dependent_activation`: Hatze's length-dependent active state
//! q(a, l̃) applied to any contraction model, normalised to 1 at full activation
//! and optimal length (see [`LengthDependentActivationParams`]).

use crate::model::LengthDependentActivationParams;
use crate::muscle::activation::hatze::rho;

/// Activation at relative CE length `lcen`.
pub fn apply(p: &LengthDependentActivationParams, a: f64, lcen: f64) -> f64 {
    let q = |a: f64, l: f64| {
        let x = (rho(p.c_eta, p.k, l) * a.max(0.0)).powf(p.nu);
        (p.q0 + x) / (1.0 + x)
    };
    (q(a, lcen) / q(1.0, 1.0)).clamp(0.0, 1.0)
}
