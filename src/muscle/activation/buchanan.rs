//! Buchanan et al. (2004) neural activation as seed 003 uses it (eqs 8.9–8.11)
//! and CEINMS implements it (`ExponentialActivation.cpp`): a second-order
//! recursive filter u_n = α e_{n−d} − β₁ u_{n−1} − β₂ u_{n−2} with
//! β₁ = γ₁ + γ₂, β₂ = γ₁γ₂ and α = 1 + β₁ + β₂ (unity gain; REFERENCE §1),
//! then the nonlinear neural→muscle relation a = (e^{A u} − 1)/(e^{A} − 1).
//!
//! The γ's are per-sample coefficients of the rate they were identified at.
//! At another step the filter's poles p = −γ are mapped to p^{f_ref Δt}, which
//! keeps their time constants (possible for poles in (0, 1), i.e. γ ∈ (−1, 0),
//! the CEINMS range); other γ's need the step to be the reference one.

use crate::error::{Error, Result};
use crate::model::BuchananParams;

/// Filter coefficients at one step length.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct BuchananFilter {
    /// α.
    pub alpha: f64,
    /// β₁.
    pub beta1: f64,
    /// β₂.
    pub beta2: f64,
    /// Shape factor A.
    pub shape: f64,
    /// Delay in steps (whole part).
    pub delay_steps: usize,
    /// Delay (s).
    pub delay_s: f64,
}

impl BuchananFilter {
    /// Check the parameters and build the filter for step `dt` (`file`, `field` name them in errors).
    pub fn new(p: &BuchananParams, dt: f64, file: &str, field: &str) -> Result<Self> {
        for (name, g) in [("gamma1", p.gamma1), ("gamma2", p.gamma2)] {
            if !(g.is_finite() && g.abs() < 1.0) {
                return Err(Error::invalid(
                    file,
                    format!("{field}.{name}"),
                    format!("{g} makes the recursive filter unstable (a pole at |γ| ≥ 1)"),
                    "use −1 < γ < 1; CEINMS calibrates within [−0.95, −0.05]",
                ));
            }
        }
        if !(p.shape_factor.is_finite() && (-3.0..=0.0).contains(&p.shape_factor)) {
            return Err(Error::invalid(file, format!("{field}.shape_factor"), format!("{} is outside [−3, 0]", p.shape_factor), "use A in [−3, 0]; 0 is linear"));
        }
        if !(p.delay_s.is_finite() && (0.0..=0.5).contains(&p.delay_s)) {
            return Err(Error::invalid(file, format!("{field}.delay_s"), format!("{} s", p.delay_s), "give an electromechanical delay between 0 and 0.5 s"));
        }
        if !(p.sample_rate_hz.is_finite() && p.sample_rate_hz > 0.0) {
            return Err(Error::invalid(file, format!("{field}.sample_rate_hz"), format!("{}", p.sample_rate_hz), "give the rate the γ's were identified at (Hz)"));
        }
        let ratio = p.sample_rate_hz * dt;
        let (g1, g2) = if (ratio - 1.0).abs() < 1e-9 {
            (p.gamma1, p.gamma2)
        } else {
            let map = |g: f64, name: &str| {
                let pole = -g;
                if pole <= 0.0 {
                    return Err(Error::invalid(
                        file,
                        format!("{field}.{name}"),
                        format!("γ = {g} gives a pole at {pole} ≤ 0, which has no equivalent at another rate ({} Hz vs the step's {:.1} Hz)", p.sample_rate_hz, 1.0 / dt),
                        "use γ in (−1, 0) or run at the γ's own sample rate",
                    ));
                }
                Ok(-pole.powf(ratio))
            };
            (map(p.gamma1, "gamma1")?, map(p.gamma2, "gamma2")?)
        };
        let beta1 = g1 + g2;
        let beta2 = g1 * g2;
        Ok(Self { alpha: 1.0 + beta1 + beta2, beta1, beta2, shape: p.shape_factor, delay_steps: (p.delay_s / dt).round() as usize, delay_s: p.delay_s })
    }

    /// One filter step: returns the new neural activation u_n.
    #[inline]
    pub fn neural(&self, e_delayed: f64, u1: f64, u2: f64) -> f64 {
        self.alpha * e_delayed - self.beta1 * u1 - self.beta2 * u2
    }

    /// Muscle activation from neural activation (eq 8.11).
    #[inline]
    pub fn muscle(&self, u: f64) -> f64 {
        let u = u.clamp(0.0, 1.0);
        if self.shape.abs() < 1e-9 { u } else { ((self.shape * u).exp() - 1.0) / (self.shape.exp() - 1.0) }
    }

    /// Run over a whole excitation series sampled at the filter's step (starting at rest at `e[0]`).
    pub fn run(&self, e: &[f64]) -> Vec<f64> {
        let mut out = Vec::with_capacity(e.len());
        let e0 = e.first().copied().unwrap_or(0.0);
        let (mut u1, mut u2) = (e0, e0);
        for n in 0..e.len() {
            let ed = if n >= self.delay_steps { e[n - self.delay_steps] } else { e0 };
            let u = self.neural(ed, u1, u2);
            u2 = u1;
            u1 = u;
            out.push(self.muscle(u));
        }
        out
    }
}
