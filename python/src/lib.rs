//! `brachium._native`: the Python extension module behind the `brachium`
//! package. Thin bindings over the Rust crate, one concept per module:
//!
//! * [`model`] — loading a model, geometry queries;
//! * [`protocols`] — isometric, isokinetic and session runs to dicts of arrays;
//! * [`simulation`] — a step-wise simulation and a batch of them (Gymnasium);
//! * [`fitting`] — synthetic sessions, calibration and discovery;
//! * [`convert`] — results to numpy arrays, errors to Python exceptions.
//!
//! Units are SI (m, N, s, rad), as inside brachium; names carry the unit.

mod convert;
mod fitting;
mod model;
mod protocols;
mod simulation;

use pyo3::prelude::*;

/// Key brachium's on-disk geometry-table cache on this extension module's
/// file (not the Python interpreter's), so a rebuilt module never reads a
/// table an older one wrote.
#[pyfunction]
fn _set_code_file(path: std::path::PathBuf) {
    brachium::geometry::table_cache::set_code_file(path);
}

/// The extension module.
#[pymodule]
fn _native(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add("BrachiumError", m.py().get_type::<convert::BrachiumError>())?;
    m.add_class::<model::PyModel>()?;
    m.add_class::<simulation::PySimulation>()?;
    m.add_class::<simulation::PySimulationBatch>()?;
    m.add_function(wrap_pyfunction!(_set_code_file, m)?)?;
    m.add_function(wrap_pyfunction!(protocols::isometric, m)?)?;
    m.add_function(wrap_pyfunction!(protocols::isokinetic, m)?)?;
    m.add_function(wrap_pyfunction!(protocols::builtin_session, m)?)?;
    m.add_function(wrap_pyfunction!(protocols::run_protocol, m)?)?;
    m.add_function(wrap_pyfunction!(fitting::synth_session, m)?)?;
    m.add_function(wrap_pyfunction!(fitting::calibrate, m)?)?;
    m.add_function(wrap_pyfunction!(fitting::discover, m)?)?;
    m.add_function(wrap_pyfunction!(fitting::hidden_effects, m)?)?;
    m.add("__version__", env!("CARGO_PKG_VERSION"))?;
    Ok(())
}
