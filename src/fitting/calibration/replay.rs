//! Kinematic replay of a dynamometer trial: the measured elbow angle drives
//! the MTC lengths, speeds and lever arms (tabulated geometry, computed once
//! per trial: they do not depend on the calibrated parameters), the measured
//! EMG drives the MTC pipelines, and the dynamometer torque follows from the
//! same computed-torque relation the simulator's machine uses,
//! τ = Σ r_k F_k + g(q)(1 − c) − I q̈ (c = 1 with gravity correction).
//! No rigid body is integrated, which is what keeps calibration fast (the
//! CEINMS approach). Trials whose motion is not prescribed (free, isotonic)
//! are replayed the same way on their measured motion.

use std::sync::Arc;

use crate::control::Constant;
use crate::geometry::JointTable;
use crate::emg::Channel;
use crate::error::{Error, Result};
use crate::model::Model;
use crate::muscle::MtcUnit;
use crate::protocol::trial::Trial;
use crate::protocol::Dynamometer;
use crate::sim::Simulation;

/// A measured trial prepared for replay on a fixed time grid.
#[derive(Debug, Clone)]
pub struct ReplayTrial {
    /// Trial name.
    pub name: String,
    /// Step (s).
    pub dt: f64,
    /// Grid times (s).
    pub time: Vec<f64>,
    /// Elbow angle (rad).
    pub angle: Vec<f64>,
    /// Elbow velocity (rad/s).
    pub velocity: Vec<f64>,
    /// Measured torque (N m).
    pub measured: Vec<f64>,
    /// Per MTC: excitation at each step.
    pub excitation: Vec<Vec<f64>>,
    /// Per MTC: length at each step (m).
    pub length: Vec<Vec<f64>>,
    /// Per MTC: lengthening speed at each step (m/s).
    pub speed: Vec<Vec<f64>>,
    /// Per MTC: elbow lever arm at each step (m).
    pub lever_arm: Vec<Vec<f64>>,
    /// Torque of gravity and inertia at each step: g(q)(1 − c) − I q̈ (N m).
    pub rigid_torque: Vec<f64>,
}

/// The simulated torque of one replay and the CEINMS fibre-length penalty.
#[derive(Debug, Clone, PartialEq)]
pub struct ReplayOutput {
    /// Torque at each step (N m).
    pub torque: Vec<f64>,
    /// Σ over steps and MTCs of 100 (l/l_opt)² where |l/l_opt − 1| > 0.5, over the step count.
    pub penalty: f64,
}

fn sample(series: &[f64], rate: f64, t: f64) -> f64 {
    let x = t * rate;
    let i = x.floor();
    if i < 0.0 {
        return series[0];
    }
    let i = i as usize;
    if i + 1 >= series.len() {
        return series[series.len() - 1];
    }
    let f = x - i as f64;
    series[i] + f * (series[i + 1] - series[i])
}

impl ReplayTrial {
    /// Prepare `trial` for `model` on a grid of step `dt`, with the elbow
    /// geometry `table` of the trial's shoulder angle.
    pub fn new(model: &Model, trial: &Trial, dt: f64, table: Arc<JointTable>) -> Result<Self> {
        let label = trial.path.display().to_string();
        let measured_torque = trial.torque.as_ref().ok_or_else(|| Error::invalid(&label, "columns.torque", "the trial has no torque column", "calibration needs the measured dynamometer torque"))?;
        if trial.excitation.iter().all(|e| e.is_none()) {
            return Err(Error::invalid(&label, "emg.channels", format!("trial `{}` maps no EMG channel to any MTC", trial.file.name), "map at least one channel to the MTCs it drives"));
        }
        let rate = trial.rate();
        let duration = trial.duration();
        let n = (duration / dt).floor() as usize;
        let time: Vec<f64> = (0..=n).map(|i| i as f64 * dt).collect();
        let angle: Vec<f64> = time.iter().map(|t| sample(&trial.angle, rate, *t)).collect();
        let velocity: Vec<f64> = match &trial.velocity {
            Some(v) => time.iter().map(|t| sample(v, rate, *t)).collect(),
            None => (0..=n).map(|i| (angle[(i + 1).min(n)] - angle[i.saturating_sub(1)]) / (dt * ((i + 1).min(n) - i.saturating_sub(1)) as f64)).collect(),
        };
        let accel: Vec<f64> = (0..=n).map(|i| (velocity[(i + 1).min(n)] - velocity[i.saturating_sub(1)]) / (dt * ((i + 1).min(n) - i.saturating_sub(1)).max(1) as f64)).collect();
        let measured: Vec<f64> = time.iter().map(|t| sample(measured_torque, rate, *t)).collect();
        // The machine's plant at the trial's shoulder angle: the hinge (arm + lever) and the geometry table.
        let elbow = model.elbow_coordinate();
        let dyno = Dynamometer::new(crate::protocol::Mode::Isometric { angle_deg: angle[0].to_degrees().clamp(model.coordinates[elbow].range[0].to_degrees(), model.coordinates[elbow].range[1].to_degrees()) }, trial.file.dynamometer, model.coordinates[elbow].range);
        let mut opts = crate::sim::SimOptions { dt, muscle_model: Some("lloyd2003_stiff".into()), table: Some(table.clone()), ..Default::default() };
        opts.shoulder = Some(trial.file.dynamometer.shoulder_deg.to_radians());
        let mut ctl = Constant { values: vec![0.0; model.mtcs.len()], as_activation: true };
        let start = dyno.start_angle().unwrap_or(angle[0]);
        let sim = Simulation::new(model, opts, Some(dyno), start, &mut ctl)?;
        let hinge = sim.hinge().cloned().ok_or_else(|| Error::invalid(&label, "model", "the elbow is not a hinge", "use a model with a revolute elbow"))?;
        let corr = if trial.file.dynamometer.gravity_correction { 1.0 } else { 0.0 };
        let rigid_torque: Vec<f64> = (0..=n).map(|i| hinge.gravity_torque(angle[i]) * (1.0 - corr) - hinge.inertia * accel[i]).collect();
        let m = model.mtcs.len();
        let mut length = vec![Vec::with_capacity(n + 1); m];
        let mut speed = vec![Vec::with_capacity(n + 1); m];
        let mut lever = vec![Vec::with_capacity(n + 1); m];
        let mut excitation = vec![Vec::with_capacity(n + 1); m];
        for k in 0..m {
            for i in 0..=n {
                let q = angle[i];
                let r = table.lever_arm(k, q);
                length[k].push(table.length(k, q));
                speed[k].push(-r * velocity[i]);
                lever[k].push(r);
                excitation[k].push(match &trial.excitation[k] {
                    Some(c) => Channel::at(c, time[i]).clamp(0.0, 1.0),
                    None => trial.default_excitation,
                });
            }
        }
        Ok(Self { name: trial.file.name.clone(), dt, time, angle, velocity, measured, excitation, length, speed, lever_arm: lever, rigid_torque })
    }

    /// Number of grid points.
    pub fn len(&self) -> usize {
        self.time.len()
    }

    /// Whether the grid is empty.
    pub fn is_empty(&self) -> bool {
        self.time.is_empty()
    }

    /// Replay with muscle pipelines `units` (one per MTC, built for step `dt`).
    pub fn run(&self, units: &[MtcUnit]) -> Result<ReplayOutput> {
        let n = self.len();
        let mut torque = self.rigid_torque.clone();
        let mut penalty = 0.0;
        for (k, unit) in units.iter().enumerate() {
            let (l, v, u, r) = (&self.length[k], &self.speed[k], &self.excitation[k], &self.lever_arm[k]);
            let lopt = unit.contraction.hill().optimal_fiber_length;
            let mut st = unit.start(u[0], l[0], v[0], self.dt)?;
            torque[0] += r[0] * st.out.force;
            for i in 1..n {
                let out = unit.advance(&mut st, u[i], l[i - 1], v[i - 1], l[i], v[i], self.dt);
                torque[i] += r[i] * out.force;
                let ratio = out.fiber_length / lopt;
                if (ratio - 1.0).abs() > 0.5 {
                    penalty += 100.0 * ratio * ratio;
                }
            }
            if !torque.iter().all(|t| t.is_finite()) {
                return Err(Error::Numerical { context: format!("replay of `{}`", self.name), message: format!("MTC {k} produced a non-finite force") });
            }
        }
        Ok(ReplayOutput { torque, penalty: penalty / n as f64 })
    }
}
