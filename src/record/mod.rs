//! Outputs: CSV files and rerun recordings of trials.

pub mod csv;
#[cfg(feature = "rerun")]
pub mod rerun;
