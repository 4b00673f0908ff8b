//! Wrapping of one straight path segment over a surface, with OpenSim's
//! semantics (`WrapCylinder`, `WrapSphere`, `WrapEllipsoid` in opensim-core,
//! after SIMM by P. Loan; reimplemented here from their published algorithms).
//!
//! Each function works in the surface's own frame and returns the tangent
//! points and the length of the path on the surface.

pub mod cylinder;
pub mod ellipsoid;
mod geodesic;
pub mod math;
pub mod sphere;

use nalgebra::Vector3;

/// Outcome codes, in OpenSim's order (`WrapObject::WrapAction`).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum WrapCode {
    /// The segment clears the surface.
    NoWrap,
    /// An end point lies inside the surface.
    InsideRadius,
    /// The segment wraps (optional wrap: the path may choose another segment).
    Wrapped,
    /// The segment intersects the surface and must wrap.
    Mandatory,
}

/// Result of wrapping a segment, in the surface frame.
#[derive(Debug, Clone, Copy)]
pub struct WrapOutcome {
    /// Outcome.
    pub code: WrapCode,
    /// Tangent point nearer the segment's first point.
    pub r1: Vector3<f64>,
    /// Tangent point nearer the segment's second point.
    pub r2: Vector3<f64>,
    /// Length of the path on the surface between r1 and r2 (m).
    pub length: f64,
    /// Whether r1, r2 and length are valid (OpenSim's `aFlag`).
    pub valid: bool,
}

impl WrapOutcome {
    /// An outcome with no valid wrap.
    pub fn none(code: WrapCode) -> Self {
        WrapOutcome { code, r1: Vector3::zeros(), r2: Vector3::zeros(), length: 0.0, valid: false }
    }

    /// Whether the path should use this wrap.
    pub fn wraps(&self) -> bool {
        self.valid && matches!(self.code, WrapCode::Wrapped | WrapCode::Mandatory)
    }
}
