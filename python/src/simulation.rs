//! `brachium.Simulation`: one arm stepped from Python with excitations (the
//! controller-prototyping loop), and `brachium.SimulationBatch`: many of
//! them stepped in parallel (rayon, the GIL released), for vectorised
//! Gymnasium environments. Each holds its own state and shares the model
//! and its geometry table; a batch's results do not depend on the number of
//! threads (every simulation is stepped alone, in its own order).

use std::sync::Arc;

use numpy::{PyArray1, PyArray2, PyArrayMethods, PyReadonlyArray1, PyReadonlyArray2, PyUntypedArrayMethods};
use pyo3::prelude::*;
use pyo3::types::PyDict;
use rayon::prelude::*;

use brachium::control::Constant;
use brachium::model::Model;
use brachium::protocol::{Dynamometer, DynamometerSettings, Mode};
use brachium::sim::{Coupling, SimOptions, Simulation};

use crate::convert::{array1, check_per_mtc, err, invalid};
use crate::model::PyModel;
use crate::protocols::check_dt;

/// A [`Simulation`] borrowing the model it owns a share of.
type Sim<'a> = Simulation<'a>;

self_cell::self_cell!(
    /// A simulation together with the model it runs on.
    struct SimCell {
        owner: Arc<Model>,
        #[covariant]
        dependent: Sim,
    }
);

/// How a simulation is set up: the machine, the start and the step.
#[derive(Clone)]
struct Setup {
    mode: Mode,
    settings: DynamometerSettings,
    opts: SimOptions,
}

/// One simulation and the excitations it is driven with.
struct Stepper {
    cell: SimCell,
    ctl: Constant,
    setup: Setup,
}

/// Length of the observation vector for `n` MTCs: angle, speed, then per
/// MTC activation, force / F_max and length, then the dynamometer torque.
fn observation_len(n: usize) -> usize {
    3 + 3 * n
}

impl Stepper {
    /// A simulation at `elbow0` (rad) moving at `speed0` (rad/s), the muscles
    /// in equilibrium with `excitations`.
    fn new(model: &Arc<Model>, setup: &Setup, elbow0: f64, speed0: f64, excitations: Vec<f64>) -> brachium::Result<Stepper> {
        let mut setup = setup.clone();
        setup.opts.initial_speed = speed0;
        let mut ctl = Constant { values: excitations, as_activation: false };
        let range = model.coordinates[model.elbow_coordinate()].range;
        let dyno = Dynamometer::new(setup.mode, setup.settings, range);
        let cell = SimCell::try_new(model.clone(), |m| Simulation::new(m, setup.opts.clone(), Some(dyno), elbow0, &mut ctl))?;
        Ok(Stepper { cell, ctl, setup })
    }

    /// `n_steps` steps with `excitations` held.
    fn step(&mut self, excitations: &[f64], n_steps: usize) {
        self.ctl.values.copy_from_slice(excitations);
        let ctl = &mut self.ctl;
        self.cell.with_dependent_mut(|_, sim| {
            for _ in 0..n_steps {
                sim.step(ctl);
            }
        });
    }

    /// The observation vector into `out` (see [`observation_len`]).
    fn observe(&self, out: &mut [f64]) {
        let sim = self.cell.borrow_dependent();
        let n = sim.mtc.len();
        let e = sim.elbow;
        out[0] = sim.plant.q()[e];
        out[1] = sim.qdot()[e];
        for k in 0..n {
            let u = &sim.mtc[k].unit;
            out[2 + k] = u.effective_activation;
            out[2 + n + k] = u.out.force / sim.model.mtcs[k].hill.max_isometric_force;
            out[2 + 2 * n + k] = sim.geometry.mtcs[k].length;
        }
        out[2 + 3 * n] = sim.dynamometer_torque();
    }
}

/// Build the setup from the constructor's arguments.
#[allow(clippy::too_many_arguments)]
fn setup(
    model: &PyModel,
    mode: &str,
    elbow_rad: f64,
    to_rad: Option<f64>,
    speed_rad_s: f64,
    load_nm: f64,
    shoulder_rad: f64,
    dt_s: f64,
    gravity: bool,
    gravity_correction: bool,
    muscle_model: Option<&str>,
    coupling: &str,
    exclude: Vec<String>,
) -> PyResult<Setup> {
    model.check_shoulder(shoulder_rad)?;
    model.check_elbow(&[elbow_rad], "elbow_rad")?;
    check_dt(dt_s)?;
    let range = model.inner.coordinates[model.inner.elbow_coordinate()].range;
    let deg = f64::to_degrees;
    let mode = match mode {
        "free" => Mode::Free,
        "isometric" => Mode::Isometric { angle_deg: deg(elbow_rad) },
        "isotonic" => {
            if !(load_nm.is_finite() && load_nm > 0.0 && load_nm <= 300.0) {
                return Err(invalid("load_nm", format!("{load_nm} N m"), "an isotonic load resists flexion with (0, 300] N m"));
            }
            Mode::Isotonic { from_deg: deg(elbow_rad), to_deg: deg(to_rad.unwrap_or(range[1])), torque_nm: load_nm, preactivate_s: 0.0 }
        }
        "isokinetic" => {
            let to = to_rad.ok_or_else(|| invalid("to_rad", "missing", "an isokinetic simulation needs the end angle to_rad"))?;
            Mode::Isokinetic { from_deg: deg(elbow_rad), to_deg: deg(to), velocity_dps: deg(speed_rad_s), ramp_s: 0.0, preactivate_s: 0.0, free_when_slower: true }
        }
        other => return Err(invalid("mode", format!("unknown mode `{other}`"), "use free, isometric, isotonic or isokinetic")),
    };
    if let Some(t) = to_rad {
        model.check_elbow(&[t], "to_rad")?;
    }
    brachium::protocol::files::check_mode(&mode, "<argument mode>", "mode").map_err(err)?;
    let muscle_model = crate::protocols::contraction(muscle_model)?;
    let settings = DynamometerSettings { shoulder_deg: deg(shoulder_rad), gravity_correction, ..Default::default() };
    let coupling: Coupling = coupling
        .parse()
        .map_err(|_| invalid("coupling", format!("unknown coupling `{coupling}`"), "use trapezoidal (first order) or leapfrog (second order; within 0.1° at dt_s = 5e-3 on smooth movements)"))?;
    let opts = SimOptions { dt: dt_s, shoulder: Some(shoulder_rad), gravity, muscle_model, table: Some(model.table(shoulder_rad)?), coupling, exclude, ..Default::default() };
    Ok(Setup { mode, settings, opts })
}

/// Excitations from an optional array, zeros by default.
fn excitations_or_zero(model: &Model, e: Option<PyReadonlyArray1<'_, f64>>, argument: &str) -> PyResult<Vec<f64>> {
    match e {
        Some(a) => {
            let v = a.as_slice()?.to_vec();
            check_per_mtc(model, &v, argument)?;
            Ok(v)
        }
        None => Ok(vec![0.0; model.mtcs.len()]),
    }
}

/// Check a number of steps.
fn check_steps(n_steps: usize) -> PyResult<()> {
    if n_steps == 0 || n_steps > 10_000_000 {
        return Err(invalid("n_steps", n_steps, "step 1 to 10⁷ steps at a time"));
    }
    Ok(())
}

/// One simulated arm stepped with excitations from Python.
///
/// `mode`: `free` (the forearm moves under gravity and the muscles, the
/// range's stops only), `isometric` (the lever locked at `elbow_rad`),
/// `isotonic` (a constant `load_nm` resisting flexion from `elbow_rad`
/// towards `to_rad`, default the range's end), `isokinetic` (the lever
/// resisting beyond `speed_rad_s` from `elbow_rad` to `to_rad`, Biodex
/// style). The shoulder is locked at `shoulder_rad`; `dt_s` is the step;
/// `coupling` is `trapezoidal` (first order) or `leapfrog` (second order:
/// within 0.1° of the converged motion at `dt_s = 5e-3` on smooth movements);
/// `exclude` names MTCs that exert no force.
/// The observation vector (`observe()`, returned by `step`) is
/// `[elbow_rad, elbow_speed_rad_s, activation × MTCs, force / F_max × MTCs,
/// length_m × MTCs, dynamometer_torque_nm]`.
#[pyclass(name = "Simulation", module = "brachium")]
pub struct PySimulation {
    model: Arc<Model>,
    stepper: Stepper,
}

#[pymethods]
impl PySimulation {
    #[new]
    #[pyo3(signature = (model, mode = "free", elbow_rad = 1.0, to_rad = None, speed_rad_s = 0.0, load_nm = 0.0, shoulder_rad = 0.0, dt_s = 5e-4, gravity = true, gravity_correction = true, muscle_model = None, excitations = None, coupling = "trapezoidal", exclude = Vec::new()))]
    #[allow(clippy::too_many_arguments)]
    fn new(
        model: &PyModel,
        mode: &str,
        elbow_rad: f64,
        to_rad: Option<f64>,
        speed_rad_s: f64,
        load_nm: f64,
        shoulder_rad: f64,
        dt_s: f64,
        gravity: bool,
        gravity_correction: bool,
        muscle_model: Option<&str>,
        excitations: Option<PyReadonlyArray1<'_, f64>>,
        coupling: &str,
        exclude: Vec<String>,
    ) -> PyResult<Self> {
        let s = setup(model, mode, elbow_rad, to_rad, speed_rad_s, load_nm, shoulder_rad, dt_s, gravity, gravity_correction, muscle_model, coupling, exclude)?;
        let u = excitations_or_zero(&model.inner, excitations, "excitations")?;
        let initial_speed = if matches!(s.mode, Mode::Free) { speed_rad_s } else { 0.0 };
        let stepper = Stepper::new(&model.inner, &s, elbow_rad, initial_speed, u).map_err(err)?;
        Ok(PySimulation { model: model.inner.clone(), stepper })
    }

    /// Start again at `elbow_rad` (rad) moving at `speed_rad_s` (free mode only),
    /// the muscles in equilibrium with `excitations` (default zeros); the
    /// machine's mode and angles are the constructor's.
    #[pyo3(signature = (elbow_rad, speed_rad_s = 0.0, excitations = None))]
    fn reset<'py>(&mut self, py: Python<'py>, elbow_rad: f64, speed_rad_s: f64, excitations: Option<PyReadonlyArray1<'py, f64>>) -> PyResult<Bound<'py, PyArray1<f64>>> {
        let r = self.model.coordinates[self.model.elbow_coordinate()].range;
        if !(elbow_rad.is_finite() && elbow_rad >= r[0] - 1e-9 && elbow_rad <= r[1] + 1e-9) {
            return Err(invalid("elbow_rad", format!("{elbow_rad} rad is outside [{:.4}, {:.4}]", r[0], r[1]), "start inside the elbow's range"));
        }
        if !(speed_rad_s.is_finite() && speed_rad_s.abs() <= 20.0) {
            return Err(invalid("speed_rad_s", speed_rad_s, "start at most 20 rad/s"));
        }
        if speed_rad_s != 0.0 && !matches!(self.stepper.setup.mode, Mode::Free) {
            return Err(invalid("speed_rad_s", speed_rad_s, "only a free arm starts moving: the machine holds the lever at the start in the other modes"));
        }
        let u = excitations_or_zero(&self.model, excitations, "excitations")?;
        let mut s = self.stepper.setup.clone();
        s.mode = restart_mode(s.mode, elbow_rad);
        self.stepper = Stepper::new(&self.model, &s, elbow_rad, speed_rad_s, u).map_err(err)?;
        Ok(self.observe(py))
    }

    /// Hold `excitations` (one per MTC, in [0, 1]) for `n_steps` steps; the observation after them.
    #[pyo3(signature = (excitations, n_steps = 1))]
    fn step<'py>(&mut self, py: Python<'py>, excitations: PyReadonlyArray1<'py, f64>, n_steps: usize) -> PyResult<Bound<'py, PyArray1<f64>>> {
        let u = excitations.as_slice()?;
        check_per_mtc(&self.model, u, "excitations")?;
        check_steps(n_steps)?;
        self.stepper.step(u, n_steps);
        Ok(self.observe(py))
    }

    /// The observation vector (see the class documentation).
    fn observe<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f64>> {
        let mut v = vec![0.0; observation_len(self.model.mtcs.len())];
        self.stepper.observe(&mut v);
        PyArray1::from_vec(py, v)
    }

    /// The state by name: `time_s`, `elbow_rad`, `elbow_speed_rad_s`,
    /// `excitation`, `activation`, `force_n`, `length_m`, `fiber_length_m`,
    /// `lever_arm_m` (per MTC), `mtc_torque_nm`, `gravity_torque_nm`,
    /// `dynamometer_torque_nm`.
    fn state<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyDict>> {
        let sim = self.stepper.cell.borrow_dependent();
        let e = sim.elbow;
        let d = PyDict::new(py);
        d.set_item("time_s", sim.t)?;
        d.set_item("elbow_rad", sim.plant.q()[e])?;
        d.set_item("elbow_speed_rad_s", sim.qdot()[e])?;
        d.set_item("excitation", array1(py, self.stepper.ctl.values.clone()))?;
        d.set_item("activation", array1(py, sim.mtc.iter().map(|m| m.unit.effective_activation).collect()))?;
        d.set_item("force_n", array1(py, sim.mtc.iter().map(|m| m.unit.out.force).collect()))?;
        d.set_item("length_m", array1(py, sim.geometry.mtcs.iter().map(|g| g.length).collect()))?;
        d.set_item("fiber_length_m", array1(py, sim.mtc.iter().map(|m| m.unit.out.fiber_length).collect()))?;
        d.set_item("lever_arm_m", array1(py, sim.geometry.mtcs.iter().map(|g| g.lever_arms[e]).collect()))?;
        d.set_item("mtc_torque_nm", sim.mtc_torque)?;
        d.set_item("gravity_torque_nm", sim.last_gravity)?;
        d.set_item("dynamometer_torque_nm", sim.dynamometer_torque())?;
        Ok(d)
    }

    /// Time (s) since the start.
    #[getter]
    fn time_s(&self) -> f64 {
        self.stepper.cell.borrow_dependent().t
    }

    /// The step (s).
    #[getter]
    fn dt_s(&self) -> f64 {
        self.stepper.setup.opts.dt
    }

    /// Length of the observation vector.
    #[getter]
    fn observation_size(&self) -> usize {
        observation_len(self.model.mtcs.len())
    }
}

/// The machine's mode for a restart at `elbow_rad`: the angles that start
/// at the old start angle start at the new one.
fn restart_mode(mode: Mode, elbow_rad: f64) -> Mode {
    let a = elbow_rad.to_degrees();
    match mode {
        Mode::Isometric { .. } => Mode::Isometric { angle_deg: a },
        Mode::Isotonic { to_deg, torque_nm, preactivate_s, .. } => Mode::Isotonic { from_deg: a, to_deg, torque_nm, preactivate_s },
        Mode::Isokinetic { to_deg, velocity_dps, ramp_s, preactivate_s, free_when_slower, .. } => Mode::Isokinetic { from_deg: a, to_deg, velocity_dps, ramp_s, preactivate_s, free_when_slower },
        other => other,
    }
}

/// Many simulated arms of one setup stepped together: actions (envs ×
/// MTCs) in, observations (envs × observation size) out, the simulations
/// stepped in parallel with the GIL released. Same arguments as
/// `Simulation`, plus `num_envs`.
#[pyclass(name = "SimulationBatch", module = "brachium")]
pub struct PySimulationBatch {
    model: Arc<Model>,
    setup: Setup,
    steppers: Vec<Stepper>,
}

#[pymethods]
impl PySimulationBatch {
    #[new]
    #[pyo3(signature = (model, num_envs, mode = "free", elbow_rad = 1.0, to_rad = None, speed_rad_s = 0.0, load_nm = 0.0, shoulder_rad = 0.0, dt_s = 5e-4, gravity = true, gravity_correction = true, muscle_model = None, coupling = "trapezoidal", exclude = Vec::new()))]
    #[allow(clippy::too_many_arguments)]
    fn new(
        py: Python<'_>,
        model: &PyModel,
        num_envs: usize,
        mode: &str,
        elbow_rad: f64,
        to_rad: Option<f64>,
        speed_rad_s: f64,
        load_nm: f64,
        shoulder_rad: f64,
        dt_s: f64,
        gravity: bool,
        gravity_correction: bool,
        muscle_model: Option<&str>,
        coupling: &str,
        exclude: Vec<String>,
    ) -> PyResult<Self> {
        if num_envs == 0 || num_envs > 100_000 {
            return Err(invalid("num_envs", num_envs, "run 1 to 100000 simulations in a batch"));
        }
        let s = setup(model, mode, elbow_rad, to_rad, speed_rad_s, load_nm, shoulder_rad, dt_s, gravity, gravity_correction, muscle_model, coupling, exclude)?;
        let m = model.inner.clone();
        let n = m.mtcs.len();
        let steppers = py.detach(|| (0..num_envs).into_par_iter().map(|_| Stepper::new(&m, &s, elbow_rad, 0.0, vec![0.0; n])).collect::<brachium::Result<Vec<_>>>()).map_err(err)?;
        Ok(PySimulationBatch { model: m, setup: s, steppers })
    }

    /// Restart the simulations `indices` at `elbow_rad[i]` (rad) moving at
    /// `speed_rad_s[i]`, muscles relaxed (excitation 0 in equilibrium).
    fn reset<'py>(&mut self, py: Python<'py>, indices: Vec<usize>, elbow_rad: PyReadonlyArray1<'py, f64>, speed_rad_s: PyReadonlyArray1<'py, f64>) -> PyResult<()> {
        let (q, w) = (elbow_rad.as_slice()?, speed_rad_s.as_slice()?);
        if q.len() != indices.len() || w.len() != indices.len() {
            return Err(invalid("elbow_rad, speed_rad_s", format!("{} angles and {} speeds for {} indices", q.len(), w.len(), indices.len()), "give one angle and one speed per index"));
        }
        let r = self.model.coordinates[self.model.elbow_coordinate()].range;
        for (k, &i) in indices.iter().enumerate() {
            if i >= self.steppers.len() {
                return Err(invalid("indices", i, &format!("indices lie in [0, {})", self.steppers.len())));
            }
            if !(q[k].is_finite() && q[k] >= r[0] - 1e-9 && q[k] <= r[1] + 1e-9 && w[k].is_finite() && w[k].abs() <= 20.0) {
                return Err(invalid("elbow_rad, speed_rad_s", format!("index {i}: {} rad, {} rad/s", q[k], w[k]), "start inside the elbow's range at most 20 rad/s"));
            }
        }
        let (m, s, n) = (&self.model, &self.setup, self.model.mtcs.len());
        let fresh = py.detach(|| {
            indices
                .par_iter()
                .zip(q.par_iter().zip(w.par_iter()))
                .map(|(_, (&qi, &wi))| {
                    let mut si = s.clone();
                    si.mode = restart_mode(si.mode, qi);
                    Stepper::new(m, &si, qi, wi, vec![0.0; n])
                })
                .collect::<brachium::Result<Vec<_>>>()
        });
        for (i, st) in indices.iter().zip(fresh.map_err(err)?) {
            self.steppers[*i] = st;
        }
        Ok(())
    }

    /// Hold each row of `excitations` (envs × MTCs) for `n_steps` steps on
    /// its simulation; the observations (envs × observation size).
    #[pyo3(signature = (excitations, n_steps = 1))]
    fn step<'py>(&mut self, py: Python<'py>, excitations: PyReadonlyArray2<'py, f64>, n_steps: usize) -> PyResult<Bound<'py, PyArray2<f64>>> {
        let n = self.model.mtcs.len();
        let shape = excitations.shape();
        if shape != [self.steppers.len(), n] {
            return Err(invalid("excitations", format!("shape {shape:?}"), &format!("give an array of shape ({}, {n}): one row of excitations per simulation", self.steppers.len())));
        }
        check_steps(n_steps)?;
        let u = excitations.as_slice()?;
        for (row, chunk) in u.chunks(n).enumerate() {
            if let Some(x) = chunk.iter().find(|x| !(0.0..=1.0).contains(*x)) {
                return Err(invalid("excitations", format!("row {row} holds {x}"), "excitations lie in [0, 1]"));
            }
        }
        let steppers = &mut self.steppers;
        py.detach(|| steppers.par_iter_mut().zip(u.par_chunks(n)).for_each(|(s, ui)| s.step(ui, n_steps)));
        self.observe(py)
    }

    /// The observations (envs × observation size).
    fn observe<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyArray2<f64>>> {
        let k = observation_len(self.model.mtcs.len());
        let mut v = vec![0.0; k * self.steppers.len()];
        for (s, out) in self.steppers.iter().zip(v.chunks_mut(k)) {
            s.observe(out);
        }
        PyArray1::from_vec(py, v).reshape([self.steppers.len(), k])
    }

    /// Number of simulations.
    #[getter]
    fn num_envs(&self) -> usize {
        self.steppers.len()
    }

    /// Length of one observation vector.
    #[getter]
    fn observation_size(&self) -> usize {
        observation_len(self.model.mtcs.len())
    }

    /// The step (s).
    #[getter]
    fn dt_s(&self) -> f64 {
        self.setup.opts.dt
    }
}
