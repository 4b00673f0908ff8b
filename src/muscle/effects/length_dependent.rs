//! `length_dependent_activation`: the length dependence of Hatze's active
//! state applied to any contraction model as a multiplier,
//! a_eff = a · q(a, l̃)/q(a, 1): the identity at optimal length, raising low
//! activations at long fibres and lowering them at short ones, with little
//! effect at full activation (see [`LengthDependentActivationParams`]).

use crate::model::LengthDependentActivationParams;
use crate::muscle::activation::hatze::rho;

/// Activation at relative CE length `lcen`.
pub fn apply(p: &LengthDependentActivationParams, a: f64, lcen: f64) -> f64 {
    let q = |a: f64, l: f64| {
        let x = (rho(p.c_eta, p.k, l) * a.max(0.0)).powf(p.nu);
        (p.q0 + x) / (1.0 + x)
    };
    if a <= 0.0 {
        return 0.0;
    }
    (a * q(a, lcen) / q(a, 1.0)).clamp(0.0, 1.0)
}
