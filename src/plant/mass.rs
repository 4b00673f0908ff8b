//! Mass properties of rigid groups of links, and the exact joint-space
//! dynamics of a one-degree-of-freedom elbow (the reference the rapier plant
//! is tested against).

use nalgebra::{Isometry3, Matrix3, Vector3};

/// Mass, centre of mass and inertia about the centre of mass, in some frame.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct MassProps {
    /// Mass (kg).
    pub mass: f64,
    /// Centre of mass (m).
    pub com: Vector3<f64>,
    /// Inertia about the centre of mass (kg m²).
    pub inertia: Matrix3<f64>,
}

impl MassProps {
    /// No mass.
    pub fn zero() -> Self {
        MassProps { mass: 0.0, com: Vector3::zeros(), inertia: Matrix3::zeros() }
    }

    /// Express in another frame: `x` maps this frame into the target frame.
    pub fn transformed(&self, x: &Isometry3<f64>) -> Self {
        let r = x.rotation.to_rotation_matrix();
        MassProps { mass: self.mass, com: x.transform_point(&self.com.into()).coords, inertia: r.matrix() * self.inertia * r.matrix().transpose() }
    }

    /// Sum of two mass distributions in the same frame (parallel-axis theorem).
    pub fn combined(&self, other: &MassProps) -> Self {
        let m = self.mass + other.mass;
        if m <= 0.0 {
            return MassProps::zero();
        }
        let com = (self.com * self.mass + other.com * other.mass) / m;
        let shift = |p: &MassProps| {
            let d = p.com - com;
            p.inertia + p.mass * (Matrix3::identity() * d.dot(&d) - d * d.transpose())
        };
        MassProps { mass: m, com, inertia: shift(self) + shift(other) }
    }

    /// Moment of inertia about the axis through `point` along unit `axis`.
    pub fn inertia_about(&self, point: &Vector3<f64>, axis: &Vector3<f64>) -> f64 {
        let d = self.com - point;
        let i_point = self.inertia + self.mass * (Matrix3::identity() * d.dot(&d) - d * d.transpose());
        axis.dot(&(i_point * axis))
    }
}

/// Exact dynamics of a body rotating about a fixed axis under gravity:
/// I·q̈ = ((c(q) − o) × m g)·a + τ.
#[derive(Debug, Clone, Copy)]
pub struct HingeDynamics {
    /// Moment of inertia about the axis (kg m²).
    pub inertia: f64,
    /// Mass (kg).
    pub mass: f64,
    /// Axis point in ground (m).
    pub origin: Vector3<f64>,
    /// Unit axis in ground.
    pub axis: Vector3<f64>,
    /// Centre of mass in ground at q = 0 (m).
    pub com0: Vector3<f64>,
    /// Gravity (m/s²).
    pub gravity: Vector3<f64>,
}

impl HingeDynamics {
    /// Centre of mass at angle q.
    pub fn com(&self, q: f64) -> Vector3<f64> {
        let r = nalgebra::Rotation3::from_axis_angle(&nalgebra::Unit::new_normalize(self.axis), q);
        self.origin + r * (self.com0 - self.origin)
    }

    /// Gravity torque about the axis at angle q (N m).
    pub fn gravity_torque(&self, q: f64) -> f64 {
        (self.com(q) - self.origin).cross(&(self.mass * self.gravity)).dot(&self.axis)
    }

    /// Potential energy at q (J), zero at the origin.
    pub fn potential(&self, q: f64) -> f64 {
        -self.mass * self.gravity.dot(&(self.com(q) - self.origin))
    }

    /// Angular acceleration at q under an extra torque τ.
    pub fn acceleration(&self, q: f64, tau: f64) -> f64 {
        (self.gravity_torque(q) + tau) / self.inertia
    }

    /// Integrate (q, q̇) over `t` seconds with classical RK4 of step `h` and no extra torque.
    pub fn integrate_rk4(&self, mut q: f64, mut w: f64, t: f64, h: f64, mut visit: impl FnMut(f64, f64, f64)) {
        let n = (t / h).round() as usize;
        visit(0.0, q, w);
        for k in 0..n {
            let f = |q: f64, w: f64| (w, self.acceleration(q, 0.0));
            let (k1q, k1w) = f(q, w);
            let (k2q, k2w) = f(q + 0.5 * h * k1q, w + 0.5 * h * k1w);
            let (k3q, k3w) = f(q + 0.5 * h * k2q, w + 0.5 * h * k2w);
            let (k4q, k4w) = f(q + h * k3q, w + h * k3w);
            q += h / 6.0 * (k1q + 2.0 * k2q + 2.0 * k3q + k4q);
            w += h / 6.0 * (k1w + 2.0 * k2w + 2.0 * k3w + k4w);
            visit((k + 1) as f64 * h, q, w);
        }
    }
}
