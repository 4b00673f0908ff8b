//! The rigid-body plant: the arm as a rapier multibody (reduced coordinates),
//! built from the model's links and joints. Links joined by fixed joints or
//! locked coordinates form one rapier body; each free coordinate is a revolute
//! multibody joint with zero joint damping. MTC forces enter as point forces
//! at path points; joint torques (stops, dynamometer) as equal and opposite
//! torques about the joint axis.
//!
//! Pitfalls handled here (see the rapier spike notes): multibody default
//! damping is zeroed, bodies never sleep, forces *and* torques are reset every
//! step, and rapier's f64 build is used throughout.

pub mod actuation;
pub mod convert;
pub mod coupling;
pub mod mass;

use nalgebra::{Isometry3, Unit, UnitQuaternion, Vector3};
use rapier3d_f64::dynamics::MassProperties;
use rapier3d_f64::dynamics::{GenericJointBuilder, JointAxesMask, MultibodyJointHandle, RigidBodyBuilder, RigidBodyHandle};
use rapier3d_f64::pipeline::PhysicsWorld;

use crate::error::{Error, Result};
use crate::geometry::kinematics::{LinkPoses, joint_transform};
use crate::model::{JointKind, Model};
use convert::{mat_to_glam, pose_from_rapier, pose_to_rapier, to_glam};
pub use coupling::Coupling;
pub use mass::{HingeDynamics, MassProps};

/// Stiff, damped stops at the ends of each free coordinate's range.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct RangeStops {
    /// Stiffness (N m/rad).
    pub stiffness: f64,
    /// Damping (N m s/rad).
    pub damping: f64,
}

impl Default for RangeStops {
    /// 200 N m/rad and 5 N m s/rad: a stop that arrests the forearm within a
    /// few degrees and is stable with 1 ms steps.
    fn default() -> Self {
        RangeStops { stiffness: 200.0, damping: 5.0 }
    }
}

/// How the plant is built and stepped.
#[derive(Debug, Clone)]
pub struct PlantOptions {
    /// Step (s).
    pub dt: f64,
    /// rapier substeps per step (`num_solver_iterations`).
    pub substeps: usize,
    /// Per coordinate: `Some(angle)` locks the coordinate at that angle (rad).
    pub locked: Vec<Option<f64>>,
    /// Gravity on or off.
    pub gravity: bool,
    /// Extra mass fixed to links (e.g. a dynamometer lever), in link frames.
    pub attachments: Vec<(usize, MassProps)>,
    /// Stops at the coordinate ranges (None: no stops).
    pub stops: Option<RangeStops>,
}

impl PlantOptions {
    /// Defaults for `model`: 1 ms steps, 1 substep, nothing locked, gravity, stops.
    pub fn new(model: &Model) -> Self {
        PlantOptions { dt: 1e-3, substeps: 1, locked: vec![None; model.coordinates.len()], gravity: true, attachments: Vec::new(), stops: Some(RangeStops::default()) }
    }
}

/// One free coordinate of the plant.
#[derive(Debug, Clone, Copy)]
struct Dof {
    coordinate: usize,
    handle: MultibodyJointHandle,
    parent_group: usize,
    child_group: usize,
    /// Joint axis in the child group's frame.
    axis_child: Unit<Vector3<f64>>,
    /// A point on the axis in the child group's frame.
    origin_child: Vector3<f64>,
    range: [f64; 2],
}

/// The arm in rapier.
pub struct Plant {
    /// The rapier world (public for inspection; change it only through the plant).
    pub world: PhysicsWorld,
    groups: Vec<RigidBodyHandle>,
    group_dynamic: Vec<bool>,
    group_mass: Vec<MassProps>,
    link_group: Vec<usize>,
    link_in_group: Vec<Isometry3<f64>>,
    dofs: Vec<Dof>,
    coord_dof: Vec<Option<usize>>,
    locked: Vec<Option<f64>>,
    stops: Option<RangeStops>,
    q: Vec<f64>,
    qdot: Vec<f64>,
    stop_torque: Vec<f64>,
    dt: f64,
    gravity: Vector3<f64>,
}

impl Plant {
    /// Build the plant for `model` at coordinates `q0` (rad) and speeds `qdot0` (rad/s).
    pub fn new(model: &Model, opts: &PlantOptions, q0: &[f64], qdot0: &[f64]) -> Result<Plant> {
        let nc = model.coordinates.len();
        if opts.locked.len() != nc || q0.len() != nc || qdot0.len() != nc {
            return Err(Error::invalid("<plant>", "coordinates", "option vectors do not match the model's coordinates", "give one entry per coordinate"));
        }
        if !(opts.dt >= 1e-5 && opts.dt <= 0.01) || opts.substeps == 0 {
            return Err(Error::invalid("<plant>", "dt", format!("step {:e} s with {} substeps", opts.dt, opts.substeps), "use 10 µs ≤ dt ≤ 10 ms and ≥ 1 substep"));
        }
        let mut q = q0.to_vec();
        for (c, l) in opts.locked.iter().enumerate() {
            if let Some(v) = l {
                q[c] = *v;
            }
        }
        let grouping = Grouping::of(model, &opts.locked, &q);
        let group_mass = grouping.masses(model, opts)?;
        let mut world = PhysicsWorld::new();
        world.gravity = if opts.gravity { to_glam(&model.gravity) } else { to_glam(&Vector3::zeros()) };
        world.integration_parameters.dt = opts.dt;
        world.integration_parameters.num_solver_iterations = opts.substeps;
        let mut poses = LinkPoses::new(model);
        poses.update(model, &q);
        let groups = grouping.insert_bodies(&mut world, &group_mass, &poses);
        let (dofs, coord_dof) = grouping.insert_joints(&mut world, &groups, model)?;
        let Grouping { link_group, link_in_group, group_dynamic, .. } = grouping;
        let mut plant = Plant {
            world,
            groups,
            group_dynamic,
            group_mass,
            link_group,
            link_in_group,
            dofs,
            coord_dof,
            locked: opts.locked.clone(),
            stops: opts.stops,
            q: q.clone(),
            qdot: vec![0.0; nc],
            stop_torque: vec![0.0; nc],
            dt: opts.dt,
            gravity: if opts.gravity { model.gravity } else { Vector3::zeros() },
        };
        plant.set_state(&q, qdot0);
        Ok(plant)
    }

    /// Put the plant at coordinates `q` and speeds `qdot` (locked coordinates keep their value).
    pub fn set_state(&mut self, q: &[f64], qdot: &[f64]) {
        for d in &self.dofs {
            let (mb, _) = self.world.multibody_joints.get_mut(d.handle).expect("plant joint");
            mb.damping_mut().fill(0.0);
            mb.forward_kinematics(&self.world.bodies, false);
        }
        for d in &self.dofs {
            let (mb, link_id) = self.world.multibody_joints.get_mut(d.handle).expect("plant joint");
            let link = mb.link(link_id).expect("link");
            let current = link.joint().coords()[3];
            let at = link.assembly_id();
            let mut disp = vec![0.0; mb.ndofs()];
            disp[at] = q[d.coordinate] - current;
            mb.apply_displacements(&disp);
            mb.generalized_velocity_mut()[at] = qdot[d.coordinate];
            mb.forward_kinematics(&self.world.bodies, false);
            mb.update_rigid_bodies(&mut self.world.bodies, true);
        }
        self.read_state();
    }

    fn read_state(&mut self) {
        for d in &self.dofs {
            let (mb, link_id) = self.world.multibody_joints.get(d.handle).expect("plant joint");
            let link = mb.link(link_id).expect("link");
            self.q[d.coordinate] = link.joint().coords()[3];
            self.qdot[d.coordinate] = mb.joint_velocity(link)[0];
        }
        for (c, l) in self.locked.iter().enumerate() {
            if let Some(v) = l {
                self.q[c] = *v;
                self.qdot[c] = 0.0;
            }
        }
    }

    /// Coordinates (rad), locked ones at their locked value.
    pub fn q(&self) -> &[f64] {
        &self.q
    }

    /// Coordinate speeds (rad/s).
    pub fn qdot(&self) -> &[f64] {
        &self.qdot
    }

    /// Step size (s).
    pub fn dt(&self) -> f64 {
        self.dt
    }

    /// Whether coordinate `c` is free (a multibody degree of freedom).
    pub fn is_free(&self, c: usize) -> bool {
        self.coord_dof[c].is_some()
    }

    /// Pose of a link in ground, from rapier's body poses.
    pub fn link_pose(&self, link: usize) -> Isometry3<f64> {
        let rb = &self.world.bodies[self.groups[self.link_group[link]]];
        pose_from_rapier(rb.position()) * self.link_in_group[link]
    }

    /// Clear all applied forces and torques (call before applying this step's loads).
    pub fn clear_loads(&mut self) {
        for (g, h) in self.groups.iter().enumerate() {
            if self.group_dynamic[g] {
                let rb = &mut self.world.bodies[*h];
                rb.reset_forces(true);
                rb.reset_torques(true);
            }
        }
    }

    /// Apply a force (N, ground frame) at a point (m, ground frame) of a link.
    #[inline]
    pub fn apply_point_force(&mut self, link: usize, point: &Vector3<f64>, force: &Vector3<f64>) {
        let g = self.link_group[link];
        if self.group_dynamic[g] {
            self.world.bodies[self.groups[g]].add_force_at_point(to_glam(force), to_glam(point), true);
        }
    }

    /// Unit axis of coordinate `c` in ground, and a point on it.
    pub fn joint_axis(&self, c: usize) -> Option<(Vector3<f64>, Vector3<f64>)> {
        let d = self.dofs[self.coord_dof[c]?];
        let x = pose_from_rapier(self.world.bodies[self.groups[d.child_group]].position());
        Some((x.rotation * d.axis_child.into_inner(), x.transform_point(&d.origin_child.into()).coords))
    }

    /// Apply torque τ (N m) about free coordinate `c`: +τ on the child side, −τ on the parent.
    pub fn apply_joint_torque(&mut self, c: usize, tau: f64) {
        let Some(k) = self.coord_dof[c] else { return };
        let d = self.dofs[k];
        let (axis, _) = self.joint_axis(c).expect("free coordinate");
        let t = to_glam(&(axis * tau));
        self.world.bodies[self.groups[d.child_group]].add_torque(t, true);
        if self.group_dynamic[d.parent_group] {
            self.world.bodies[self.groups[d.parent_group]].add_torque(-t, true);
        }
    }

    /// Torque of the range stops applied in the last step, per coordinate (N m).
    pub fn stop_torques(&self) -> &[f64] {
        &self.stop_torque
    }

    /// Apply the range-stop torques for the current state (called by [`Plant::step`]).
    fn apply_stops(&mut self) {
        let Some(s) = self.stops else { return };
        for k in 0..self.dofs.len() {
            let d = self.dofs[k];
            let (q, w) = (self.q[d.coordinate], self.qdot[d.coordinate]);
            let tau = if q < d.range[0] {
                (s.stiffness * (d.range[0] - q) - s.damping * w).max(0.0)
            } else if q > d.range[1] {
                (s.stiffness * (d.range[1] - q) - s.damping * w).min(0.0)
            } else {
                0.0
            };
            self.stop_torque[d.coordinate] = tau;
            if tau != 0.0 {
                self.apply_joint_torque(d.coordinate, tau);
            }
        }
    }

    /// Advance one step with the loads applied since [`Plant::clear_loads`] (plus range stops).
    pub fn step(&mut self) {
        self.apply_stops();
        self.world.step();
        self.read_state();
    }

    /// Exact hinge dynamics of free coordinate `c` with every other coordinate
    /// held, for the current pose (the reference for tests and for the
    /// dynamometer's computed torque).
    pub fn hinge(&self, c: usize) -> Option<HingeDynamics> {
        let d = self.dofs[self.coord_dof[c]?];
        let x = pose_from_rapier(self.world.bodies[self.groups[d.child_group]].position());
        // Everything below the joint moves with it.
        let mut total = MassProps::zero();
        for (g, m) in self.group_mass.iter().enumerate() {
            if self.is_below_group(g, d.child_group) {
                let xg = pose_from_rapier(self.world.bodies[self.groups[g]].position());
                total = total.combined(&m.transformed(&xg));
            }
        }
        let axis = x.rotation * d.axis_child.into_inner();
        let origin = x.transform_point(&d.origin_child.into()).coords;
        let q = self.q[c];
        let inertia = total.inertia_about(&origin, &axis);
        // Centre of mass at q = 0.
        let r = nalgebra::Rotation3::from_axis_angle(&Unit::new_normalize(axis), -q);
        let com0 = origin + r * (total.com - origin);
        Some(HingeDynamics { inertia, mass: total.mass, origin, axis, com0, gravity: self.gravity })
    }

    fn is_below_group(&self, g: usize, top: usize) -> bool {
        if g == top {
            return true;
        }
        let mut cur = g;
        loop {
            match self.dofs.iter().find(|d| d.child_group == cur) {
                Some(d) if d.parent_group == top => return true,
                Some(d) => cur = d.parent_group,
                None => return false,
            }
        }
    }

    /// rapier's own joint-space inverse inertia diagonal (for cross-checks).
    pub fn rapier_inverse_inertia(&mut self, c: usize) -> Option<f64> {
        let d = self.dofs[self.coord_dof[c]?];
        let (mb, link_id) = self.world.multibody_joints.get_mut(d.handle)?;
        let at = mb.link(link_id)?.assembly_id();
        Some(mb.dof_inverse_inertia(&self.world.bodies)[at])
    }
}

/// Links grouped into rigid bodies: links joined by fixed joints or locked
/// coordinates move as one group; every free revolute joint starts a new one.
struct Grouping {
    link_group: Vec<usize>,
    /// Each link's pose in its group's frame.
    link_in_group: Vec<Isometry3<f64>>,
    /// The link whose frame is the group's.
    group_top: Vec<usize>,
    group_dynamic: Vec<bool>,
    /// The free joints between groups.
    free_joints: Vec<FreeJoint>,
}

/// A revolute joint with a free coordinate, between two groups.
struct FreeJoint {
    joint: usize,
    coordinate: usize,
    parent_group: usize,
    child_group: usize,
}

impl Grouping {
    /// Group `model`'s links at coordinates `q` with the `locked` coordinates.
    fn of(model: &Model, locked: &[Option<f64>], q: &[f64]) -> Self {
        let nl = model.links.len();
        let mut g = Grouping { link_group: vec![0usize; nl], link_in_group: vec![Isometry3::identity(); nl], group_top: vec![0usize], group_dynamic: vec![false], free_joints: Vec::new() };
        for (ji, j) in model.joints.iter().enumerate() {
            let rigid = match j.kind {
                JointKind::Fixed => true,
                JointKind::Revolute { coordinate, .. } => locked[coordinate].is_some(),
            };
            if rigid {
                g.link_group[j.child] = g.link_group[j.parent];
                g.link_in_group[j.child] = g.link_in_group[j.parent] * joint_transform(j.origin, j.kind, q);
            } else {
                let k = g.group_top.len();
                g.group_top.push(j.child);
                g.group_dynamic.push(true);
                g.link_group[j.child] = k;
                g.link_in_group[j.child] = Isometry3::identity();
                if let JointKind::Revolute { coordinate, .. } = j.kind {
                    g.free_joints.push(FreeJoint { joint: ji, coordinate, parent_group: g.link_group[j.parent], child_group: k });
                }
            }
        }
        g
    }

    /// Mass of each group in its frame (links and attachments); a group free to move must have mass.
    fn masses(&self, model: &Model, opts: &PlantOptions) -> Result<Vec<MassProps>> {
        let mut group_mass = vec![MassProps::zero(); self.group_top.len()];
        for (l, link) in model.links.iter().enumerate() {
            let mp = MassProps { mass: link.mass, com: link.com, inertia: link.inertia }.transformed(&self.link_in_group[l]);
            group_mass[self.link_group[l]] = group_mass[self.link_group[l]].combined(&mp);
        }
        for (l, mp) in &opts.attachments {
            group_mass[self.link_group[*l]] = group_mass[self.link_group[*l]].combined(&mp.transformed(&self.link_in_group[*l]));
        }
        for (g, d) in self.group_dynamic.iter().enumerate() {
            if *d && group_mass[g].mass <= 0.0 {
                return Err(Error::invalid(
                    "<plant>",
                    format!("link `{}`", model.links[self.group_top[g]].name),
                    "a link free to move has no mass",
                    "give it mass and inertia in the URDF or lock its coordinate",
                ));
            }
        }
        Ok(group_mass)
    }

    /// A rapier body per group at its link's world pose: dynamic with the group's mass, or fixed.
    fn insert_bodies(&self, world: &mut PhysicsWorld, group_mass: &[MassProps], poses: &LinkPoses) -> Vec<RigidBodyHandle> {
        let mut groups = Vec::new();
        for (g, top) in self.group_top.iter().enumerate() {
            let pose = pose_to_rapier(&poses.world[*top]);
            let rb = if self.group_dynamic[g] {
                let m = &group_mass[g];
                RigidBodyBuilder::dynamic().pose(pose).additional_mass_properties(MassProperties::with_inertia_matrix(to_glam(&m.com), m.mass, mat_to_glam(&m.inertia))).can_sleep(false).build()
            } else {
                RigidBodyBuilder::fixed().pose(pose).build()
            };
            let h = world.bodies.insert(rb);
            // Mass properties are otherwise only computed inside the first step.
            world.bodies[h].recompute_mass_properties_from_colliders(&world.colliders);
            groups.push(h);
        }
        groups
    }

    /// A multibody revolute joint per free coordinate (rapier's joint axis x
    /// turned onto the URDF axis); returns the DOFs and each coordinate's DOF.
    fn insert_joints(&self, world: &mut PhysicsWorld, groups: &[RigidBodyHandle], model: &Model) -> Result<(Vec<Dof>, Vec<Option<usize>>)> {
        let mut dofs = Vec::new();
        let mut coord_dof = vec![None; model.coordinates.len()];
        for p in &self.free_joints {
            let j = &model.joints[p.joint];
            let JointKind::Revolute { axis, .. } = j.kind else { unreachable!() };
            let arc = UnitQuaternion::rotation_between(&Vector3::x(), &axis).unwrap_or_else(|| UnitQuaternion::from_axis_angle(&Vector3::z_axis(), std::f64::consts::PI));
            let frame1 = self.link_in_group[j.parent] * j.origin * Isometry3::from_parts(Default::default(), arc);
            let frame2 = Isometry3::from_parts(Default::default(), arc);
            let joint = GenericJointBuilder::new(JointAxesMask::LOCKED_REVOLUTE_AXES).local_frame1(pose_to_rapier(&frame1)).local_frame2(pose_to_rapier(&frame2)).contacts_enabled(false).build();
            let handle = world
                .multibody_joints
                .insert(groups[p.parent_group], groups[p.child_group], joint, true)
                .ok_or_else(|| Error::invalid("<plant>", format!("joint `{}`", j.name), "rapier refused the multibody joint", "the joint tree must not form loops"))?;
            coord_dof[p.coordinate] = Some(dofs.len());
            dofs.push(Dof {
                coordinate: p.coordinate,
                handle,
                parent_group: p.parent_group,
                child_group: p.child_group,
                axis_child: axis,
                origin_child: Vector3::zeros(),
                range: model.coordinates[p.coordinate].range,
            });
        }
        Ok((dofs, coord_dof))
    }
}
