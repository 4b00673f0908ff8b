//! Top-level runs built from the stages: isometric sweeps, dynamometer
//! trials, protocol files and the built-in Biodex session of seed 003. The
//! CLI calls these; a library user calls them the same way.

pub mod batch;
mod builtin;
mod excitation;
mod levels;
mod run;
mod summary;

pub use builtin::builtin_session;
pub use excitation::synthetic_excitation;
pub use levels::{levels, select};
pub use run::{IsometricRow, isometric, run_measured_trial, run_trial, run_trials, sim_options, trial};
pub use summary::{Peaks, peaks};
