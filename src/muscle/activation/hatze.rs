//! Hatze's excitation dynamics.
//!
//! - Calcium dynamics (Hatze 1977/1981 as van Zandwijk et al. 1996, seed 000
//!   Appendix A): b̈ + h₁ḃ + h₂b = a(t) (A1), c̈ + h₃ċ + h₄c = b(t) (A2), driven
//!   by the neural signal a(t) (half-sine 1 ms pulses, A3), and the active
//!   state q(c, m) by the standard relation (A4) or the modified sigmoid
//!   (A5–A7), m the CE length over l_opt.
//! - First-order γ (Hatze; REFERENCE §3, as used with the Haeufle MTC):
//!   γ̇ = m(σ − γ), q = (q₀ + (ργ)^ν)/(1 + (ργ)^ν), ρ = c η (k − 1)/(k − l̃) l̃.

use crate::model::{CalciumRelation, HatzeCalciumParams, HatzeGammaParams};

/// Active state q from the calcium concentration c at relative CE length m.
pub fn calcium_to_active_state(p: &HatzeCalciumParams, c: f64, m: f64) -> f64 {
    let m = m.clamp(0.3, 2.0);
    match p.relation {
        CalciumRelation::Standard { q0, rho2, m_hat, s } => {
            let root = (rho2 * rho2 - 1.0).max(0.0).sqrt();
            let (m1, m2) = (-rho2 + root, -rho2 - root);
            let rho_star = (m_hat.powf(s) - 1.0) / ((m_hat / m).powf(s) - 1.0);
            let x = rho_star * p.h5 * c.max(0.0);
            (1.0 - (1.0 - q0) * (m1 * (m2 * x).exp() - m2 * (m1 * x).exp()) / (m1 - m2)).clamp(0.0, 1.0)
        }
        CalciumRelation::Modified { b1, b2, r } => {
            let c0 = b1 * (m - b2);
            let x = p.h5 * c / c0;
            if !(x > 0.0) { 0.0 } else { 1.0 / (1.0 + x.powf(r)) }
        }
    }
}

/// Derivative of the state [b, ḃ, c, ċ] under neural signal `a`.
#[inline]
fn calcium_rhs(p: &HatzeCalciumParams, s: &[f64; 4], a: f64) -> [f64; 4] {
    [s[1], a - p.h1 * s[1] - p.h2 * s[0], s[3], s[0] - p.h3 * s[3] - p.h4 * s[2]]
}

/// Advance the calcium state over `dt` with the neural signal moving linearly
/// from `a0` to `a1` (classical RK4 in substeps short enough for the fast poles).
pub fn calcium_step(p: &HatzeCalciumParams, s: &mut [f64; 4], a0: f64, a1: f64, dt: f64) {
    let fastest = p.h1.max(p.h3).max(p.h2.sqrt()).max(p.h4.sqrt());
    let n = ((dt * fastest / 0.5).ceil() as usize).max(1);
    let h = dt / n as f64;
    let add = |s: &[f64; 4], k: &[f64; 4], f: f64| [s[0] + f * k[0], s[1] + f * k[1], s[2] + f * k[2], s[3] + f * k[3]];
    for i in 0..n {
        let a = |t: f64| a0 + (a1 - a0) * t;
        let (t0, tm, t1) = (i as f64 / n as f64, (i as f64 + 0.5) / n as f64, (i + 1) as f64 / n as f64);
        let k1 = calcium_rhs(p, s, a(t0));
        let k2 = calcium_rhs(p, &add(s, &k1, 0.5 * h), a(tm));
        let k3 = calcium_rhs(p, &add(s, &k2, 0.5 * h), a(tm));
        let k4 = calcium_rhs(p, &add(s, &k3, h), a(t1));
        for j in 0..4 {
            s[j] += h / 6.0 * (k1[j] + 2.0 * k2[j] + 2.0 * k3[j] + k4[j]);
        }
    }
}

/// Steady calcium state for a constant neural signal `a`.
pub fn calcium_steady(p: &HatzeCalciumParams, a: f64) -> [f64; 4] {
    let b = a / p.h2;
    [b, 0.0, b / p.h4, 0.0]
}

/// Hatze's ρ(l̃) (REFERENCE §3).
#[inline]
pub fn rho(c_eta: f64, k: f64, lcen: f64) -> f64 {
    let l = lcen.clamp(0.1, k - 0.05);
    c_eta * (k - 1.0) / (k - l) * l
}

/// Hatze's q(γ, l̃).
#[inline]
pub fn gamma_to_active_state(p: &HatzeGammaParams, gamma: f64, lcen: f64) -> f64 {
    let x = (rho(p.c * p.eta, p.k, lcen) * gamma.max(0.0)).powf(p.nu);
    (p.q0 + x) / (1.0 + x)
}

/// Advance γ over `dt` with σ moving linearly from `s0` to `s1` (exact for the linear ODE).
pub fn gamma_step(p: &HatzeGammaParams, gamma: f64, s0: f64, s1: f64, dt: f64) -> f64 {
    // γ̇ = m(σ − γ), σ(t) = s0 + (s1 − s0) t/dt: exact solution. While γ falls
    // (σ below γ at mid-step) the rate is β_q m (Kosterina et al. 2012 Table 1).
    let m = if 0.5 * (s0 + s1) < gamma { p.beta_q * p.m } else { p.m };
    let e = (-m * dt).exp();
    let slope = (s1 - s0) / dt;
    // Particular solution γ_p = σ(t) − slope/m.
    let gp0 = s0 - slope / m;
    let gp1 = s1 - slope / m;
    (gp1 + (gamma - gp0) * e).clamp(0.0, 1.0)
}
