//! Hof & van den Berg's (1981, seed 002 eq 1) EMG → active state converter:
//! M_a(t) = max( U(t), max over the last τ₂ of U, and the older maxima
//! decaying as exp(−(Δt − τ₂)/τ₃) ). The active state follows the smoothed
//! EMG U while it rises, holds each maximum for τ₂, then decays with τ₃.

use std::collections::VecDeque;

use crate::model::HofActiveStateParams;

/// Running state of the converter.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct HofWindow {
    /// (age in steps, value): a decreasing-value deque of the last τ₂ samples.
    window: VecDeque<(u64, f64)>,
    /// Decayed maximum of the samples older than τ₂.
    decayed: f64,
    step: u64,
}

impl HofWindow {
    /// A converter at rest with input `u0`, for step `dt`.
    pub fn new(p: &HofActiveStateParams, dt: f64, u0: f64) -> Self {
        let cap = (p.tau2 / dt).ceil() as usize + 2;
        let mut window = VecDeque::with_capacity(cap);
        window.push_back((0, u0));
        Self { window, decayed: u0, step: 0 }
    }

    /// Push the next input sample; return the active state.
    pub fn push(&mut self, p: &HofActiveStateParams, dt: f64, u: f64) -> f64 {
        self.step += 1;
        let hold = (p.tau2 / dt).round() as u64;
        self.decayed *= (-dt / p.tau3).exp();
        // Samples leaving the plateau window start to decay.
        while let Some(&(t, v)) = self.window.front() {
            if self.step - t > hold {
                let age = (self.step - t - hold) as f64 * dt;
                self.decayed = self.decayed.max(v * (-age / p.tau3).exp());
                self.window.pop_front();
            } else {
                break;
            }
        }
        while let Some(&(_, v)) = self.window.back() {
            if v <= u {
                self.window.pop_back();
            } else {
                break;
            }
        }
        self.window.push_back((self.step, u));
        let held = self.window.front().map(|w| w.1).unwrap_or(u);
        u.max(held).max(self.decayed)
    }
}
