//! Protocol stage: what the machine and the subject do in a trial — the
//! dynamometer, trial and protocol files, built-in sessions, synthetic EMG.

pub mod dynamometer;
pub mod ergometer;
pub mod files;
pub mod herzog_leonard;
pub mod trial;

pub use dynamometer::{Dynamometer, DynamometerSettings, MachineStep, Mode};
