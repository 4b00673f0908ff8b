//! The simulation loop. One step is a fixed sequence of named stages, each
//! a method of [`Simulation`] called in this order from [`Simulation::step`]
//! (as MuJoCo's `mj_step`):
//!
//! 1. [`excitation`](Simulation::excitation_stage) — the controller maps (t, state) to excitations u_n;
//! 2. [`geometry`](Simulation::geometry_stage) — pose (q_n, q̇_n) → MTC lengths L_n, speeds v_n, lever arms r_n, paths;
//! 3. [`muscles`](Simulation::muscle_stage) — each MTC's pipeline ([`crate::muscle::unit`])
//!    over the step: the `delay` effect, the activation dynamics u_n → a_{n+1},
//!    fatigue, potentiation and length-dependent activation, then the
//!    contraction state advanced by its integrator, driven by L(t) = L_n + v_n (t − t_n)
//!    and a(t) from a_n to a_{n+1}, and the `history` effect's F_mod added;
//!    the force applied over the step is the trapezoidal mean of the forces
//!    at the step's start and end;
//! 4. [`actuation`](Simulation::actuation_stage) — the forces enter rapier as point forces along the paths at q_n;
//! 5. [`machine`](Simulation::machine_stage) — the dynamometer's torque for the step (exact, computed torque);
//! 6. [`integrate`](Simulation::integrate_stage) — one rapier step (symplectic Euler, `substeps` substeps);
//! 7. record — [`Simulation::run`] appends a row every `record_every` steps.
//!
//! Coupling ([`Coupling`]): [`Coupling::Trapezoidal`] runs the stages in
//! that order, explicit and partitioned (muscles first, then the rigid body),
//! first order in the rigid body's step. [`Coupling::Leapfrog`] reorders them
//! into a Störmer–Verlet scheme (Hairer, Lubich & Wanner 2003, *Geometric
//! numerical integration of the Störmer–Verlet method*, Acta Numerica 12, eq
//! 1.5): rapier's symplectic Euler step is read as the kick–drift of the
//! staggered scheme, its speed as the half-step speed q̇_{n+½}; the muscles'
//! force at t_n kicks the arm at q_n, and after the drift they are advanced
//! over [t_n, t_{n+1}] between the two poses now known, q_n and q_{n+1}, the
//! controller's excitation held over the step: excitation → actuation →
//! machine (computed at the end of the step before) → integrate → geometry
//! → muscles → machine for the next step. It is second order, at the same
//! cost per step. The muscle's own integration is second order in both.
//! brachium's stages allocate nothing (tested); rapier 0.36's step
//! allocates a few small buffers of its own.

pub mod ergometer;
pub mod result;

pub use result::TrialResult;

use crate::control::{Controller, Observation};
use crate::error::{Error, Result};
use crate::geometry::GeometryState;
use crate::model::Model;
use crate::muscle::{self, ActivationDynamics, MtcUnit, UnitState};
use crate::plant::{HingeDynamics, MassProps, Plant, PlantOptions, RangeStops};
use crate::protocol::{Dynamometer, DynamometerSettings};

pub use crate::geometry::table::TABLE_STEP;
pub use crate::plant::Coupling;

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
    pub muscle_model: Option<crate::model::ContractionModel>,
    /// MTCs that exert no force.
    pub exclude: Vec<String>,
    /// Elbow speed at the start of the trial (rad/s); muscles start in equilibrium at it.
    pub initial_speed: f64,
    /// A prebuilt geometry table to use (must match the locked coordinates).
    pub table: Option<std::sync::Arc<crate::geometry::JointTable>>,
    /// How the muscles and the rigid body are coupled within a step.
    pub coupling: Coupling,
}

impl SimOptions {
    /// The fastest set-up that keeps a free movement under steady excitations
    /// within 0.1° of the converged trajectory: [`Coupling::Leapfrog`] at 5 ms
    /// steps, 0.027° and 0.099° on the smooth movements of
    /// `examples/step_convergence.rs` (10 ms gives 0.10 and 0.35°), 0.110° on
    /// the one that runs into the range stop (the stop's switch caps every
    /// scheme at order 1). Excitations changing every 10 ms need 2.5 ms for
    /// 0.1° (0.068°; 0.253° at 5 ms). Otherwise as [`SimOptions::default`].
    pub fn fast() -> Self {
        SimOptions { dt: 5e-3, coupling: Coupling::Leapfrog, ..Default::default() }
    }
}

impl Default for SimOptions {
    /// 0.5 ms steps, 1 substep, shoulder locked at 0, gravity, every step
    /// recorded, trapezoidal coupling.
    fn default() -> Self {
        SimOptions {
            dt: 0.5e-3,
            substeps: 1,
            shoulder: Some(0.0),
            gravity: true,
            record_every: 1,
            muscle_model: None,
            exclude: Vec::new(),
            initial_speed: 0.0,
            table: None,
            coupling: Coupling::Trapezoidal,
        }
    }
}

/// Per-MTC state of the muscle stage.
#[derive(Debug, Clone, Default)]
pub struct MtcState {
    /// Force applied to the plant in the last step (N): the trapezoidal mean,
    /// or with [`Coupling::Leapfrog`] the force at `t` the next step applies; 0 for an excluded MTC.
    pub applied_force: f64,
    /// MTC lengthening speed from the last geometry stage (m/s): with
    /// [`Coupling::Leapfrog`] the speed at `t`, where its next muscle stage starts.
    pub speed: f64,
    /// The muscle pipeline's state (excitation, activation dynamics, effects,
    /// contraction state and outputs at the end of the last step).
    pub unit: UnitState,
}

/// The controller's view of the muscles, as contiguous per-MTC slices (an
/// [`Observation`] borrows them), and the buffer it writes excitations into.
#[derive(Debug, Clone)]
struct ControllerView {
    u: Vec<f64>,
    activation: Vec<f64>,
    force: Vec<f64>,
    length: Vec<f64>,
}

impl ControllerView {
    fn new(n: usize) -> Self {
        ControllerView { u: vec![0.0; n], activation: vec![0.0; n], force: vec![0.0; n], length: vec![0.0; n] }
    }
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
    view: ControllerView,
    /// Machine torque on the arm in the last step (N m).
    pub machine_torque: f64,
    /// Net MTC torque about the elbow in the last step (N m).
    pub mtc_torque: f64,
    /// Gravity torque about the elbow (N m) at the pose the machine torque was
    /// computed for: the last step's start, or with [`Coupling::Leapfrog`] `t`.
    pub last_gravity: f64,
    /// With [`Coupling::Leapfrog`], the coordinate speeds at `t` (rad/s),
    /// extrapolated from the plant's half-step speeds (see [`Simulation::qdot`]).
    speed: Vec<f64>,
    /// With [`Coupling::Leapfrog`], the plant's speeds before the last step, q̇_{n−½}.
    half_speed: Vec<f64>,
}

impl<'m> Simulation<'m> {
    /// Set up a trial: plant at elbow angle `elbow0` (rad) at rest, muscles in
    /// equilibrium with the excitation the controller gives at t = 0.
    pub fn new(model: &'m Model, opts: SimOptions, dyno: Option<Dynamometer>, elbow0: f64, ctl: &mut dyn Controller) -> Result<Self> {
        let elbow = model.elbow_coordinate();
        let nc = model.coordinates.len();
        let popts = plant_options(model, &opts, dyno.as_ref().map(|d| &d.settings))?;
        let (q, qdot0) = start_pose(model, &opts, elbow0)?;
        let plant = Plant::new(model, &popts, &q, &qdot0)?;
        let units = muscle::build(model, opts.muscle_model, opts.dt)?;
        let excluded = excluded_mtcs(model, &opts.exclude)?;
        let need: Vec<bool> = (0..nc).map(|c| plant.is_free(c)).collect();
        let hinge = plant.hinge(elbow);
        let n = model.mtcs.len();
        let geometry = geometry_state(model, &plant, opts.table.as_ref(), elbow);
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
            view: ControllerView::new(n),
            machine_torque: 0.0,
            mtc_torque: 0.0,
            last_gravity: 0.0,
            speed: qdot0.clone(),
            half_speed: qdot0.clone(),
        };
        sim.initialise(ctl)?;
        if sim.opts.coupling == Coupling::Leapfrog {
            sim.stagger_start();
        }
        Ok(sim)
    }

    fn observation(&self) -> Observation<'_> {
        let v = &self.view;
        Observation { t: self.t, q: self.plant.q(), qdot: self.qdot(), elbow: self.elbow, activation: &v.activation, force: &v.force, mtc_length: &v.length }
    }

    /// The muscles in equilibrium with the controller's excitations at t = 0.
    fn initialise(&mut self, ctl: &mut dyn Controller) -> Result<()> {
        self.geometry_stage();
        for k in 0..self.mtc.len() {
            self.view.length[k] = self.geometry.mtcs[k].length;
        }
        self.excitation_stage(ctl);
        let direct = ctl.sets_activation();
        for (k, unit) in self.units.iter_mut().enumerate() {
            if direct {
                unit.activation = ActivationDynamics::Direct;
            }
            let g = &self.geometry.mtcs[k];
            let st = unit.start(self.view.u[k], g.length, g.speed, self.opts.dt).map_err(|e| Error::Numerical { context: format!("MTC {}", self.model.mtcs[k].name), message: e.to_string() })?;
            let applied = if self.excluded[k] { 0.0 } else { st.out.force };
            self.view.activation[k] = st.effective_activation;
            self.view.force[k] = st.out.force;
            self.mtc[k] = MtcState { applied_force: applied, speed: g.speed, unit: st };
        }
        self.mtc_torque = (0..self.mtc.len()).map(|k| self.mtc[k].applied_force * self.geometry.mtcs[k].lever_arms[self.elbow]).sum();
        self.last_gravity = self.gravity_torque();
        Ok(())
    }

    /// Coordinate speeds at the current time `t` (rad/s): the plant's, or
    /// with [`Coupling::Leapfrog`] extrapolated from its half-step speeds.
    pub fn qdot(&self) -> &[f64] {
        speeds_at_t(self.opts.coupling, &self.plant, &self.speed)
    }

    /// One step through the stages (see the module documentation).
    pub fn step(&mut self, ctl: &mut dyn Controller) {
        match self.opts.coupling {
            Coupling::Trapezoidal => {
                self.excitation_stage(ctl);
                self.geometry_stage();
                self.muscle_stage();
                self.actuation_stage();
                self.machine_stage();
                self.integrate_stage();
            }
            Coupling::Leapfrog => {
                self.excitation_stage(ctl);
                self.actuation_stage();
                self.apply_machine_torque();
                self.integrate_stage();
                self.geometry_stage();
                self.muscle_stage();
                self.machine_torque_for_step();
            }
        }
    }

    /// Start the staggered scheme: the plant's speed becomes q̇_{−½} =
    /// q̇_0 − ½ h q̈_0, so that the first step's kick gives q̇_{½} = q̇_0 + ½ h q̈_0
    /// (Hairer, Lubich & Wanner 2003, eq 1.5's starting half kick). q̈_0 is
    /// rapier's own, from a trial step under the start's muscle forces,
    /// gravity and stops, plus the dynamometer's torque at the start over the
    /// elbow's inertia (from a copy of the machine, so its own state is
    /// untouched): a held lever gets no half kick, a free or isotonic one its
    /// own.
    fn stagger_start(&mut self) {
        let (q0, v0) = (self.plant.q().to_vec(), self.plant.qdot().to_vec());
        let machine = match (self.dyno.clone(), self.hinge.as_ref()) {
            (Some(mut dyno), Some(h)) => {
                let other = self.gravity_torque() + self.mtc_torque;
                dyno.step(self.t, self.opts.dt, q0[self.elbow], v0[self.elbow], h.inertia, other).torque_on_arm / h.inertia
            }
            _ => 0.0,
        };
        self.actuation_stage();
        self.plant.step();
        let mut back: Vec<f64> = v0.iter().zip(self.plant.qdot()).map(|(v, v1)| v - 0.5 * (v1 - v)).collect();
        back[self.elbow] -= 0.5 * self.opts.dt * machine;
        self.plant.set_state(&q0, &back);
        self.half_speed.copy_from_slice(self.plant.qdot());
        self.machine_torque_for_step();
    }

    /// Stage 1: the controller's excitations from the time and state.
    fn excitation_stage(&mut self, ctl: &mut dyn Controller) {
        let mut u = std::mem::take(&mut self.view.u);
        ctl.excitations(&self.observation(), &mut u);
        self.view.u = u;
    }

    /// Stage 2: MTC lengths, speeds, lever arms and paths at the current pose.
    fn geometry_stage(&mut self) {
        let qdot = speeds_at_t(self.opts.coupling, &self.plant, &self.speed);
        self.geometry.update(self.model, self.plant.q(), qdot, &self.need);
    }

    /// Stage 3: every MTC's pipeline over the step (delay, activation,
    /// effects on activation, contraction, history). Trapezoidal: from the
    /// geometry at q_n along L_n + v_n (t − t_n), the applied force the mean
    /// of the step's start and end forces. Leapfrog, after the drift: over the
    /// step just taken, from the length and speed the MTC had at t_n
    /// (`view.length`, `MtcState::speed`) to the geometry at q_{n+1}, the
    /// controller's excitation u_n held over the step (so excitations that
    /// switch at step boundaries keep the second order); the force applied in
    /// the next step is the force at its end.
    fn muscle_stage(&mut self) {
        let dt = self.opts.dt;
        let leapfrog = self.opts.coupling == Coupling::Leapfrog;
        let mut mtc_torque = 0.0;
        for k in 0..self.mtc.len() {
            let unit = &self.units[k];
            let st = &mut self.mtc[k];
            let g = &self.geometry.mtcs[k];
            let (applied, out) = if leapfrog {
                let out = unit.advance_held(&mut st.unit, self.view.u[k], self.view.length[k], st.speed, g.length, g.speed, dt);
                (out.force, out)
            } else {
                let f0 = unit.force_at(&st.unit, g.length, g.speed);
                let out = unit.advance(&mut st.unit, self.view.u[k], g.length, g.speed, g.length + g.speed * dt, g.speed, dt);
                (0.5 * (f0 + out.force), out)
            };
            st.applied_force = if self.excluded[k] { 0.0 } else { applied };
            st.speed = g.speed;
            mtc_torque += g.lever_arms[self.elbow] * st.applied_force;
            self.view.activation[k] = st.unit.effective_activation;
            self.view.force[k] = out.force;
            self.view.length[k] = g.length;
        }
        self.mtc_torque = mtc_torque;
    }

    /// Stage 4: the applied forces into rapier, along the tabulated force lines or the paths.
    fn actuation_stage(&mut self) {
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
    }

    /// Stage 5: the dynamometer's torque for the step, from everything else acting on the hinge.
    fn machine_stage(&mut self) {
        self.machine_torque_for_step();
        self.apply_machine_torque();
    }

    /// The dynamometer's torque for this step onto the hinge (nothing without one).
    fn apply_machine_torque(&mut self) {
        if self.dyno.is_some() {
            self.plant.apply_joint_torque(self.elbow, self.machine_torque);
        }
    }

    /// The dynamometer's torque for the step starting at `t` (0 without one),
    /// from the pose, the plant's own speed (the dynamometer sets the speed
    /// rapier's step ends with: q̇_{n+½} with the leapfrog coupling) and every
    /// other torque on the hinge; with [`Coupling::Leapfrog`] it is computed
    /// at the end of the step before, so that it is recorded with the forces
    /// and pose it balances.
    fn machine_torque_for_step(&mut self) {
        self.machine_torque = 0.0;
        self.last_gravity = self.gravity_torque();
        if let (Some(dyno), Some(h)) = (self.dyno.as_mut(), self.hinge.as_ref()) {
            let (q, w) = (self.plant.q()[self.elbow], self.plant.qdot()[self.elbow]);
            let other = self.last_gravity + self.mtc_torque;
            self.machine_torque = dyno.step(self.t, self.opts.dt, q, w, h.inertia, other).torque_on_arm;
        }
    }

    /// Stage 6: one rapier step, and the clock. With [`Coupling::Leapfrog`]
    /// the speeds at t_{n+1} are extrapolated from the half-step speeds,
    /// q̇_{n+1} ≈ (3 q̇_{n+½} − q̇_{n−½})/2 (second order).
    fn integrate_stage(&mut self) {
        self.plant.step();
        if self.opts.coupling == Coupling::Leapfrog {
            for (c, v) in self.plant.qdot().iter().enumerate() {
                self.speed[c] = 1.5 * v - 0.5 * self.half_speed[c];
                self.half_speed[c] = *v;
            }
        }
        self.t = (self.steps + 1) as f64 * self.opts.dt;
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

/// The coordinate speeds at the simulation's time: the plant's own with the
/// trapezoidal coupling, the extrapolated `speed` with the leapfrog (a free
/// function, so the geometry stage can borrow it beside its own state).
fn speeds_at_t<'a>(coupling: Coupling, plant: &'a Plant, speed: &'a [f64]) -> &'a [f64] {
    match coupling {
        Coupling::Trapezoidal => plant.qdot(),
        Coupling::Leapfrog => speed,
    }
}

/// The elbow's hinge dynamics (inertia about the axis, gravity torque) on a
/// dynamometer with `settings`, the elbow starting at `elbow0` (rad): the
/// plant a dynamometer trial runs on, built without muscles or geometry.
pub fn dynamometer_hinge(model: &Model, settings: &DynamometerSettings, dt: f64, elbow0: f64) -> Result<HingeDynamics> {
    let opts = SimOptions { dt, shoulder: Some(settings.shoulder_deg.to_radians()), ..Default::default() };
    let popts = plant_options(model, &opts, Some(settings))?;
    let (q, qdot0) = start_pose(model, &opts, elbow0)?;
    let plant = Plant::new(model, &popts, &q, &qdot0)?;
    plant.hinge(model.elbow_coordinate()).ok_or_else(|| Error::invalid("<model>", "elbow", "the elbow is not a hinge", "use a model with a revolute elbow"))
}

/// The plant's options for a trial: every coordinate but the elbow locked
/// (the shoulder at the trial's angle), the machine's stops and lever mass
/// with a dynamometer, the plant's own range stops without.
fn plant_options(model: &Model, opts: &SimOptions, dyno: Option<&DynamometerSettings>) -> Result<PlantOptions> {
    let elbow = model.elbow_coordinate();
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
    let Some(s) = dyno else {
        popts.stops = Some(RangeStops::default());
        return Ok(popts);
    };
    if model.shoulder_coordinate().is_some() && opts.shoulder.is_none() {
        return Err(Error::invalid("<trial>", "shoulder", "a dynamometer trial needs the shoulder locked", "set the shoulder angle of the trial"));
    }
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
    Ok(popts)
}

/// The starting coordinates (elbow at `elbow0`, inside its range) and speeds.
fn start_pose(model: &Model, opts: &SimOptions, elbow0: f64) -> Result<(Vec<f64>, Vec<f64>)> {
    let elbow = model.elbow_coordinate();
    let mut q = model.default_pose();
    if let (Some(s), Some(a)) = (model.shoulder_coordinate(), opts.shoulder) {
        q[s] = a;
    }
    q[elbow] = elbow0;
    let range = model.coordinates[elbow].range;
    if !(elbow0 >= range[0] - 1e-9 && elbow0 <= range[1] + 1e-9) {
        return Err(Error::invalid(
            "<trial>",
            "elbow angle",
            format!("{:.1}° is outside the elbow range {:.1}°–{:.1}°", elbow0.to_degrees(), range[0].to_degrees(), range[1].to_degrees()),
            "choose angles inside the model's range",
        ));
    }
    let mut qdot0 = vec![0.0; model.coordinates.len()];
    qdot0[elbow] = opts.initial_speed;
    Ok((q, qdot0))
}

/// Which MTCs exert no force (`SimOptions::exclude`, by name).
fn excluded_mtcs(model: &Model, names: &[String]) -> Result<Vec<bool>> {
    let mut excluded = vec![false; model.mtcs.len()];
    for name in names {
        let k = model.mtc_index(name).ok_or_else(|| {
            Error::invalid("<simulation options>", format!("exclude: `{name}`"), "no such MTC", format!("use one of {}", model.mtcs.iter().map(|m| m.name.as_str()).collect::<Vec<_>>().join(", ")))
        })?;
        excluded[k] = true;
    }
    Ok(excluded)
}

/// The geometry stage's state: with one free coordinate, the tabulated
/// geometry (exact at 0.5° nodes) — the one given if it matches the locked
/// coordinates, else built (or read from the cache); exact geometry otherwise.
fn geometry_state(model: &Model, plant: &Plant, table: Option<&std::sync::Arc<crate::geometry::JointTable>>, elbow: usize) -> GeometryState {
    let nc = model.coordinates.len();
    let mut geometry = GeometryState::new(model);
    if (0..nc).filter(|c| plant.is_free(*c)).count() == 1 {
        let matches = |t: &crate::geometry::JointTable| t.coordinate == elbow && t.base.iter().zip(plant.q()).enumerate().all(|(c, (a, b))| c == elbow || a == b);
        match table.filter(|t| matches(t)) {
            Some(t) => geometry.table = Some(t.clone()),
            None => {
                // Paths the table cannot represent use the exact geometry.
                let range = model.coordinates[elbow].range;
                if let Ok(t) = crate::geometry::table_cache::build_cached(model, plant.q(), elbow, range, TABLE_STEP) {
                    geometry.table = Some(std::sync::Arc::new(t));
                }
            }
        }
    }
    geometry
}
