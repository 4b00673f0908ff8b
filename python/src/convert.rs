//! Conversions at the Python edge: brachium errors to a Python exception,
//! trial results to dicts of numpy arrays, level specifications to values.

use numpy::{PyArray1, PyArrayMethods};
use pyo3::create_exception;
use pyo3::exceptions::PyValueError;
use pyo3::prelude::*;
use pyo3::types::{PyDict, PyString};

use brachium::model::Model;
use brachium::sim::TrialResult;

create_exception!(brachium, BrachiumError, PyValueError, "An error brachium reports: the message names the file or argument, the field, the problem and the fix.");

/// A brachium error as a Python `BrachiumError` (a `ValueError`).
pub fn err(e: brachium::Error) -> PyErr {
    BrachiumError::new_err(e.to_string())
}

/// A bad argument of the Python API as a `BrachiumError` naming it and the fix.
pub fn invalid(argument: &str, problem: impl std::fmt::Display, fix: &str) -> PyErr {
    BrachiumError::new_err(format!("argument `{argument}`: {problem}; {fix}"))
}

/// A 1-D float64 array.
pub fn array1<'py>(py: Python<'py>, v: Vec<f64>) -> Bound<'py, PyArray1<f64>> {
    PyArray1::from_vec(py, v)
}

/// A row-major (rows × cols) float64 array from a flat vector.
pub fn array2<'py>(py: Python<'py>, v: Vec<f64>, cols: usize) -> PyResult<Bound<'py, PyAny>> {
    let rows = v.len().checked_div(cols).unwrap_or(0);
    Ok(PyArray1::from_vec(py, v).reshape([rows, cols])?.into_any())
}

/// A trial's time series as a dict of numpy arrays (SI units; per-MTC series
/// are (rows × MTCs), columns in `mtc_names` order).
pub fn trial_dict<'py>(py: Python<'py>, r: TrialResult) -> PyResult<Bound<'py, PyDict>> {
    let d = PyDict::new(py);
    let m = r.mtc_names.len();
    d.set_item("name", &r.name)?;
    d.set_item("mtc_names", &r.mtc_names)?;
    d.set_item("time_s", array1(py, r.time))?;
    d.set_item("elbow_rad", array1(py, r.elbow))?;
    d.set_item("elbow_speed_rad_s", array1(py, r.elbow_velocity))?;
    d.set_item("torque_nm", array1(py, r.torque))?;
    d.set_item("mtc_torque_nm", array1(py, r.mtc_torque))?;
    d.set_item("excitation", array2(py, r.excitation, m)?)?;
    d.set_item("activation", array2(py, r.activation, m)?)?;
    d.set_item("force_n", array2(py, r.force, m)?)?;
    d.set_item("length_m", array2(py, r.length, m)?)?;
    d.set_item("fiber_length_m", array2(py, r.fiber_length, m)?)?;
    d.set_item("lever_arm_m", array2(py, r.lever_arm, m)?)?;
    let measured = PyDict::new(py);
    for (name, v) in r.measured {
        measured.set_item(name, array1(py, v))?;
    }
    d.set_item("measured", measured)?;
    Ok(d)
}

/// One value per MTC from a level specification: a string
/// `GROUP=VALUE,…` (GROUP: an MTC name, a group such as `flexors`, or `all`;
/// the others 0), or a sequence with one value in [0, 1] per MTC.
pub fn levels(model: &Model, spec: &Bound<'_, PyAny>, argument: &str) -> PyResult<Vec<f64>> {
    if let Ok(s) = spec.cast::<PyString>() {
        return brachium::session::levels(model, &s.to_cow()?, 0.0).map_err(|e| err(e.relabel("<levels>", &format!("<argument {argument}>"))));
    }
    let v: Vec<f64> = spec.extract().map_err(|_| invalid(argument, "neither a `GROUP=VALUE,…` string nor a sequence of numbers", "e.g. \"flexors=1\" or one value per MTC"))?;
    check_per_mtc(model, &v, argument)?;
    Ok(v)
}

/// Check one value in [0, 1] per MTC.
pub fn check_per_mtc(model: &Model, v: &[f64], argument: &str) -> PyResult<()> {
    if v.len() != model.mtcs.len() {
        let names: Vec<&str> = model.mtcs.iter().map(|m| m.name.as_str()).collect();
        return Err(invalid(argument, format!("{} values for {} MTCs", v.len(), model.mtcs.len()), &format!("give one value per MTC, in the order {}", names.join(", "))));
    }
    if let Some((k, x)) = v.iter().enumerate().find(|(_, x)| !(0.0..=1.0).contains(*x)) {
        return Err(invalid(argument, format!("value {x} for {} is outside [0, 1]", model.mtcs[k].name), "excitations and activations lie in [0, 1]"));
    }
    Ok(())
}

/// A JSON-serialisable value as a Python object (through `json.loads`).
pub fn json_value<'py>(py: Python<'py>, v: &impl serde::Serialize, what: &str) -> PyResult<Bound<'py, PyAny>> {
    let text = serde_json::to_string(v).map_err(|e| invalid(what, e, "report this as a bug"))?;
    py.import("json")?.call_method1("loads", (text,))
}
