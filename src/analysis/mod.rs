//! Analyses the source papers apply to force and torque histories: the
//! state-space timing analysis of Kosterina et al. (2012, seed 001), the
//! 63.2 % time constant (seed 004), and the work split and accuracy measures
//! of Hof & van den Berg (1981, seed 002). Pure functions of time series.

pub mod state_space;
pub mod time_constant;
pub mod work;

pub use state_space::{LineFit, StateSpace, StateSpaceOptions, redevelopment, state_space};
pub use time_constant::time_constant_632;
pub use work::{HofAccuracy, WorkSplit, hof_accuracy, work_split};
