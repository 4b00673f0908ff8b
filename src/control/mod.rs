//! Controllers: anything that maps (time, state) to MTC excitations — held
//! activations, EMG playback, feedback controllers. The simulation loop calls
//! the controller at the start of every step.

pub mod emg;

/// What a controller sees at the start of a step.
#[derive(Debug, Clone, Copy)]
pub struct Observation<'a> {
    /// Time (s).
    pub t: f64,
    /// Coordinates (rad).
    pub q: &'a [f64],
    /// Coordinate speeds (rad/s).
    pub qdot: &'a [f64],
    /// Index of the elbow coordinate.
    pub elbow: usize,
    /// Current activation of every MTC.
    pub activation: &'a [f64],
    /// Current force of every MTC (N).
    pub force: &'a [f64],
    /// Current length of every MTC (m).
    pub mtc_length: &'a [f64],
}

/// A source of excitations (or, if [`Controller::sets_activation`], activations).
pub trait Controller {
    /// Write one value per MTC into `out` (0..1).
    fn excitations(&mut self, obs: &Observation, out: &mut [f64]);
    /// Whether the values are activations to hold directly (no activation dynamics).
    fn sets_activation(&self) -> bool {
        false
    }
}

/// Constant values per MTC, as activations held directly or as excitations.
#[derive(Debug, Clone)]
pub struct Constant {
    /// One value per MTC.
    pub values: Vec<f64>,
    /// Hold as activation (true) or feed through the activation dynamics (false).
    pub as_activation: bool,
}

impl Controller for Constant {
    fn excitations(&mut self, _obs: &Observation, out: &mut [f64]) {
        out.copy_from_slice(&self.values);
    }
    fn sets_activation(&self) -> bool {
        self.as_activation
    }
}

/// A piecewise-constant schedule of constant values: `values[k]` from `times[k]` on.
#[derive(Debug, Clone)]
pub struct Schedule {
    /// Switch times (s), increasing.
    pub times: Vec<f64>,
    /// Values per MTC for each interval.
    pub values: Vec<Vec<f64>>,
    /// Hold as activation.
    pub as_activation: bool,
}

impl Controller for Schedule {
    fn excitations(&mut self, obs: &Observation, out: &mut [f64]) {
        let k = self.times.iter().rposition(|t| obs.t + 1e-12 >= *t).unwrap_or(0);
        out.copy_from_slice(&self.values[k]);
    }
    fn sets_activation(&self) -> bool {
        self.as_activation
    }
}
