//! Synthetic sessions, calibration and discovery from Python: the results
//! as dicts (the same content as `calibration.json` and `discovery.json`),
//! the report files written when an output directory is given.

use std::path::PathBuf;

use pyo3::prelude::*;
use pyo3::types::PyDict;

use brachium::fitting::calibration::{self, CalibrationConfig};
use brachium::fitting::discovery;
use brachium::fitting::synthetic;
use brachium::model::Model;

use crate::convert::{err, invalid, json_value};
use crate::model::PyModel;

/// The model to work on: the given one, or the embedded arm26.
fn model_or_arm26(model: Option<&PyModel>) -> PyResult<std::sync::Arc<Model>> {
    match model {
        Some(m) => Ok(m.inner.clone()),
        None => Ok(crate::model::arm26()?.inner),
    }
}

/// Session paths from a path or a list of paths.
fn session_paths(session: &Bound<'_, PyAny>) -> PyResult<Vec<PathBuf>> {
    if let Ok(p) = session.extract::<PathBuf>() {
        return Ok(vec![p]);
    }
    session.extract::<Vec<PathBuf>>().map_err(|_| invalid("session", "neither a path nor a list of paths", "give a session directory or a list of trial sidecars (.toml)"))
}

/// The hidden effects `synth_session` can write: (name, default value, what the value means).
#[pyfunction]
pub fn hidden_effects() -> Vec<(String, f64, String)> {
    synthetic::HIDDEN_EFFECTS.iter().map(|h| (h.name.to_string(), h.default_value, h.value_meaning.to_string())).collect()
}

/// Write a synthetic measured session (30 trial sidecars with data and raw
/// EMG CSVs, session order and rests) of a subject with one hidden effect
/// `effect` (`NAME[=VALUE]`, see `hidden_effects()`), EMG and noise from
/// `seed`, into `out`. Returns the sidecar paths.
#[pyfunction]
#[pyo3(signature = (out, effect = "none", seed = 7, noise_nm = 0.3, model = None, force = false))]
pub fn synth_session(py: Python<'_>, out: PathBuf, effect: &str, seed: u64, noise_nm: f64, model: Option<&PyModel>, force: bool) -> PyResult<Vec<PathBuf>> {
    if !(noise_nm.is_finite() && (0.0..=50.0).contains(&noise_nm)) {
        return Err(invalid("noise_nm", noise_nm, "give the torque noise SD in N m, within 0–50"));
    }
    let m = model_or_arm26(model)?;
    let (hidden, value) = synthetic::parse_hidden_effect(effect).map_err(|e| err(e.relabel("<hidden effect>", "<argument effect>")))?;
    let subject = synthetic::SyntheticSubject { torque_noise_nm: noise_nm, ..synthetic::benchmark_subject(&hidden, value, seed).map_err(err)? };
    py.detach(|| synthetic::write_session(&m, &subject, &synthetic::discovery_session(&m, seed), &out, force)).map_err(err)
}

/// The model, the trials and the calibration configuration.
fn load(
    py: Python<'_>,
    session: &Bound<'_, PyAny>,
    model: Option<&PyModel>,
    config: Option<PathBuf>,
    chain: Option<brachium::emg::ChainPreset>,
) -> PyResult<(std::sync::Arc<Model>, Vec<brachium::protocol::trial::Trial>, CalibrationConfig)> {
    let m = model_or_arm26(model)?;
    let paths = session_paths(session)?;
    let trials = py.detach(|| brachium::protocol::trial::load_session(&paths, &m, chain)).map_err(err)?;
    let cfg = config.map(|p| CalibrationConfig::load(&p, &m)).transpose().map_err(err)?.unwrap_or_else(CalibrationConfig::default_config);
    Ok((m, trials, cfg))
}

/// Calibrate a model (default: the embedded arm26) to a session (a
/// directory of brachium-trial/1 sidecars or a list of them) with a
/// calibration file `config` (default: seed 003's parameter set). Returns
/// the result as a dict (`estimates`, `trials`, `objective`, …, as
/// calibration.json); with `out`, also writes the calibrated model,
/// calibration.json, report.md and plots/ there.
#[pyfunction]
#[pyo3(signature = (session, model = None, config = None, out = None, force = false))]
pub fn calibrate<'py>(py: Python<'py>, session: &Bound<'py, PyAny>, model: Option<&PyModel>, config: Option<PathBuf>, out: Option<PathBuf>, force: bool) -> PyResult<Bound<'py, PyAny>> {
    let (m, trials, cfg) = load(py, session, model, config, None)?;
    let r = py
        .detach(|| -> brachium::Result<_> {
            let replays = calibration::prepare(&m, &trials, cfg.replay_dt_s)?;
            let r = calibration::calibrate_replays(&m, &replays, &cfg, &|_, _| {})?;
            if let Some(out) = &out {
                let sims = calibration::replay_estimates(&m, replays, &cfg, &r)?;
                calibration::report::write_all(&m, &r, &sims, out, force)?;
            }
            Ok(r)
        })
        .map_err(err)?;
    json_value(py, &r, "calibration result")
}

/// The discrepancy workflow on a session (see `brachium discover`): the
/// result as a dict — `answer` (`kind`: `missing`, `no_missing_effect` or
/// `ambiguous`), `answer_label` (`history`, `none`, `delay or …`), the
/// candidate tests, the baseline and improved calibrations, the held-out
/// RMSE before and after, the phases and timings (as discovery.json); with
/// `out`, also writes discovery.md, the plots and the model with the
/// missing effect switched on. `envelope`: the EMG chain the raw EMG is
/// processed with (`sanger2007`, `seed003`, `ceinms`, `hof1981`, or `trial`
/// for each file's own). `screened` (candidates recalibrated per round),
/// `max_effects` and `refine_evals` default to the benchmark's settings
/// (6, 2, 300); smaller values trade the decision's reach for time.
#[pyfunction]
#[pyo3(signature = (session, model = None, config = None, out = None, envelope = "sanger2007", force = false, screened = None, max_effects = None, refine_evals = None))]
#[allow(clippy::too_many_arguments)]
pub fn discover<'py>(
    py: Python<'py>,
    session: &Bound<'py, PyAny>,
    model: Option<&PyModel>,
    config: Option<PathBuf>,
    out: Option<PathBuf>,
    envelope: &str,
    force: bool,
    screened: Option<usize>,
    max_effects: Option<usize>,
    refine_evals: Option<usize>,
) -> PyResult<Bound<'py, PyDict>> {
    let chain = match envelope {
        "trial" => None,
        name => Some(name.parse::<brachium::emg::ChainPreset>().map_err(|e| invalid("envelope", e, "use trial or a chain preset (sanger2007, seed003, ceinms, hof1981)"))?),
    };
    let (m, trials, cfg) = load(py, session, model, config, chain)?;
    let mut options = discovery::DiscoveryOptions { envelope: chain, ..Default::default() };
    for (name, value, slot) in [("screened", screened, &mut options.screened), ("max_effects", max_effects, &mut options.max_effects), ("refine_evals", refine_evals, &mut options.refine_evals)] {
        if let Some(v) = value {
            if v == 0 || v > 100_000 {
                return Err(invalid(name, v, "give a count of at least 1"));
            }
            *slot = v;
        }
    }
    let d = py
        .detach(|| -> brachium::Result<_> {
            let d = discovery::discover(&m, &trials, &cfg, &options, &|_| {})?;
            if let Some(out) = &out {
                discovery::report::write_outputs(&m, &d, out, force)?;
            }
            Ok(d)
        })
        .map_err(err)?;
    let v = json_value(py, &d, "discovery result")?.cast_into::<PyDict>()?;
    v.set_item("answer_label", d.answer.label())?;
    Ok(v)
}
