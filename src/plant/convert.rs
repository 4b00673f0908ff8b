//! Conversions between nalgebra (brachium's math) and glam (rapier's math).

use nalgebra::{Isometry3, Matrix3, Quaternion, Translation3, UnitQuaternion, Vector3};
use rapier3d_f64::glamx::{DMat3, DQuat, DVec3};
use rapier3d_f64::math::Pose;

/// nalgebra vector → glam vector.
#[inline]
pub fn to_glam(v: &Vector3<f64>) -> DVec3 {
    DVec3::new(v.x, v.y, v.z)
}

/// glam vector → nalgebra vector.
#[inline]
pub fn from_glam(v: DVec3) -> Vector3<f64> {
    Vector3::new(v.x, v.y, v.z)
}

/// nalgebra rotation → glam quaternion.
#[inline]
pub fn quat_to_glam(q: &UnitQuaternion<f64>) -> DQuat {
    let c = q.coords;
    DQuat::from_xyzw(c.x, c.y, c.z, c.w)
}

/// glam quaternion → nalgebra rotation.
#[inline]
pub fn quat_from_glam(q: DQuat) -> UnitQuaternion<f64> {
    UnitQuaternion::new_normalize(Quaternion::new(q.w, q.x, q.y, q.z))
}

/// nalgebra isometry → rapier pose.
#[inline]
pub fn pose_to_rapier(iso: &Isometry3<f64>) -> Pose {
    Pose::from_parts(to_glam(&iso.translation.vector), quat_to_glam(&iso.rotation))
}

/// rapier pose → nalgebra isometry.
#[inline]
pub fn pose_from_rapier(p: &Pose) -> Isometry3<f64> {
    Isometry3::from_parts(Translation3::from(from_glam(p.translation)), quat_from_glam(p.rotation))
}

/// nalgebra matrix → glam matrix.
pub fn mat_to_glam(m: &Matrix3<f64>) -> DMat3 {
    DMat3::from_cols(DVec3::new(m[(0, 0)], m[(1, 0)], m[(2, 0)]), DVec3::new(m[(0, 1)], m[(1, 1)], m[(2, 1)]), DVec3::new(m[(0, 2)], m[(1, 2)], m[(2, 2)]))
}
