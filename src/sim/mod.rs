//! The simulation loop. One step is a fixed sequence of named stages (as
//! MuJoCo's `mj_step`):
//!
//! 1. `excitation` — the controller maps (t, state) to excitations u_n;
//! 2. `activation` — u_n → a_{n+1} through each MTC's pipeline: the `delay`
//!    effect, the activation dynamics, then fatigue, potentiation and
//!    length-dependent activation ([`crate::muscle::unit`]);
//! 3. `geometry` — pose (q_n, q̇_n) → MTC lengths L_n, speeds v_n, lever arms r_n, paths;
//! 4. `contraction` — each MTC state advanced over the step with its
//!    integrator, driven by L(t) = L_n + v_n (t − t_n) and a(t) from a_n to a_{n+1};
//!    the `history` effect's F_mod added; the force applied over the step is
//!    the trapezoidal mean of the forces at the step's start and end;
//! 5. `actuation` — the forces enter rapier as point forces along the paths at q_n;
//! 6. `machine` — the dynamometer's torque for the step (exact, computed torque);
//! 7. `integrate` — one rapier step (symplectic Euler, `substeps` substeps);
//! 8. `record` — every `record_every` steps a row is appended to the result.
//!
//! Coupling: explicit and partitioned (muscles first, then the rigid body),
//! first order in the rigid body's step; the muscle's own integration is
//! second order. brachium's stages allocate nothing (tested); rapier 0.36's
//! step allocates a few small buffers of its own.

pub mod ergometer;
pub mod result;

pub use result::TrialResult;

use crate::control::{Controller, Observation};
use crate::error::{Error, Result};
use crate::geometry::GeometryState;
use crate::model::Model;
use crate::muscle::{self, ActivationDynamics, MtcOutput, MtcUnit, UnitState};
use crate::plant::{HingeDynamics, MassProps, Plant, PlantOptions, RangeStops};
use crate::protocol::Dynamometer;

/// Node spacing of the tabulated geometry (rad): 0.5°.
pub const TABLE_STEP: f64 = 0.5 * std::f64::consts::PI / 180.0;

/// How a simulation is set up.
#[derive(Debug, Clone)]
pub struct SimOptions {
    /// Step (s).
    pub dt: f64,
    /// rapier substeps per step.
    pub substeps: usize,
    /// Shoulder locked at this angle (rad), or free when None.
    pub shoulder: Option<f64>,
    /// Gravity on.
    pub gravity: bool,
    /// Record every n-th step.
    pub record_every: usize,
    /// Contraction model for every MTC instead of the model file's.
    pub muscle_model: Option<String>,
    /// MTCs that exert no force.
    pub exclude: Vec<String>,
    /// Elbow speed at the start of the trial (rad/s); muscles start in equilibrium at it.
    pub initial_speed: f64,
    /// A prebuilt geometry table to use (must match the locked coordinates).
    pub table: Option<std::sync::Arc<crate::geometry::JointTable>>,
}

impl Default for SimOptions {
    /// 0.5 ms steps, 1 substep, shoulder locked at 0, gravity, every step recorded.
    fn default() -> Self {
        SimOptions { dt: 0.5e-3, substeps: 1, shoulder: Some(0.0), gravity: true, record_every: 1, muscle_model: None, exclude: Vec::new(), initial_speed: 0.0, table: None }
    }
}

/// Per-MTC state of the muscle stage.
#[derive(Debug, Clone, Default)]
pub struct MtcState {
    /// Excitation in the last step.
    pub excitation: f64,
    /// Activation the contraction model used (after the effects).
    pub activation: f64,
    /// Contraction state (fibre length or normalised tendon force).
    pub x: f64,
    /// Outputs at the end of the last step.
    pub out: MtcOutput,
    /// Force applied to the plant in the last step (N).
    pub applied_force: f64,
    /// The muscle pipeline's full state (activation dynamics, effects).
    pub unit: UnitState,
}

/// A running simulation of one trial.
pub struct Simulation<'m> {
    /// The model.
    pub model: &'m Model,
    /// Options.
    pub opts: SimOptions,
    /// The muscles.
    pub units: Vec<MtcUnit>,
    /// The rigid-body plant.
    pub plant: Plant,
    /// Geometry stage state.
    pub geometry: GeometryState,
    /// The dynamometer, if any.
    pub dyno: Option<Dynamometer>,
    /// MTC states.
    pub mtc: Vec<MtcState>,
    /// Time (s) at the start of the next step.
    pub t: f64,
    /// Steps taken.
    pub steps: u64,
    /// Index of the elbow coordinate.
    pub elbow: usize,
    excluded: Vec<bool>,
    need: Vec<bool>,
    hinge: Option<HingeDynamics>,
    u: Vec<f64>,
    act: Vec<f64>,
    force: Vec<f64>,
    length: Vec<f64>,
    /// Machine torque on the arm in the last step (N m).
    pub machine_torque: f64,
    /// Net MTC torque about the elbow in the last step (N m).
    pub mtc_torque: f64,
    /// Gravity torque about the elbow at the start of the last step (N m).
    pub last_gravity: f64,
}

impl<'m> Simulation<'m> {
    /// Set up a trial: plant at elbow angle `elbow0` (rad) at rest, muscles in
    /// equilibrium with the excitation the controller gives at t = 0.
    pub fn new(model: &'m Model, opts: SimOptions, dyno: Option<Dynamometer>, elbow0: f64, ctl: &mut dyn Controller) -> Result<Self> {
        let elbow = model.elbow_coordinate();
        let nc = model.coordinates.len();
        let mut popts = PlantOptions::new(model);
        popts.dt = opts.dt;
        popts.substeps = opts.substeps;
        popts.gravity = opts.gravity;
        for (c, coord) in model.coordinates.iter().enumerate() {
            if c != elbow {
                popts.locked[c] = match (Some(c) == model.shoulder_coordinate(), opts.shoulder) {
                    (true, Some(a)) => Some(a),
                    (true, None) => None,
                    _ => Some(coord.default_value),
                };
            }
        }
        if let Some(d) = &dyno {
            if model.shoulder_coordinate().is_some() && opts.shoulder.is_none() {
                return Err(Error::invalid("<trial>", "shoulder", "a dynamometer trial needs the shoulder locked", "set the shoulder angle of the trial"));
            }
            let s = &d.settings;
            // The machine's own stops replace the plant's.
            popts.stops = None;
            if s.lever_mass > 0.0 || s.lever_inertia > 0.0 {
                let forearm = model.joints[model.coordinates[elbow].joint].child;
                let link = &model.links[forearm];
                let along = if link.com.norm() > 0.0 { link.com.normalize() } else { -nalgebra::Vector3::y() };
                let crate::model::JointKind::Revolute { axis, .. } = model.joints[model.coordinates[elbow].joint].kind else { unreachable!() };
                let a = axis.into_inner();
                popts.attachments.push((forearm, MassProps { mass: s.lever_mass, com: along * s.lever_com_m, inertia: a * a.transpose() * s.lever_inertia }));
            }
        } else {
            popts.stops = Some(RangeStops::default());
        }
        let mut q = model.default_pose();
        if let (Some(s), Some(a)) = (model.shoulder_coordinate(), opts.shoulder) {
            q[s] = a;
        }
        q[elbow] = elbow0;
        let range = model.coordinates[elbow].range;
        if elbow0 < range[0] - 1e-9 || elbow0 > range[1] + 1e-9 {
            return Err(Error::invalid(
                "<trial>",
                "elbow angle",
                format!("{:.1}° is outside the elbow range {:.1}°–{:.1}°", elbow0.to_degrees(), range[0].to_degrees(), range[1].to_degrees()),
                "choose angles inside the model's range",
            ));
        }
        let mut qdot0 = vec![0.0; nc];
        qdot0[elbow] = opts.initial_speed;
        let plant = Plant::new(model, &popts, &q, &qdot0)?;
        let units = muscle::build(model, opts.muscle_model.as_deref(), opts.dt)?;
        let mut excluded = vec![false; model.mtcs.len()];
        for name in &opts.exclude {
            let k = model
                .mtc_index(name)
                .ok_or_else(|| Error::invalid("<cli --exclude>", name.clone(), "no such MTC", format!("use one of {}", model.mtcs.iter().map(|m| m.name.as_str()).collect::<Vec<_>>().join(", "))))?;
            excluded[k] = true;
        }
        let need: Vec<bool> = (0..nc).map(|c| plant.is_free(c)).collect();
        let hinge = plant.hinge(elbow);
        let n = model.mtcs.len();
        let mut geometry = GeometryState::new(model);
        if (0..nc).filter(|c| plant.is_free(*c)).count() == 1 {
            // One free coordinate: tabulated geometry (exact at 0.5° nodes).
            let matches = |t: &crate::geometry::JointTable| t.coordinate == elbow && t.base.iter().zip(plant.q()).enumerate().all(|(c, (a, b))| c == elbow || a == b);
            match opts.table.as_ref().filter(|t| matches(t)) {
                Some(t) => geometry.table = Some(t.clone()),
                None => {
                    // Paths the table cannot represent use the exact geometry.
                    if let Ok(t) = crate::geometry::table_cache::build_cached(model, plant.q(), elbow, range, TABLE_STEP) {
                        geometry.table = Some(std::sync::Arc::new(t));
                    }
                }
            }
        }
        let mut sim = Simulation {
            model,
            opts,
            units,
            plant,
            geometry,
            dyno,
            mtc: vec![MtcState::default(); n],
            t: 0.0,
            steps: 0,
            elbow,
            excluded,
            need,
            hinge,
            u: vec![0.0; n],
            act: vec![0.0; n],
            force: vec![0.0; n],
            length: vec![0.0; n],
            machine_torque: 0.0,
            mtc_torque: 0.0,
            last_gravity: 0.0,
        };
        sim.initialise(ctl)?;
        Ok(sim)
    }

    fn initialise(&mut self, ctl: &mut dyn Controller) -> Result<()> {
        let (q, qd) = (self.plant.q().to_vec(), self.plant.qdot().to_vec());
        self.geometry.update(self.model, &q, &qd, &self.need);
        for k in 0..self.mtc.len() {
            self.length[k] = self.geometry.mtcs[k].length;
        }
        let obs = Observation { t: 0.0, q: &q, qdot: &qd, elbow: self.elbow, activation: &self.act, force: &self.force, mtc_length: &self.length };
        ctl.excitations(&obs, &mut self.u);
        let direct = ctl.sets_activation();
        for (k, unit) in self.units.iter_mut().enumerate() {
            if direct {
                unit.activation = ActivationDynamics::Direct;
            }
            let g = &self.geometry.mtcs[k];
            let st = unit.start(self.u[k], g.length, g.speed, self.opts.dt).map_err(|e| Error::Numerical { context: format!("MTC {}", self.model.mtcs[k].name), message: e.to_string() })?;
            let applied = if self.excluded[k] { 0.0 } else { st.out.force };
            self.act[k] = st.effective_activation;
            self.force[k] = st.out.force;
            self.mtc[k] = MtcState { excitation: self.u[k], activation: st.effective_activation, x: st.x, out: st.out, applied_force: applied, unit: st };
        }
        self.mtc_torque = (0..self.mtc.len()).map(|k| self.mtc[k].applied_force * self.geometry.mtcs[k].lever_arms[self.elbow]).sum();
        self.last_gravity = self.gravity_torque();
        Ok(())
    }

    /// One step through the stages (see the module documentation).
    pub fn step(&mut self, ctl: &mut dyn Controller) {
        let dt = self.opts.dt;
        let model = self.model;
        // 1. excitation
        {
            let obs = Observation { t: self.t, q: self.plant.q(), qdot: self.plant.qdot(), elbow: self.elbow, activation: &self.act, force: &self.force, mtc_length: &self.length };
            ctl.excitations(&obs, &mut self.u);
        }
        // 3. geometry (before 2: the activation stage only needs u)
        self.geometry.update(model, self.plant.q(), self.plant.qdot(), &self.need);
        let mut mtc_torque = 0.0;
        for k in 0..self.mtc.len() {
            let unit = &self.units[k];
            let st = &mut self.mtc[k];
            // 2. activation, 4. contraction (the unit's stages: delay, activation,
            // effects on activation, contraction, history)
            let g = &self.geometry.mtcs[k];
            let f0 = unit.force_at(&st.unit, g.length, g.speed);
            let out = unit.advance(&mut st.unit, self.u[k], g.length, g.speed, g.length + g.speed * dt, g.speed, dt);
            st.excitation = self.u[k];
            st.activation = st.unit.effective_activation;
            st.x = st.unit.x;
            st.out = out;
            st.applied_force = if self.excluded[k] { 0.0 } else { 0.5 * (f0 + out.force) };
            let a1 = st.activation;
            mtc_torque += g.lever_arms[self.elbow] * st.applied_force;
            self.act[k] = a1;
            self.force[k] = out.force;
            self.length[k] = g.length;
        }
        // 5. actuation
        self.plant.clear_loads();
        for k in 0..self.mtc.len() {
            let f = self.mtc[k].applied_force;
            match &self.geometry.table {
                Some(table) => {
                    let q = self.plant.q()[self.elbow];
                    if let Some((distal, proximal, p, d)) = table.line(k, q) {
                        let x = self.plant.link_pose(distal);
                        let (pw, dw) = (x.transform_point(&p.into()).coords, x.rotation * d);
                        self.plant.apply_line_tension(distal, proximal, &pw, &dw, f);
                    }
                }
                None => self.plant.apply_path_tension(&self.geometry.paths[k], f),
            }
        }
        // 6. machine
        self.mtc_torque = mtc_torque;
        self.machine_torque = 0.0;
        self.last_gravity = self.gravity_torque();
        if let (Some(dyno), Some(h)) = (self.dyno.as_mut(), self.hinge.as_ref()) {
            let (q, w) = (self.plant.q()[self.elbow], self.plant.qdot()[self.elbow]);
            let other = self.last_gravity + mtc_torque;
            let _ = h;
            let inertia = self.hinge.as_ref().map(|h| h.inertia).unwrap_or(1.0);
            let m = dyno.step(self.t, dt, q, w, inertia, other);
            self.machine_torque = m.torque_on_arm;
            self.plant.apply_joint_torque(self.elbow, m.torque_on_arm);
        }
        // 7. integrate
        self.plant.step();
        self.t = (self.steps + 1) as f64 * dt;
        self.steps += 1;
    }

    /// Gravity torque about the elbow at the current pose (N m), limb and lever.
    pub fn gravity_torque(&self) -> f64 {
        self.hinge.as_ref().map(|h| h.gravity_torque(self.plant.q()[self.elbow])).unwrap_or(0.0)
    }

    /// The elbow's hinge dynamics (inertia about the axis, gravity), shoulder locked.
    pub fn hinge(&self) -> Option<&HingeDynamics> {
        self.hinge.as_ref()
    }

    /// Torque the subject exerts on the dynamometer (N m, flexion positive),
    /// gravity-corrected if the machine is set so.
    pub fn dynamometer_torque(&self) -> f64 {
        let corrected = self.dyno.as_ref().map(|d| d.settings.gravity_correction).unwrap_or(false);
        -self.machine_torque - if corrected { self.last_gravity } else { 0.0 }
    }

    /// Run for `duration` seconds, recording into `result`.
    pub fn run(&mut self, duration: f64, ctl: &mut dyn Controller, result: &mut TrialResult) {
        let n = (duration / self.opts.dt).round() as u64;
        result.reserve((n / self.opts.record_every as u64 + 2) as usize);
        result.push_from(self);
        for _ in 0..n {
            self.step(ctl);
            if self.steps.is_multiple_of(self.opts.record_every as u64) {
                result.push_from(self);
            }
        }
    }
}
