//! Excitation → activation dynamics.

pub mod first_order;

pub use first_order::FirstOrder;

/// One MTC's activation dynamics and its state.
#[derive(Debug, Clone)]
pub enum ActivationDynamics {
    /// Activation follows excitation instantly (held activation, no dynamics).
    Direct,
    /// OpenSim's first-order model (Thelen 2003 eqs 1–2; Zajac 1989).
    FirstOrder(FirstOrder),
}

impl ActivationDynamics {
    /// Steady-state activation for a constant excitation `u`.
    pub fn steady_state(&self, u: f64) -> f64 {
        match self {
            ActivationDynamics::Direct => u.clamp(0.0, 1.0),
            ActivationDynamics::FirstOrder(f) => f.clamp(u),
        }
    }

    /// Advance activation `a` over `dt` with excitation moving linearly from `u0` to `u1`.
    pub fn step(&self, a: f64, u0: f64, u1: f64, dt: f64) -> f64 {
        match self {
            ActivationDynamics::Direct => u1.clamp(0.0, 1.0),
            ActivationDynamics::FirstOrder(f) => f.step(a, u0, u1, dt),
        }
    }
}
