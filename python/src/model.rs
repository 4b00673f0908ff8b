//! `brachium.Model`: a loaded model (shared, immutable) with its geometry
//! tables, and the geometry queries (MTC lengths and elbow lever arms).

use std::path::{Path, PathBuf};
use std::sync::{Arc, Mutex};

use numpy::PyReadonlyArray1;
use pyo3::prelude::*;
use pyo3::types::PyDict;

use brachium::geometry::table_cache::TableCache;
use brachium::geometry::{JointTable, LengthConvention};
use brachium::model::Model;

use crate::convert::{array1, array2, err, invalid};

/// The shipped arm26 model (OpenSim's arm26 with brachioradialis from
/// MoBL-ARMS; credits in the model file), embedded in the module.
const ARM26_MODEL: &str = include_str!("../../models/arm26/model.toml");
/// The arm26 URDF the model file names.
const ARM26_URDF: &str = include_str!("../../models/arm26/arm26.urdf");

/// A brachium model: links, coordinates, wrap objects and MTCs (immutable;
/// simulations share it).
#[pyclass(name = "Model", module = "brachium", frozen)]
pub struct PyModel {
    /// The model.
    pub inner: Arc<Model>,
    /// Geometry tables per shoulder angle, built once (or read from the disk cache).
    tables: Mutex<TableCache>,
}

impl PyModel {
    /// Wrap a loaded model.
    pub fn new(m: Model) -> Self {
        PyModel { inner: Arc::new(m), tables: Mutex::new(TableCache::default()) }
    }

    /// The geometry table with the shoulder at `shoulder_rad`.
    pub fn table(&self, shoulder_rad: f64) -> PyResult<Arc<JointTable>> {
        let mut t = self.tables.lock().map_err(|_| invalid("model", "the table cache was poisoned by a panic", "load the model again"))?;
        t.get(&self.inner, shoulder_rad).map_err(err)
    }

    /// Check a shoulder angle against the model.
    pub fn check_shoulder(&self, shoulder_rad: f64) -> PyResult<()> {
        if !shoulder_rad.is_finite() {
            return Err(invalid("shoulder_rad", format!("{shoulder_rad}"), "give the shoulder elevation in radians"));
        }
        match self.inner.shoulder_coordinate() {
            Some(s) => {
                let r = self.inner.coordinates[s].range;
                if shoulder_rad < r[0] - 1e-9 || shoulder_rad > r[1] + 1e-9 {
                    return Err(invalid("shoulder_rad", format!("{shoulder_rad} rad is outside the shoulder's range [{:.3}, {:.3}] rad", r[0], r[1]), "choose an angle inside it"));
                }
                Ok(())
            }
            None if shoulder_rad != 0.0 => Err(invalid("shoulder_rad", "the model has no shoulder coordinate", "leave shoulder_rad at 0")),
            None => Ok(()),
        }
    }

    /// Check elbow angles against the elbow's range.
    pub fn check_elbow(&self, elbow_rad: &[f64], argument: &str) -> PyResult<()> {
        let r = self.inner.coordinates[self.inner.elbow_coordinate()].range;
        if let Some(a) = elbow_rad.iter().find(|a| !(a.is_finite() && **a >= r[0] - 1e-9 && **a <= r[1] + 1e-9)) {
            return Err(invalid(
                argument,
                format!("{a} rad is outside the elbow's range [{:.4}, {:.4}] rad", r[0], r[1]),
                "give elbow angles in radians inside the range (numpy.radians converts degrees)",
            ));
        }
        Ok(())
    }
}

/// The shipped arm26 model, embedded; its mesh paths resolve against the
/// repository the package was built from.
pub fn arm26() -> PyResult<PyModel> {
    let base = Path::new(env!("CARGO_MANIFEST_DIR")).join("../models/arm26");
    Model::from_texts(ARM26_MODEL, ARM26_URDF, &base, "<embedded arm26 model.toml>").map(PyModel::new).map_err(err)
}

#[pymethods]
impl PyModel {
    /// Load a model directory (`DIR/model.toml` and the URDF it names) or a model file.
    #[staticmethod]
    fn load(path: PathBuf) -> PyResult<Self> {
        Model::load(&path).map(PyModel::new).map_err(err)
    }

    /// The shipped arm26 model (7 MTCs: TRIlong, TRIlat, TRImed, BIClong,
    /// BICshort, BRA, BRD), embedded in the package.
    #[staticmethod]
    #[pyo3(name = "arm26")]
    fn py_arm26() -> PyResult<Self> {
        arm26()
    }

    /// Model name.
    #[getter]
    fn name(&self) -> String {
        self.inner.name.clone()
    }

    /// MTC names, in model order (the order of every per-MTC array).
    #[getter]
    fn mtc_names(&self) -> Vec<String> {
        self.inner.mtcs.iter().map(|m| m.name.clone()).collect()
    }

    /// MTC groups (`flexors`, `extensors`, …) per MTC.
    #[getter]
    fn mtc_groups(&self) -> Vec<Vec<String>> {
        self.inner.mtcs.iter().map(|m| m.groups.clone()).collect()
    }

    /// Maximum isometric force of each MTC (N).
    #[getter]
    fn max_isometric_force_n(&self) -> Vec<f64> {
        self.inner.mtcs.iter().map(|m| m.hill.max_isometric_force).collect()
    }

    /// Optimal fibre length of each MTC (m).
    #[getter]
    fn optimal_fiber_length_m(&self) -> Vec<f64> {
        self.inner.mtcs.iter().map(|m| m.hill.optimal_fiber_length).collect()
    }

    /// Tendon slack length of each MTC (m).
    #[getter]
    fn tendon_slack_length_m(&self) -> Vec<f64> {
        self.inner.mtcs.iter().map(|m| m.hill.tendon_slack_length).collect()
    }

    /// Coordinate names.
    #[getter]
    fn coordinate_names(&self) -> Vec<String> {
        self.inner.coordinates.iter().map(|c| c.name.clone()).collect()
    }

    /// The elbow's range [min, max] (rad).
    #[getter]
    fn elbow_range_rad(&self) -> [f64; 2] {
        self.inner.coordinates[self.inner.elbow_coordinate()].range
    }

    /// MTC lengths and elbow lever arms (tendon-displacement, r = −∂L/∂q) at
    /// the elbow angles `elbow_rad`, the shoulder at `shoulder_rad`: a dict
    /// with `elbow_rad` (n,), `length_m` and `lever_arm_m` (n × MTCs).
    /// `opensim46_lengths` reproduces OpenSim 4.6's lengths for paths with
    /// several wraps.
    #[pyo3(signature = (elbow_rad, shoulder_rad = 0.0, opensim46_lengths = false))]
    fn geometry<'py>(&self, py: Python<'py>, elbow_rad: PyReadonlyArray1<'py, f64>, shoulder_rad: f64, opensim46_lengths: bool) -> PyResult<Bound<'py, PyDict>> {
        let angles = elbow_rad.as_slice()?.to_vec();
        self.check_elbow(&angles, "elbow_rad")?;
        self.check_shoulder(shoulder_rad)?;
        let m = &self.inner;
        let mut q = m.default_pose();
        if let Some(s) = m.shoulder_coordinate() {
            q[s] = shoulder_rad;
        }
        let convention = if opensim46_lengths { LengthConvention::OpenSim46 } else { LengthConvention::Consistent };
        let rows = py.detach(|| brachium::geometry::sweep(m, &q, m.elbow_coordinate(), &angles, convention));
        let n = m.mtcs.len();
        let (mut lengths, mut arms) = (Vec::with_capacity(rows.len() * n), Vec::with_capacity(rows.len() * n));
        for row in rows {
            for (l, r) in row {
                lengths.push(l);
                arms.push(r);
            }
        }
        let d = PyDict::new(py);
        d.set_item("elbow_rad", array1(py, angles))?;
        d.set_item("length_m", array2(py, lengths, n)?)?;
        d.set_item("lever_arm_m", array2(py, arms, n)?)?;
        Ok(d)
    }

    fn __repr__(&self) -> String {
        format!("brachium.Model({:?}: {} coordinates, {} MTCs)", self.inner.name, self.inner.coordinates.len(), self.inner.mtcs.len())
    }
}
