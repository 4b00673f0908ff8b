//! `activation_dynamics`: first-order activation after the neural filter,
//! Thelen 2003 eqs 1–2 (see [`ActivationDynamicsParams`]), integrated exactly
//! over a step for the time constant at the step's start.

use crate::model::ActivationDynamicsParams;

/// Advance the stage's output `state` towards the input `u` over `dt` and
/// return it; a NaN state (a trial's start) takes the input's steady state.
pub fn advance(p: &ActivationDynamicsParams, state: &mut f64, u: f64, dt: f64) -> f64 {
    if !state.is_finite() || dt <= 0.0 {
        *state = u;
        return u;
    }
    let a = *state;
    // Thelen 2003 eq 2: τ = τ_act (0.5 + 1.5 a) rising, τ_deact/(0.5 + 1.5 a) falling.
    let tau = if u > a { p.tau_act_s * (0.5 + 1.5 * a) } else { p.tau_deact_s / (0.5 + 1.5 * a) };
    let tau = tau.max(1e-6);
    *state = u + (a - u) * (-dt / tau).exp();
    *state
}
