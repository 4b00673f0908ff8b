//! Excitation → activation dynamics: OpenSim's first-order model, Buchanan's
//! recursive filter, Hatze's calcium dynamics and first-order γ, and Hof's
//! active-state converter. Each keeps its own state in an
//! [`ActivationState`], allocated once when a trial starts.

pub mod buchanan;
pub mod delay_line;
pub mod first_order;
pub mod hatze;
pub mod hof;

pub use buchanan::BuchananFilter;
pub use delay_line::DelayLine;
pub use first_order::FirstOrder;
pub use hof::HofWindow;

use crate::model::{HatzeCalciumParams, HatzeGammaParams, HofActiveStateParams};

/// One MTC's activation dynamics.
#[derive(Debug, Clone)]
pub enum ActivationDynamics {
    /// Activation follows excitation instantly (held activation, no dynamics).
    Direct,
    /// OpenSim's first-order model (Thelen 2003 eqs 1–2; Zajac 1989).
    FirstOrder(FirstOrder),
    /// Buchanan et al. 2004 (seed 003 eqs 8.9–8.11), built for the simulation step.
    Buchanan(BuchananFilter),
    /// Hatze's calcium dynamics driven by the neural signal (seed 000 Appendix A).
    HatzeCalcium(HatzeCalciumParams),
    /// Hatze's first-order γ with q(γ, l̃).
    HatzeGamma(HatzeGammaParams),
    /// Hof & van den Berg's active state.
    Hof(HofActiveStateParams),
}

/// The running state of an MTC's activation dynamics.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct ActivationState {
    /// Activation (the active state q for Hatze's models).
    pub a: f64,
    /// Internal states: Buchanan [u_{n−1}, u_{n−2}], Hatze calcium [b, ḃ, c, ċ], γ in [0].
    pub s: [f64; 4],
    /// Excitation delay line (Buchanan's d).
    pub line: DelayLine,
    /// Hof's plateau window.
    pub window: Option<HofWindow>,
}

impl ActivationDynamics {
    /// Steady-state activation for a constant excitation `u` at relative CE length `lcen`.
    pub fn steady_state_at(&self, u: f64, lcen: f64) -> f64 {
        match self {
            ActivationDynamics::Direct | ActivationDynamics::Hof(_) => u.clamp(0.0, 1.0),
            ActivationDynamics::FirstOrder(f) => f.clamp(u),
            ActivationDynamics::Buchanan(b) => b.muscle(u),
            ActivationDynamics::HatzeCalcium(p) => hatze::calcium_to_active_state(p, hatze::calcium_steady(p, u)[2], lcen),
            ActivationDynamics::HatzeGamma(p) => hatze::gamma_to_active_state(p, u.clamp(0.0, 1.0), lcen),
        }
    }

    /// Steady-state activation for a constant excitation `u` at optimal length.
    pub fn steady_state(&self, u: f64) -> f64 {
        self.steady_state_at(u, 1.0)
    }

    /// The state at rest under constant excitation `u` (step `dt`, relative CE length `lcen`).
    pub fn start(&self, u: f64, lcen: f64, dt: f64) -> ActivationState {
        let mut st = ActivationState { a: self.steady_state_at(u, lcen), ..Default::default() };
        match self {
            ActivationDynamics::Buchanan(b) => {
                st.s = [u, u, 0.0, 0.0];
                st.line = DelayLine::new(b.delay_s, dt, u);
            }
            ActivationDynamics::HatzeCalcium(p) => st.s = hatze::calcium_steady(p, u),
            ActivationDynamics::HatzeGamma(_) => st.s[0] = u.clamp(0.0, 1.0),
            ActivationDynamics::Hof(p) => st.window = Some(HofWindow::new(p, dt, u.clamp(0.0, 1.0))),
            _ => {}
        }
        st
    }

    /// Advance over `dt` with excitation moving linearly from `u0` to `u1`;
    /// `lcen` is the relative CE length (for Hatze's length dependence). Returns the new activation.
    pub fn advance(&self, st: &mut ActivationState, u0: f64, u1: f64, dt: f64, lcen: f64) -> f64 {
        st.a = match self {
            ActivationDynamics::Direct => u1.clamp(0.0, 1.0),
            ActivationDynamics::FirstOrder(f) => f.step(st.a, u0, u1, dt),
            ActivationDynamics::Buchanan(b) => {
                let e = st.line.push(u1);
                let u = b.neural(e, st.s[0], st.s[1]);
                st.s[1] = st.s[0];
                st.s[0] = u;
                b.muscle(u)
            }
            ActivationDynamics::HatzeCalcium(p) => {
                hatze::calcium_step(p, &mut st.s, u0, u1, dt);
                hatze::calcium_to_active_state(p, st.s[2], lcen)
            }
            ActivationDynamics::HatzeGamma(p) => {
                st.s[0] = hatze::gamma_step(p, st.s[0], u0.clamp(0.0, 1.0), u1.clamp(0.0, 1.0), dt);
                hatze::gamma_to_active_state(p, st.s[0], lcen)
            }
            ActivationDynamics::Hof(p) => match st.window.as_mut() {
                Some(w) => w.push(p, dt, u1.clamp(0.0, 1.0)),
                None => u1.clamp(0.0, 1.0),
            },
        };
        st.a
    }

    /// Advance from the previous activation `a` (stateless models only; kept for callers that hold just `a`).
    pub fn step(&self, a: f64, u0: f64, u1: f64, dt: f64) -> f64 {
        let mut st = ActivationState { a, ..Default::default() };
        match self {
            ActivationDynamics::Direct | ActivationDynamics::FirstOrder(_) => self.advance(&mut st, u0, u1, dt, 1.0),
            _ => u1.clamp(0.0, 1.0),
        }
    }
}
