//! CSV output of a trial: one row per recorded step.

use std::path::Path;

use crate::error::{Error, Result};
use crate::sim::TrialResult;

/// Column names, in file order.
pub fn header(res: &TrialResult) -> Vec<String> {
    let mut h: Vec<String> = ["time_s", "elbow_deg", "elbow_velocity_dps", "torque_nm", "mtc_torque_nm"].iter().map(|s| s.to_string()).collect();
    for n in &res.mtc_names {
        h.push(format!("{n}_excitation"));
        h.push(format!("{n}_activation"));
        h.push(format!("{n}_force_n"));
        h.push(format!("{n}_length_m"));
        h.push(format!("{n}_fiber_length_m"));
    }
    for (n, _) in &res.measured {
        h.push(n.clone());
    }
    h
}

/// Write `res` to CSV at `path` (refusing to replace a file brachium did not
/// write; through a temporary file renamed into place).
pub fn write(res: &TrialResult, path: &Path, force: bool) -> Result<()> {
    crate::safe_write::check_overwrite_data(path, force)?;
    let mut bytes = Vec::new();
    write_to(res, &mut bytes, &path.display().to_string())?;
    crate::safe_write::write_atomic(path, &bytes)
}

/// Write `res` as CSV to any writer (`label` names it in errors).
pub fn write_to<W: std::io::Write>(res: &TrialResult, out: W, label: &str) -> Result<()> {
    let mut w = csv::Writer::from_writer(out);
    let err = |e: csv::Error| Error::parse(label, e);
    w.write_record(header(res)).map_err(err)?;
    let m = res.mtc_names.len();
    let mut rec: Vec<String> = Vec::new();
    for r in 0..res.len() {
        rec.clear();
        rec.push(format!("{:.6}", res.time[r]));
        rec.push(format!("{:.6}", res.elbow[r].to_degrees()));
        rec.push(format!("{:.6}", res.elbow_velocity[r].to_degrees()));
        rec.push(format!("{:.6}", res.torque[r]));
        rec.push(format!("{:.6}", res.mtc_torque[r]));
        for k in 0..m {
            let i = r * m + k;
            rec.push(format!("{:.6}", res.excitation[i]));
            rec.push(format!("{:.6}", res.activation[i]));
            rec.push(format!("{:.6}", res.force[i]));
            rec.push(format!("{:.9}", res.length[i]));
            rec.push(format!("{:.9}", res.fiber_length[i]));
        }
        for (_, v) in &res.measured {
            rec.push(v.get(r).map(|x| format!("{x:.6}")).unwrap_or_default());
        }
        w.write_record(&rec).map_err(err)?;
    }
    w.flush().map_err(|e| Error::io(label, e))
}

/// Column names of an ergometer run's CSV.
pub const ERGOMETER_HEADER: &[&str] = &[
    "time_s",
    "length_m",
    "speed_mps",
    "stimulus",
    "activation",
    "state",
    "force_n",
    "ce_force_n",
    "pee_force_n",
    "see_force_n",
    "damping_force_n",
    "fiber_length_m",
    "fiber_velocity_mps",
    "tendon_length_m",
    "ce_power_w",
    "mtc_power_w",
];

/// Write an ergometer run as CSV to any writer (`label` names it in errors).
pub fn write_ergometer<W: std::io::Write>(run: &crate::sim::ergometer::ErgometerRun, out: W, label: &str) -> Result<()> {
    let mut w = csv::Writer::from_writer(out);
    let err = |e: csv::Error| Error::parse(label, e);
    w.write_record(ERGOMETER_HEADER).map_err(err)?;
    for i in 0..run.time.len() {
        let o = &run.output[i];
        let row = [
            run.time[i],
            run.length[i],
            run.speed[i],
            run.stimulus[i],
            run.activation[i],
            run.state[i],
            o.force,
            o.ce_force,
            o.pee_force,
            o.see_force,
            o.damping_force,
            o.fiber_length,
            o.fiber_velocity,
            o.tendon_length,
            o.ce_power,
            o.mtc_power,
        ];
        w.write_record(row.iter().map(|v| format!("{v:.9e}"))).map_err(err)?;
    }
    w.flush().map_err(|e| Error::io(label, e))
}
