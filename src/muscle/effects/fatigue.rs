//! `fatigue`: Xia & Frey-Law's three-compartment model in its fast-recruitment
//! limit (see [`FatigueParams`]): the fatigued fraction MF grows with the
//! active fraction and recovers at rest; the activation cannot exceed 1 − MF.

use crate::model::FatigueParams;

/// Fatigued fraction MF.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct FatigueState {
    /// MF in [0, 1].
    pub fatigued: f64,
}

/// Activation limited by fatigue, and MF advanced over `dt` (exact for constant MA).
pub fn apply(p: &FatigueParams, st: &mut FatigueState, a: f64, dt: f64) -> f64 {
    let ma = a.min(1.0 - st.fatigued).max(0.0);
    let r = if ma < 0.01 { p.r * p.rest_multiplier } else { p.r };
    // ṀF = F·MA − r·MF with MA held over the step.
    let k = r;
    let target = if k > 0.0 { p.f * ma / k } else { f64::INFINITY };
    st.fatigued = if k > 0.0 { target + (st.fatigued - target) * (-k * dt).exp() } else { st.fatigued + p.f * ma * dt };
    st.fatigued = st.fatigued.clamp(0.0, 1.0);
    ma
}

/// MF after a rest of `rest_s` seconds between trials (MA = 0: ṀF = −R r MF).
pub fn recover(p: &FatigueParams, st: &mut FatigueState, rest_s: f64) {
    st.fatigued *= (-p.r * p.rest_multiplier * rest_s.max(0.0)).exp();
}
