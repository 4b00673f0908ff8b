//! How the actuators' forces enter the plant's step: the time-stepping scheme
//! of the muscle–rigid-body system, chosen per run (`SimOptions::coupling`,
//! a protocol's `[sim] coupling`, `--coupling`). The simulation loop
//! (`crate::sim`) carries the schemes out; their orders are measured in
//! `tests/coupling.rs`.

use serde::{Deserialize, Serialize};

/// How the muscle stage and rapier's step are coupled.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize, clap::ValueEnum)]
#[serde(rename_all = "lowercase")]
pub enum Coupling {
    /// Muscles advanced over [t_n, t_{n+1}] along L_n + v_n (t − t_n), their
    /// trapezoidal mean force through rapier's step: first order in the step.
    #[default]
    Trapezoidal,
    /// Störmer–Verlet staggering (Hairer, Lubich & Wanner 2003, eq 1.5): force
    /// at (t_n, q_n), rapier's speed read as q̇_{n+½}, muscles advanced between
    /// q_n and q_{n+1}: second order in the step.
    Leapfrog,
}

impl Coupling {
    /// Whether this is the default (trapezoidal) coupling; written protocol files leave it out.
    pub fn is_default(&self) -> bool {
        *self == Coupling::Trapezoidal
    }
}

impl std::str::FromStr for Coupling {
    type Err = String;

    /// `trapezoidal` or `leapfrog` (the names the CLI and protocol files use).
    fn from_str(s: &str) -> std::result::Result<Self, String> {
        <Self as clap::ValueEnum>::from_str(s, false)
    }
}
