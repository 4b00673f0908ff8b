//! Kinematic replay of a dynamometer trial: the measured elbow angle drives
//! the MTC lengths, speeds and lever arms (tabulated geometry, computed once
//! per trial: they do not depend on the calibrated parameters), the measured
//! EMG drives the MTC pipelines, and the dynamometer torque follows from the
//! same computed-torque relation the simulator's machine uses,
//! τ = Σ r_k F_k + g(q)(1 − c) − I q̈ (c = 1 with gravity correction).
//! No rigid body is integrated, which is what keeps calibration fast (the
//! CEINMS approach). Trials whose motion is not prescribed (free, isotonic)
//! are replayed the same way on their measured motion.
//!
//! The dynamometer-side errors of [`MeasurementParams`] act on the replay as
//! on a recording: an angle offset moves the geometry to q − δ, the torque
//! offset, drift and gravity-correction error add to the machine's torque.
//! Effects that carry over from trial to trial (session fatigue and
//! potentiation) start each trial from the state the earlier trials of the
//! session left; see [`carry_in`].

use std::sync::Arc;

use crate::emg::Channel;
use crate::error::{Error, Result};
use crate::geometry::JointTable;
use crate::model::{MeasurementParams, Model, PotentiationParams};
use crate::muscle::MtcUnit;
use crate::numerics::sample_at;
use crate::protocol::Dynamometer;
use crate::protocol::trial::Trial;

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
    /// Per step: 1 inside the trial's analysis windows (all steps when it
    /// declares none), 0 outside; errors outside count for nothing.
    pub weight: Vec<f64>,
    /// Per step: 1/σ of the torque error expected there (N m⁻¹), when the
    /// fit weights samples by an error model ([`ErrorModel`]); `None`: every
    /// sample alike.
    pub precision: Option<Vec<f64>>,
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
    /// The limb's (and lever's) weight torque g(q) at each step (N m).
    pub gravity: Vec<f64>,
    /// When the trial started since the session started (s), if recorded.
    pub session_time_s: Option<f64>,
    /// Per MTC: the across-trial states this trial starts from per unit rate
    /// (fatigued fraction per unit fatigue rate F, facilitation per unit gain); see [`carry_in`].
    pub carry_in: Vec<(f64, f64)>,
    table: Arc<JointTable>,
}

/// The simulated torque of one replay and the CEINMS fibre-length penalty.
#[derive(Debug, Clone, PartialEq)]
pub struct ReplayOutput {
    /// Torque at each step (N m).
    pub torque: Vec<f64>,
    /// Σ over steps and MTCs of 100 (l/l_opt)² where |l/l_opt − 1| > 0.5, over the step count.
    pub penalty: f64,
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
        let angle: Vec<f64> = time.iter().map(|t| sample_at(&trial.angle, rate, *t)).collect();
        let velocity: Vec<f64> = match &trial.velocity {
            Some(v) => time.iter().map(|t| sample_at(v, rate, *t)).collect(),
            None => (0..=n).map(|i| (angle[(i + 1).min(n)] - angle[i.saturating_sub(1)]) / (dt * ((i + 1).min(n) - i.saturating_sub(1)) as f64)).collect(),
        };
        let accel: Vec<f64> = (0..=n).map(|i| (velocity[(i + 1).min(n)] - velocity[i.saturating_sub(1)]) / (dt * ((i + 1).min(n) - i.saturating_sub(1)).max(1) as f64)).collect();
        let measured: Vec<f64> = time.iter().map(|t| sample_at(measured_torque, rate, *t)).collect();
        let weight: Vec<f64> = match &trial.file.analysis_windows_s {
            None => vec![1.0; time.len()],
            Some(ws) => time.iter().map(|t| if ws.iter().any(|w| (w[0]..=w[1]).contains(t)) { 1.0 } else { 0.0 }).collect(),
        };
        // The machine's plant at the trial's shoulder angle: the hinge (arm + lever), without muscles.
        let elbow = model.elbow_coordinate();
        let dyno = Dynamometer::new(
            crate::protocol::Mode::Isometric { angle_deg: angle[0].to_degrees().clamp(model.coordinates[elbow].range[0].to_degrees(), model.coordinates[elbow].range[1].to_degrees()) },
            trial.file.dynamometer,
            model.coordinates[elbow].range,
        );
        let start = dyno.start_angle().unwrap_or(angle[0]);
        let hinge = crate::sim::dynamometer_hinge(model, &trial.file.dynamometer, dt, start)?;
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
        let gravity: Vec<f64> = angle.iter().map(|q| hinge.gravity_torque(*q)).collect();
        Ok(Self {
            name: trial.file.name.clone(),
            dt,
            time,
            angle,
            velocity,
            measured,
            weight,
            precision: None,
            excitation,
            length,
            speed,
            lever_arm: lever,
            rigid_torque,
            gravity,
            session_time_s: trial.file.session_time_s,
            carry_in: vec![(0.0, 0.0); m],
            table,
        })
    }

    /// Simulated minus measured torque at each step, zero outside the analysis windows (N m).
    pub fn errors<'a>(&'a self, simulated: &'a [f64]) -> impl Iterator<Item = f64> + 'a {
        simulated.iter().zip(&self.measured).zip(&self.weight).map(|((a, b), w)| w * (a - b))
    }

    /// The errors the fit minimises: [`Self::errors`] scaled by the
    /// precision of each step when an error model is set (dimensionless
    /// then), else in N m.
    pub fn fit_errors<'a>(&'a self, simulated: &'a [f64]) -> impl Iterator<Item = f64> + 'a {
        let p = self.precision.as_deref();
        self.errors(simulated).enumerate().map(move |(i, e)| match p {
            Some(p) => e * p[i],
            None => e,
        })
    }

    /// Steps inside the analysis windows.
    pub fn scored(&self) -> usize {
        self.weight.iter().filter(|w| **w > 0.0).count()
    }

    /// Number of grid points.
    pub fn len(&self) -> usize {
        self.time.len()
    }

    /// Whether the grid is empty.
    pub fn is_empty(&self) -> bool {
        self.time.is_empty()
    }

    /// Replay with muscle pipelines `units` (one per MTC, built for step `dt`)
    /// and the dynamometer-side errors `measurement`.
    pub fn run(&self, units: &[MtcUnit], measurement: &MeasurementParams) -> Result<ReplayOutput> {
        let parts: Vec<MtcContribution> = units.iter().enumerate().map(|(k, u)| self.run_mtc(k, u, measurement.angle_offset_deg)).collect::<Result<_>>()?;
        Ok(self.combine(&parts.iter().collect::<Vec<_>>(), measurement))
    }

    /// MTC `k`'s part of the replay with pipeline `unit`, the elbow angle
    /// read `angle_offset_deg` off the anatomical one: its torque r·F at each
    /// step and its fibre-length penalty.
    pub fn run_mtc(&self, k: usize, unit: &MtcUnit, angle_offset_deg: f64) -> Result<MtcContribution> {
        let n = self.len();
        let offset = angle_offset_deg.to_radians();
        let (mut l_buf, mut v_buf, mut r_buf) = (Vec::new(), Vec::new(), Vec::new());
        let (l, v, r) = if offset != 0.0 {
            // The anatomical angle is the recorded one less the offset.
            for i in 0..n {
                let q = self.angle[i] - offset;
                let arm = self.table.lever_arm(k, q);
                l_buf.push(self.table.length(k, q));
                v_buf.push(-arm * self.velocity[i]);
                r_buf.push(arm);
            }
            (&l_buf, &v_buf, &r_buf)
        } else {
            (&self.length[k], &self.speed[k], &self.lever_arm[k])
        };
        let u = &self.excitation[k];
        let lopt = unit.contraction.hill().optimal_fiber_length;
        let mut torque = Vec::with_capacity(n);
        let mut penalty = 0.0;
        let mut st = unit.start(u[0], l[0], v[0], self.dt)?;
        let (fatigue_x, potentiation_y) = self.carry_in[k];
        if let Some(p) = unit.effects.config.fatigue.filter(|p| p.across_trials) {
            st.effects.fatigue.fatigued = (p.f * fatigue_x).clamp(0.0, 1.0);
        }
        if let Some(p) = unit.effects.config.potentiation.filter(|p| p.across_trials) {
            st.effects.potentiation.p = p.gain * potentiation_y;
        }
        torque.push(r[0] * st.out.force);
        for i in 1..n {
            let out = unit.advance(&mut st, u[i], l[i - 1], v[i - 1], l[i], v[i], self.dt);
            torque.push(r[i] * out.force);
            let ratio = out.fiber_length / lopt;
            if (ratio - 1.0).abs() > 0.5 {
                penalty += 100.0 * ratio * ratio;
            }
        }
        if !torque.iter().all(|t| t.is_finite()) {
            return Err(Error::Numerical { context: format!("replay of `{}`", self.name), message: format!("MTC {k} produced a non-finite force") });
        }
        Ok(MtcContribution { torque, penalty })
    }

    /// The machine's torque from every MTC's part (in MTC order) and the
    /// dynamometer-side errors `measurement`.
    pub fn combine(&self, parts: &[&MtcContribution], measurement: &MeasurementParams) -> ReplayOutput {
        let mut torque = self.rigid_torque.clone();
        let t0 = self.session_time_s.unwrap_or(0.0);
        let m = measurement;
        if !m.is_zero() {
            for (i, t) in torque.iter_mut().enumerate() {
                *t += m.torque_offset_nm + m.torque_drift_nm_per_s * (t0 + self.time[i]) + m.gravity_correction_error * self.gravity[i];
            }
        }
        let mut penalty = 0.0;
        for part in parts {
            for (t, c) in torque.iter_mut().zip(&part.torque) {
                *t += c;
            }
            penalty += part.penalty;
        }
        ReplayOutput { torque, penalty: penalty / self.len() as f64 }
    }
}

/// One MTC's part of a replay.
#[derive(Debug, Clone, PartialEq)]
pub struct MtcContribution {
    /// Its torque r·F at each step (N m).
    pub torque: Vec<f64>,
    /// Σ over steps of 100 (l/l_opt)² where |l/l_opt − 1| > 0.5.
    pub penalty: f64,
}

/// Fatigue rates the across-trial carry is computed with (Frey-Law et al.
/// 2012 elbow recovery R, original 3CC at rest).
pub const CARRY_FATIGUE: crate::model::FatigueParams = crate::model::FatigueParams { f: 1.0, r: 0.00094, rest_multiplier: 1.0, across_trials: true };

/// Time constants of the across-trial potentiation (build-up 1 s, decay 60 s:
/// post-activation potentiation lasts minutes).
pub const CARRY_POTENTIATION: PotentiationParams = PotentiationParams { gain: 1.0, tau_on_s: 1.0, tau_off_s: 60.0, across_trials: true };

/// Set each trial's across-trial start states from the trials before it in
/// session order (by `session_time_s`; trials without it keep zero). The
/// earlier trials' recorded excitation stands in for their active fraction
/// (3CC's fast-recruitment limit, MA ≈ a ≈ u), so the fatigued fraction a
/// trial starts with is F times a parameter-free exposure (ṀF = F·MA − R·MF
/// is linear in F while MF ≪ 1), and the facilitation is the gain times that
/// of unit gain (the facilitation equation is homogeneous in the gain). This
/// keeps trials independent, and so parallel, in every objective evaluation.
pub fn carry_in(trials: &mut [ReplayTrial]) {
    let mut order: Vec<usize> = (0..trials.len()).filter(|&i| trials[i].session_time_s.is_some()).collect();
    order.sort_by(|&a, &b| trials[a].session_time_s.unwrap().total_cmp(&trials[b].session_time_s.unwrap()).then(a.cmp(&b)));
    let Some(m) = trials.first().map(|t| t.excitation.len()) else { return };
    let mut fatigue = vec![crate::muscle::effects::fatigue::FatigueState::default(); m];
    let mut facilitation = vec![crate::muscle::effects::potentiation::PotentiationState::default(); m];
    let mut end_of_last: Option<f64> = None;
    for &i in &order {
        let t = &trials[i];
        let start = t.session_time_s.unwrap();
        let rest = end_of_last.map(|e| (start - e).max(0.0)).unwrap_or(0.0);
        for k in 0..m {
            crate::muscle::effects::fatigue::recover(&CARRY_FATIGUE, &mut fatigue[k], rest);
            crate::muscle::effects::potentiation::decay(&CARRY_POTENTIATION, &mut facilitation[k], rest);
        }
        let carry: Vec<(f64, f64)> = (0..m).map(|k| (fatigue[k].fatigued, facilitation[k].p)).collect();
        for k in 0..m {
            for &u in &t.excitation[k] {
                // Linear 3CC with MA = u (F = 1): MF grows by u dt, decays with R (r·R at rest).
                let r = if u < 0.01 { CARRY_FATIGUE.r * CARRY_FATIGUE.rest_multiplier } else { CARRY_FATIGUE.r };
                fatigue[k].fatigued = fatigue[k].fatigued * (-r * t.dt).exp() + u * t.dt;
                crate::muscle::effects::potentiation::apply(&CARRY_POTENTIATION, &mut facilitation[k], u, t.dt);
            }
        }
        end_of_last = Some(start + t.time.last().copied().unwrap_or(0.0));
        trials[i].carry_in = carry;
    }
}
