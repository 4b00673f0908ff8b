//! The recorded time series of a trial, stored by column (ready for CSV and
//! for rerun's `send_columns`). Appending rows never allocates once reserved.

use super::Simulation;

/// Time series of one trial.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct TrialResult {
    /// Trial name.
    pub name: String,
    /// MTC names, in model order.
    pub mtc_names: Vec<String>,
    /// Step index of each row.
    pub step: Vec<u64>,
    /// Time (s).
    pub time: Vec<f64>,
    /// Elbow angle (rad).
    pub elbow: Vec<f64>,
    /// Elbow speed (rad/s).
    pub elbow_velocity: Vec<f64>,
    /// Torque on the dynamometer (N m, flexion positive).
    pub torque: Vec<f64>,
    /// Net MTC torque about the elbow (N m).
    pub mtc_torque: Vec<f64>,
    /// Per MTC, row-major (row × MTC): excitation.
    pub excitation: Vec<f64>,
    /// Per MTC: activation.
    pub activation: Vec<f64>,
    /// Per MTC: force (N).
    pub force: Vec<f64>,
    /// Per MTC: MTC length (m).
    pub length: Vec<f64>,
    /// Per MTC: fibre length (m).
    pub fiber_length: Vec<f64>,
    /// Per MTC: elbow lever arm (m).
    pub lever_arm: Vec<f64>,
    /// Measured columns from a trial file (name, values per row), if any.
    pub measured: Vec<(String, Vec<f64>)>,
}

impl TrialResult {
    /// An empty result for a model's MTCs.
    pub fn new(name: &str, mtc_names: Vec<String>) -> Self {
        TrialResult { name: name.to_string(), mtc_names, ..Default::default() }
    }

    /// Number of rows.
    pub fn len(&self) -> usize {
        self.time.len()
    }

    /// Whether no row was recorded.
    pub fn is_empty(&self) -> bool {
        self.time.is_empty()
    }

    /// Reserve space for `rows` more rows.
    pub fn reserve(&mut self, rows: usize) {
        let m = self.mtc_names.len();
        for v in [&mut self.time, &mut self.elbow, &mut self.elbow_velocity, &mut self.torque, &mut self.mtc_torque] {
            v.reserve(rows);
        }
        self.step.reserve(rows);
        for v in [&mut self.excitation, &mut self.activation, &mut self.force, &mut self.length, &mut self.fiber_length, &mut self.lever_arm] {
            v.reserve(rows * m);
        }
    }

    /// Append the simulation's current state as a row.
    pub fn push_from(&mut self, sim: &Simulation) {
        let e = sim.elbow;
        self.step.push(sim.steps);
        self.time.push(sim.t);
        self.elbow.push(sim.plant.q()[e]);
        self.elbow_velocity.push(sim.qdot()[e]);
        self.torque.push(sim.dynamometer_torque());
        self.mtc_torque.push(sim.mtc_torque);
        for (k, st) in sim.mtc.iter().enumerate() {
            self.excitation.push(st.unit.excitation);
            self.activation.push(st.unit.effective_activation);
            self.force.push(st.applied_force);
            self.length.push(sim.geometry.mtcs[k].length);
            self.fiber_length.push(st.unit.out.fiber_length);
            self.lever_arm.push(sim.geometry.mtcs[k].lever_arms[e]);
        }
    }

    /// Column of a per-MTC series for MTC `k`.
    pub fn mtc_column(&self, series: &[f64], k: usize) -> Vec<f64> {
        let m = self.mtc_names.len();
        series.iter().skip(k).step_by(m).copied().collect()
    }
}
