//! First-order activation dynamics with separate activation and deactivation
//! time constants, as OpenSim's `MuscleFirstOrderActivationDynamicModel`
//! (Thelen 2003, J Biomech Eng 125:70, eqs 1–2, after Winters 1995):
//! ȧ = (u − a)/τ, τ = τ_a(0.5 + 1.5a) if u > a, else τ_d/(0.5 + 1.5a),
//! with a and u clamped to [a_min, 1].

use crate::model::FirstOrderActivation;

/// The first-order model.
#[derive(Debug, Clone, Copy)]
pub struct FirstOrder {
    /// Parameters.
    pub params: FirstOrderActivation,
}

impl FirstOrder {
    /// Clamp to [a_min, 1].
    #[inline]
    pub fn clamp(&self, v: f64) -> f64 {
        v.clamp(self.params.a_min, 1.0)
    }

    /// ȧ at activation `a` and excitation `u`.
    #[inline]
    pub fn derivative(&self, a: f64, u: f64) -> f64 {
        let (a, u) = (self.clamp(a), self.clamp(u));
        let tau = if u > a { self.params.tau_act * (0.5 + 1.5 * a) } else { self.params.tau_deact / (0.5 + 1.5 * a) };
        (u - a) / tau
    }

    /// One RK4 step of length `dt` (split into substeps no longer than τ_a/4).
    pub fn step(&self, a: f64, u0: f64, u1: f64, dt: f64) -> f64 {
        let n = ((dt / (0.25 * self.params.tau_act.min(self.params.tau_deact))).ceil() as usize).max(1);
        let h = dt / n as f64;
        let mut a = self.clamp(a);
        for k in 0..n {
            let s0 = k as f64 / n as f64;
            let s1 = (k + 1) as f64 / n as f64;
            let u = |s: f64| u0 + s * (u1 - u0);
            let sm = 0.5 * (s0 + s1);
            let k1 = self.derivative(a, u(s0));
            let k2 = self.derivative(a + 0.5 * h * k1, u(sm));
            let k3 = self.derivative(a + 0.5 * h * k2, u(sm));
            let k4 = self.derivative(a + h * k3, u(s1));
            a = self.clamp(a + h / 6.0 * (k1 + 2.0 * k2 + 2.0 * k3 + k4));
        }
        a
    }
}
