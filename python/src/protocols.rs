//! Whole runs to dicts of numpy arrays: steady isometric torque over angles,
//! an isokinetic trial, the built-in Biodex session and protocol files.

use std::path::PathBuf;

use numpy::PyReadonlyArray1;
use pyo3::prelude::*;
use pyo3::types::{PyDict, PyList};

use brachium::control::Constant;
use brachium::geometry::table_cache::TableCache;
use brachium::protocol::files::ProtocolFile;
use brachium::protocol::{DynamometerSettings, Mode};
use brachium::sim::{SimOptions, TrialResult};

use crate::convert::{array1, array2, err, invalid, levels, trial_dict};
use crate::model::PyModel;

/// Check a step.
pub fn check_dt(dt_s: f64) -> PyResult<()> {
    if !(dt_s.is_finite() && (1e-5..=5e-3).contains(&dt_s)) {
        return Err(invalid("dt_s", format!("{dt_s} s"), "give a step within [1e-5, 5e-3] s (default 5e-4)"));
    }
    Ok(())
}

/// A contraction model by name (`thelen2003`, …), for every MTC instead of the model file's.
pub fn contraction(name: Option<&str>) -> PyResult<Option<brachium::model::ContractionModel>> {
    name.map(|s| s.parse::<brachium::model::ContractionModel>().map_err(|e| invalid("muscle_model", e, "use a contraction model name such as thelen2003"))).transpose()
}

/// Check a duration (s) against a limit.
pub fn check_duration(value: f64, argument: &str, max_s: f64) -> PyResult<()> {
    if !(value.is_finite() && value >= 0.0 && value <= max_s) {
        return Err(invalid(argument, format!("{value} s"), &format!("give a duration within [0, {max_s}] s")));
    }
    Ok(())
}

/// Steady isometric torque at each elbow angle (rad): hold `hold_s` with
/// constant `levels` (a `GROUP=VALUE,…` string or one value per MTC) as
/// activations (`as_activation`) or as excitations through the activation
/// dynamics. Returns `elbow_rad` (n,), `mtc_torque_nm` and `torque_nm` (n,)
/// and `force_n` (n × MTCs). `muscle_model` replaces every MTC's
/// contraction model; the MTCs in `exclude` exert no force.
#[pyfunction]
#[pyo3(signature = (model, elbow_rad, levels_spec = None, hold_s = 0.5, as_activation = true, shoulder_rad = 0.0, dt_s = 5e-4, muscle_model = None, exclude = Vec::new()))]
#[allow(clippy::too_many_arguments)]
pub fn isometric<'py>(
    py: Python<'py>,
    model: &PyModel,
    elbow_rad: PyReadonlyArray1<'py, f64>,
    levels_spec: Option<&Bound<'py, PyAny>>,
    hold_s: f64,
    as_activation: bool,
    shoulder_rad: f64,
    dt_s: f64,
    muscle_model: Option<&str>,
    exclude: Vec<String>,
) -> PyResult<Bound<'py, PyDict>> {
    let angles = elbow_rad.as_slice()?.to_vec();
    model.check_elbow(&angles, "elbow_rad")?;
    model.check_shoulder(shoulder_rad)?;
    check_dt(dt_s)?;
    let m = model.inner.clone();
    let values = match levels_spec {
        Some(s) => levels(&m, s, "levels_spec")?,
        None => brachium::session::levels(&m, "flexors=1", 0.0).map_err(err)?,
    };
    let table = model.table(shoulder_rad)?;
    let opts = SimOptions { dt: dt_s, shoulder: Some(shoulder_rad), table: Some(table), muscle_model: contraction(muscle_model)?, exclude, ..Default::default() };
    let settings = DynamometerSettings { shoulder_deg: shoulder_rad.to_degrees(), ..Default::default() };
    let rows = py.detach(|| brachium::session::isometric(&m, &angles, &values, as_activation, hold_s, &opts, settings)).map_err(err)?;
    let n = m.mtcs.len();
    let d = PyDict::new(py);
    d.set_item("elbow_rad", array1(py, rows.iter().map(|r| r.elbow).collect()))?;
    d.set_item("mtc_torque_nm", array1(py, rows.iter().map(|r| r.mtc_torque).collect()))?;
    d.set_item("torque_nm", array1(py, rows.iter().map(|r| r.torque).collect()))?;
    d.set_item("force_n", array2(py, rows.iter().flat_map(|r| r.forces.iter().copied()).collect(), n)?)?;
    d.set_item("mtc_names", model.inner.mtcs.iter().map(|x| x.name.clone()).collect::<Vec<_>>())?;
    Ok(d)
}

/// An isokinetic dynamometer trial from `from_rad` to `to_rad` at
/// `speed_rad_s`, after an isometric hold of `preactivate_s`, the machine
/// taking `ramp_s` to reach its speed; Biodex behaviour (the lever only
/// resists) unless `driven`. Rows every `record_every` steps; the trial's
/// time series as a dict (`time_s`, `elbow_rad`, `torque_nm`, per-MTC
/// `activation`, `force_n`, … (rows × MTCs)).
#[pyfunction]
#[pyo3(signature = (model, from_rad, to_rad, speed_rad_s, levels_spec = None, as_activation = true, preactivate_s = 0.3, ramp_s = 0.0, driven = false, shoulder_rad = 0.0, dt_s = 5e-4, record_every = 10, muscle_model = None, exclude = Vec::new()))]
#[allow(clippy::too_many_arguments)]
pub fn isokinetic<'py>(
    py: Python<'py>,
    model: &PyModel,
    from_rad: f64,
    to_rad: f64,
    speed_rad_s: f64,
    levels_spec: Option<&Bound<'py, PyAny>>,
    as_activation: bool,
    preactivate_s: f64,
    ramp_s: f64,
    driven: bool,
    shoulder_rad: f64,
    dt_s: f64,
    record_every: usize,
    muscle_model: Option<&str>,
    exclude: Vec<String>,
) -> PyResult<Bound<'py, PyDict>> {
    model.check_elbow(&[from_rad], "from_rad")?;
    model.check_elbow(&[to_rad], "to_rad")?;
    model.check_shoulder(shoulder_rad)?;
    check_dt(dt_s)?;
    check_duration(preactivate_s, "preactivate_s", 60.0)?;
    check_duration(ramp_s, "ramp_s", 10.0)?;
    if record_every == 0 {
        return Err(invalid("record_every", 0, "record every n-th step, n ≥ 1"));
    }
    let m = model.inner.clone();
    let mode = Mode::Isokinetic { from_deg: from_rad.to_degrees(), to_deg: to_rad.to_degrees(), velocity_dps: speed_rad_s.to_degrees(), ramp_s, preactivate_s, free_when_slower: !driven };
    brachium::protocol::files::check_mode(&mode, "<argument speed_rad_s>", "isokinetic").map_err(err)?;
    let values = match levels_spec {
        Some(s) => levels(&m, s, "levels_spec")?,
        None => brachium::session::levels(&m, "flexors=1", 0.0).map_err(err)?,
    };
    let opts = SimOptions { dt: dt_s, shoulder: Some(shoulder_rad), record_every, table: Some(model.table(shoulder_rad)?), muscle_model: contraction(muscle_model)?, exclude, ..Default::default() };
    let duration = preactivate_s + (to_rad - from_rad).abs() / speed_rad_s + ramp_s + 0.3;
    let settings = DynamometerSettings { shoulder_deg: shoulder_rad.to_degrees(), ..Default::default() };
    let mut ctl = Constant { values, as_activation };
    let r = py.detach(|| brachium::session::trial(&m, "isokinetic", mode, settings, duration, &opts, &mut ctl)).map_err(err)?;
    trial_dict(py, r)
}

/// Results of several trials as a list of dicts.
fn trial_list<'py>(py: Python<'py>, results: Vec<TrialResult>) -> PyResult<Bound<'py, PyList>> {
    let l = PyList::empty(py);
    for r in results {
        l.append(trial_dict(py, r)?)?;
    }
    Ok(l)
}

/// The built-in Biodex session (seed 003's protocol: isometric holds,
/// isokinetic flexion and extension, 50 % and 100 % effort, synthetic EMG
/// of seed `seed`), its trials run in parallel: a list of trial dicts.
#[pyfunction]
#[pyo3(signature = (model, seed = 1))]
pub fn builtin_session<'py>(py: Python<'py>, model: &PyModel, seed: u64) -> PyResult<Bound<'py, PyList>> {
    let m = model.inner.clone();
    let p = brachium::session::builtin_session(&m, seed);
    let results = py
        .detach(|| {
            let mut cache = TableCache::default();
            brachium::session::run_trials(&m, &p, std::path::Path::new("."), &mut cache, &|_: &str| {})
        })
        .map_err(err)?;
    trial_list(py, results)
}

/// The trials of a protocol file (brachium-protocol/1) on `model`, or on the
/// model the protocol names when `model` is None: a list of trial dicts.
#[pyfunction]
#[pyo3(signature = (protocol, model = None))]
pub fn run_protocol<'py>(py: Python<'py>, protocol: PathBuf, model: Option<&PyModel>) -> PyResult<Bound<'py, PyList>> {
    let p = ProtocolFile::load(&protocol).map_err(err)?;
    let dir = protocol.parent().unwrap_or(std::path::Path::new(".")).to_path_buf();
    let m = match model {
        Some(m) => m.inner.clone(),
        None => {
            let d = p
                .model
                .as_ref()
                .map(|m| dir.join(m))
                .ok_or_else(|| invalid("model", format!("{} names no model", protocol.display()), "pass model=brachium.Model.load(...) or set model = \"DIR\" in the protocol"))?;
            std::sync::Arc::new(brachium::model::Model::load(&d).map_err(err)?)
        }
    };
    let results = py
        .detach(|| {
            let mut cache = TableCache::default();
            brachium::session::run_trials(&m, &p, &dir, &mut cache, &|_: &str| {})
        })
        .map_err(err)?;
    trial_list(py, results)
}
