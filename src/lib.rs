//! # brachium
//!
//! A simulator of the human elbow driven by Hill-type muscle–tendon complexes
//! (MTCs). The crate is laid out as the stages of a simulation step:
//!
//! * [`model`] — the immutable model description (URDF + `model.toml`, OpenSim
//!   import, parameter blocks, isolated-muscle files);
//! * [`geometry`] — forward kinematics, MTC paths with wrapping, lever arms, tables;
//! * [`emg`] — EMG input, filters and processing chains, synthetic EMG;
//! * [`muscle`] — contraction models, activation dynamics, named effects and
//!   the per-MTC pipeline;
//! * [`plant`] — the rapier multibody arm;
//! * [`protocol`] — dynamometer, ergometer, trial and protocol files;
//! * [`control`] — controllers mapping (time, state) to excitations;
//! * [`sim`] — the step loop and the ergometer loop;
//! * [`record`] — CSV and rerun outputs;
//! * [`analysis`], [`fitting`] — time-series analyses, calibration and the
//!   discrepancy workflow; [`session`] ties them into the CLI's jobs;
//! * [`verify`] — every published number brachium claims, recomputed and set
//!   beside its source (`brachium verify`).
//!
//! [`error`] and [`safe_write`] (writing without losing the user's files)
//! serve every stage.
//!
//! Units are SI inside (m, N, s, rad); degrees appear only at the edges, in
//! names ending in `_deg`.

#![warn(missing_docs)]

pub mod analysis;
pub mod control;
pub mod emg;
pub mod error;
pub mod fitting;
pub mod geometry;
pub mod model;
pub mod muscle;
pub mod numerics;
pub mod plant;
pub mod protocol;
pub mod record;
pub mod safe_write;
pub mod session;
pub mod sim;
pub mod verify;

pub use error::{Error, Result};
