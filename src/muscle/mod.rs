//! Muscle stage: excitation → activation → contraction, with named effects.
//! Knows nothing of the rigid-body plant or of protocols.

pub mod contraction;

pub use contraction::{Contraction, Integrator, MtcInput, MtcOutput};
