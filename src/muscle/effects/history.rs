//! `history`: work-based force depression and enhancement (Kosterina et al.
//! 2012, seed 001: F_mod = K_hist · W), in brachium's form documented on
//! [`HistoryParams`]: separate shortening and stretch work, optional
//! forgetting time constant, scaled by the activation.

use crate::model::HistoryParams;

/// Work memory.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct HistoryState {
    /// Work of shortening since onset W⁺ (J, ≥ 0).
    pub w_shortening: f64,
    /// Work of stretch since onset W⁻ (J, ≤ 0).
    pub w_stretch: f64,
}

/// Activation above the activation model's resting floor below which the
/// muscle counts as at rest and the memory restarts.
pub const REST_ACTIVATION: f64 = 0.01;

/// Advance the work memory over `dt` with MTC power `power` (W, positive when
/// shortening under load) at activation `a`; `rest` is the activation below
/// which the muscle is at rest (its activation model's floor + [`REST_ACTIVATION`]:
/// OpenSim's first-order model never falls below a_min = 0.01, so a fixed 1 %
/// would never restart the memory).
pub fn advance(p: &HistoryParams, st: &mut HistoryState, power: f64, a: f64, dt: f64, rest: f64) {
    if a < rest {
        *st = HistoryState::default();
        return;
    }
    st.w_shortening *= p.tau_shortening_s.map(|t| (-dt / t).exp()).unwrap_or(1.0);
    st.w_stretch *= p.tau_stretch_s.map(|t| (-dt / t).exp()).unwrap_or(1.0);
    if power > 0.0 {
        // Seed 001 §3 (SOL): shortening cancels the preceding stretch's work.
        if p.ignore_stretch_before_shortening {
            st.w_stretch = 0.0;
        }
        st.w_shortening += power * dt;
    } else {
        st.w_stretch += power * dt;
    }
}

/// The force modification F_mod (N) added to the MTC force.
#[inline]
pub fn force(p: &HistoryParams, st: &HistoryState, a: f64) -> f64 {
    a * (p.k_shortening * st.w_shortening + p.k_stretch * st.w_stretch)
}
