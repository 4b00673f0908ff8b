//! Lever arms by the tendon-displacement method, r_j = −∂L/∂q_j, from central
//! differences of the path length.
//!
//! Step: h = 1e-4 rad. The truncation error of the central difference is
//! h²/6·|∂³L/∂q³| < 2e-10 m for |∂³L/∂q³| < 0.1 m/rad³ (arm26's paths stay well
//! below); the rounding error is ~ε_L/h with ε_L ≈ 1e-16·L for closed-form
//! segments, i.e. ~3e-13 m. Iterative wrap solvers (ellipsoid tangent points,
//! the cylinder's 0.1° tangency loop) change L by far less than 1e-9 m between
//! neighbouring poses, which bounds their contribution below 1e-5 m. The
//! `lever_arm_converges` test checks r(h) against r(h/4).

use super::kinematics::{LinkPoses, is_below};
use super::path::PathState;
use crate::model::{Model, PathDef};

/// Finite-difference step for lever arms (rad).
pub const LEVER_ARM_STEP: f64 = 1e-4;

/// Coordinates whose joint the path crosses (some path link on each side).
pub fn crossed_coordinates(model: &Model, path: &PathDef) -> Vec<usize> {
    let mut links: Vec<usize> = path.points.iter().map(|p| p.body).collect();
    links.extend(path.wraps.iter().map(|w| model.wrap_objects[w.object].body));
    model
        .coordinates
        .iter()
        .enumerate()
        .filter(|(_, c)| {
            let below = links.iter().filter(|&&l| is_below(model, c.joint, l)).count();
            below > 0 && below < links.len()
        })
        .map(|(i, _)| i)
        .collect()
}

/// Scratch space for evaluating one path at perturbed poses.
#[derive(Debug, Clone)]
pub struct LeverArmScratch {
    q: Vec<f64>,
    poses: LinkPoses,
    path: PathState,
}

impl LeverArmScratch {
    /// Scratch sized for `model` and `path`.
    pub fn new(model: &Model, path: &PathDef) -> Self {
        LeverArmScratch { q: vec![0.0; model.coordinates.len()], poses: LinkPoses::new(model), path: PathState::new(path) }
    }

    /// Use a length convention other than the default consistent one.
    pub fn with_convention(mut self, convention: super::path::LengthConvention) -> Self {
        self.path.convention = convention;
        self
    }

    /// Path length at coordinates `q`.
    pub fn length_at(&mut self, model: &Model, path: &PathDef, q: &[f64]) -> f64 {
        self.q.copy_from_slice(q);
        self.poses.update(model, &self.q);
        self.path.compute(model, path, &self.q, &self.poses);
        self.path.length
    }

    /// Lever arm −∂L/∂q_j at `q` with step `h`. Central difference, except
    /// when a conditional via point of coordinate j switches inside the
    /// stencil: then the second-order one-sided difference on the side where
    /// the path has the same points as at `q`.
    pub fn lever_arm_with_step(&mut self, model: &Model, path: &PathDef, q: &[f64], j: usize, h: f64) -> f64 {
        let switches = |a: f64, b: f64| {
            path.points.iter().any(|p| match p.condition {
                Some(c) if c.coordinate == j => {
                    let on = |x: f64| x >= c.range[0] && x <= c.range[1];
                    on(a) != on(b)
                }
                _ => false,
            })
        };
        let (plus, minus) = (switches(q[j], q[j] + h), switches(q[j], q[j] - h));
        let at = |this: &mut Self, dq: f64| -> f64 {
            let mut qp = [0.0f64; 8];
            let n = q.len();
            if n <= qp.len() {
                qp[..n].copy_from_slice(q);
                qp[j] += dq;
                this.length_at(model, path, &qp[..n])
            } else {
                let mut v = q.to_vec();
                v[j] += dq;
                this.length_at(model, path, &v)
            }
        };
        if plus && !minus && !switches(q[j], q[j] - 2.0 * h) {
            let (l0, l1, l2) = (at(self, 0.0), at(self, -h), at(self, -2.0 * h));
            -(3.0 * l0 - 4.0 * l1 + l2) / (2.0 * h)
        } else if minus && !plus && !switches(q[j], q[j] + 2.0 * h) {
            let (l0, l1, l2) = (at(self, 0.0), at(self, h), at(self, 2.0 * h));
            (3.0 * l0 - 4.0 * l1 + l2) / (2.0 * h)
        } else {
            let (lp, lm) = (at(self, h), at(self, -h));
            -(lp - lm) / (2.0 * h)
        }
    }

    /// Lever arm −∂L/∂q_j at `q` with the default step.
    pub fn lever_arm(&mut self, model: &Model, path: &PathDef, q: &[f64], j: usize) -> f64 {
        self.lever_arm_with_step(model, path, q, j, LEVER_ARM_STEP)
    }
}

/// Lever arm of the current path's force directions about coordinate `c`:
/// the generalised force per newton of tension when every segment pulls its
/// end points together (what a multibody sees from point forces along the
/// path). Equals −∂L/∂q when the path is locally shortest.
pub fn force_lever_arm(model: &Model, path: &PathState, poses: &LinkPoses, c: usize) -> f64 {
    let j = model.coordinates[c].joint;
    let joint = &model.joints[j];
    let crate::model::JointKind::Revolute { axis, .. } = joint.kind else { return 0.0 };
    let child = poses.world[joint.child];
    let a = child.rotation * axis.into_inner();
    let o = child.translation.vector;
    let mut r = 0.0;
    for k in 1..path.points.len() {
        let (p, q) = (&path.points[k - 1], &path.points[k]);
        let (pb, qb) = (is_below(model, j, p.body), is_below(model, j, q.body));
        if pb == qb {
            continue;
        }
        let d = q.world - p.world;
        let u = d / d.norm();
        // p is pulled along +u, q along −u; only the side below the joint counts.
        if pb {
            r += (p.world - o).cross(&u).dot(&a);
        } else {
            r -= (q.world - o).cross(&u).dot(&a);
        }
    }
    r
}
