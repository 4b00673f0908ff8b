//! Forward kinematics of the model's joint tree: link poses in the ground
//! frame from the coordinate values. Independent of the physics engine.

use nalgebra::{Isometry3, Translation3, UnitQuaternion, Vector3};

use crate::model::{JointKind, Model};

/// Pose of every link in the ground (root link) frame.
#[derive(Debug, Clone)]
pub struct LinkPoses {
    /// `world[i]` maps link-i coordinates to ground coordinates.
    pub world: Vec<Isometry3<f64>>,
}

impl LinkPoses {
    /// Poses for a model, all identity until [`LinkPoses::update`].
    pub fn new(model: &Model) -> Self {
        LinkPoses { world: vec![Isometry3::identity(); model.links.len()] }
    }

    /// Recompute all link poses for coordinate values `q` (rad).
    pub fn update(&mut self, model: &Model, q: &[f64]) {
        self.world[0] = Isometry3::identity();
        for j in &model.joints {
            let local = joint_transform(j.origin, j.kind, q);
            self.world[j.child] = self.world[j.parent] * local;
        }
    }

    /// Position in ground of a point given in link coordinates.
    #[inline]
    pub fn point(&self, link: usize, local: &Vector3<f64>) -> Vector3<f64> {
        self.world[link].transform_point(&(*local).into()).coords
    }
}

/// Child-in-parent transform of a joint at coordinates `q`.
#[inline]
pub fn joint_transform(origin: Isometry3<f64>, kind: JointKind, q: &[f64]) -> Isometry3<f64> {
    match kind {
        JointKind::Fixed => origin,
        JointKind::Revolute { axis, coordinate } => origin * Isometry3::from_parts(Translation3::identity(), UnitQuaternion::from_axis_angle(&axis, q[coordinate])),
    }
}

/// Whether `link` lies in the subtree below joint `joint` (its child or deeper).
pub fn is_below(model: &Model, joint: usize, link: usize) -> bool {
    let target = model.joints[joint].child;
    let mut l = link;
    loop {
        if l == target {
            return true;
        }
        match model.joints.iter().find(|j| j.child == l) {
            Some(j) => l = j.parent,
            None => return false,
        }
    }
}
