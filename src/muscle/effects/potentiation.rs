//! `potentiation`: a first-order facilitation state acting as a Ca²⁺
//! sensitivity gain (brachium's form, documented on [`PotentiationParams`]).

use crate::model::PotentiationParams;

/// Facilitation state P.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct PotentiationState {
    /// P in [0, P_max].
    pub p: f64,
}

/// Potentiated activation, and P advanced over `dt`.
pub fn apply(p: &PotentiationParams, st: &mut PotentiationState, a: f64, dt: f64) -> f64 {
    let target = a * p.gain;
    let tau = if target > st.p { p.tau_on_s } else { p.tau_off_s };
    let goal = if target > st.p { target } else { 0.0 };
    st.p = goal + (st.p - goal) * (-dt / tau).exp();
    a * (1.0 + st.p) / (1.0 + st.p * a)
}

/// P after a rest of `rest_s` seconds between trials (Ṗ = −P/τ_off).
pub fn decay(p: &PotentiationParams, st: &mut PotentiationState, rest_s: f64) {
    st.p *= (-rest_s.max(0.0) / p.tau_off_s).exp();
}
