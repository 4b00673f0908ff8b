//! # brachium
//!
//! A simulator of the human elbow driven by Hill-type muscle–tendon complexes
//! (MTCs). The crate is laid out as the stages of a simulation step:
//!
//! * [`model`] — the immutable model description (URDF + `model.toml`, OpenSim import);
//! * [`geometry`] — forward kinematics, MTC paths with wrapping, lever arms;
//!
//! Units are SI inside (m, N, s, rad); degrees appear only at the edges, in
//! names ending in `_deg`.

pub mod analysis;
pub mod emg;
pub mod error;
pub mod fitting;
pub mod control;
pub mod geometry;
pub mod model;
pub mod muscle;
pub mod numerics;
pub mod plant;
pub mod protocol;
pub mod record;
pub mod session;
pub mod sim;

pub use error::{Error, Result};
