//! OpenSim Storage files of a trial (`.sto`, `.mot`), in the layout OpenSim
//! 4.6's `STOFileAdapter` and `TimeSeriesTable` read: a header of `key=value`
//! lines (`version=1`, `nRows`, `nColumns`, `inDegrees`) closed by
//! `endheader`, then tab-separated columns with `time` first.
//!
//! Four files per trial, named `<trial>_<kind>`:
//! * `_states.sto` — OpenSim state paths: `/jointset/<joint>/<coordinate>/value`
//!   and `/speed` (rad, rad/s; every coordinate, locked ones constant), and per
//!   MTC `/forceset/<name>/activation` and `/forceset/<name>/fiber_length` (m);
//! * `_kinematics.mot` — coordinate values in degrees (`inDegrees=yes`), as
//!   OpenSim's motion files;
//! * `_controls.sto` — `/forceset/<name>`: each MTC's excitation;
//! * `_forces.sto` — `<name>`: each MTC's tendon force (N, as OpenSim's
//!   ForceReporter labels actuators), `<name>_moment_arm_m`, the net MTC
//!   torque `elbow_mtc_torque_nm` and the dynamometer torque
//!   `dynamometer_torque_nm` (N m, flexion positive).
//!
//! Values are written with Rust's shortest exact form, so a reader gets
//! back the f64 brachium computed. `tools/opensim/storage_exchange.py` reads
//! these files with OpenSim 4.6 and writes what it read as a fixture.

use std::fmt::Write as _;
use std::path::{Path, PathBuf};

use crate::error::{Error, Result};
use crate::model::Model;
use crate::sim::TrialResult;

/// One table: its name, whether angles are in degrees, column labels (after
/// `time`) and rows (time first).
struct Table {
    name: String,
    in_degrees: bool,
    labels: Vec<String>,
    rows: Vec<Vec<f64>>,
}

impl Table {
    /// The file's text.
    fn text(&self) -> String {
        let mut s = String::new();
        let _ = writeln!(s, "{}", self.name);
        let _ = writeln!(s, "version=1");
        let _ = writeln!(s, "nRows={}", self.rows.len());
        let _ = writeln!(s, "nColumns={}", self.labels.len() + 1);
        let _ = writeln!(s, "inDegrees={}", if self.in_degrees { "yes" } else { "no" });
        let _ = writeln!(s, "source={} {}", crate::safe_write::MARK, env!("CARGO_PKG_VERSION"));
        let _ = writeln!(s, "endheader");
        s.push_str("time");
        for l in &self.labels {
            s.push('\t');
            s.push_str(l);
        }
        s.push('\n');
        for r in &self.rows {
            for (i, v) in r.iter().enumerate() {
                if i > 0 {
                    s.push('\t');
                }
                let _ = write!(s, "{v:?}");
            }
            s.push('\n');
        }
        s
    }
}

/// The coordinate values of every row: the elbow from the result, every
/// other coordinate held at `pose` (rad; the locked shoulder).
fn coordinate_rows(model: &Model, res: &TrialResult, pose: &[f64]) -> Vec<Vec<f64>> {
    let elbow = model.elbow_coordinate();
    (0..res.len())
        .map(|r| {
            let mut q = pose.to_vec();
            q[elbow] = res.elbow[r];
            q
        })
        .collect()
}

/// The four tables of a trial (see the module docs).
fn tables(model: &Model, res: &TrialResult, pose: &[f64]) -> Vec<(&'static str, Table)> {
    let elbow = model.elbow_coordinate();
    let path = |c: usize| format!("/jointset/{}/{}", model.joints[model.coordinates[c].joint].name, model.coordinates[c].name);
    let nc = model.coordinates.len();
    let m = res.mtc_names.len();
    let q = coordinate_rows(model, res, pose);
    let per_mtc = |series: &[f64], r: usize| -> Vec<f64> { series[r * m..(r + 1) * m].to_vec() };
    let mut states = Table { name: format!("{}_states", res.name), in_degrees: false, labels: Vec::new(), rows: Vec::new() };
    for c in 0..nc {
        states.labels.push(format!("{}/value", path(c)));
        states.labels.push(format!("{}/speed", path(c)));
    }
    for n in &res.mtc_names {
        states.labels.push(format!("/forceset/{n}/activation"));
        states.labels.push(format!("/forceset/{n}/fiber_length"));
    }
    let mut kin = Table { name: format!("{}_kinematics", res.name), in_degrees: true, labels: model.coordinates.iter().map(|c| c.name.clone()).collect(), rows: Vec::new() };
    let mut controls = Table { name: format!("{}_controls", res.name), in_degrees: false, labels: res.mtc_names.iter().map(|n| format!("/forceset/{n}")).collect(), rows: Vec::new() };
    let mut forces = Table { name: format!("{}_forces", res.name), in_degrees: false, labels: res.mtc_names.clone(), rows: Vec::new() };
    forces.labels.extend(res.mtc_names.iter().map(|n| format!("{n}_moment_arm_m")));
    forces.labels.extend(["elbow_mtc_torque_nm".to_string(), "dynamometer_torque_nm".to_string()]);
    for r in 0..res.len() {
        let t = res.time[r];
        let mut row = vec![t];
        for c in 0..nc {
            row.push(q[r][c]);
            row.push(if c == elbow { res.elbow_velocity[r] } else { 0.0 });
        }
        for k in 0..m {
            row.push(res.activation[r * m + k]);
            row.push(res.fiber_length[r * m + k]);
        }
        states.rows.push(row);
        kin.rows.push(std::iter::once(t).chain(q[r].iter().map(|v| v.to_degrees())).collect());
        controls.rows.push(std::iter::once(t).chain(per_mtc(&res.excitation, r)).collect());
        forces.rows.push(std::iter::once(t).chain(per_mtc(&res.force, r)).chain(per_mtc(&res.lever_arm, r)).chain([res.mtc_torque[r], res.torque[r]]).collect());
    }
    vec![("states.sto", states), ("kinematics.mot", kin), ("controls.sto", controls), ("forces.sto", forces)]
}

/// The files [`write_trial`] writes for `res` in `dir`.
pub fn trial_paths(res: &TrialResult, dir: &Path) -> Vec<PathBuf> {
    ["states.sto", "kinematics.mot", "controls.sto", "forces.sto"].iter().map(|k| dir.join(format!("{}_{k}", res.name))).collect()
}

/// Write a trial's four Storage files into `dir` (see the module docs);
/// `pose` holds every coordinate's value (rad) for the ones the trial did
/// not move (the locked shoulder). Each file is refused unless missing,
/// written by brachium or `force`d, and written atomically. Returns the paths.
pub fn write_trial(model: &Model, res: &TrialResult, pose: &[f64], dir: &Path, force: bool) -> Result<Vec<PathBuf>> {
    if pose.len() != model.coordinates.len() {
        return Err(Error::invalid("<storage>", "pose", format!("{} values for {} coordinates", pose.len(), model.coordinates.len()), "give one value per coordinate"));
    }
    let paths = trial_paths(res, dir);
    for p in &paths {
        crate::safe_write::check_overwrite_data(p, force)?;
    }
    std::fs::create_dir_all(dir).map_err(|e| Error::io(dir, e))?;
    for ((_, table), p) in tables(model, res, pose).into_iter().zip(&paths) {
        crate::safe_write::write_atomic(p, table.text().as_bytes())?;
    }
    Ok(paths)
}
