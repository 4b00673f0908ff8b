//! Outputs: CSV files, OpenSim Storage files and rerun recordings of trials.

pub mod csv;
pub mod opensim_storage;
#[cfg(feature = "rerun")]
pub mod rerun;
