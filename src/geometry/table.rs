//! Tabulated geometry for a one-coordinate arm (every other coordinate
//! locked): per MTC, the path length and its slope at nodes every
//! `step` rad, from the exact paths, interpolated by cubic Hermite splines,
//! and the line of action of the path force on the distal body.
//!
//! This is what makes the step loop fast: CEINMS tabulates MTC kinematics
//! with multidimensional splines for the same reason (Sartori et al. 2012).
//! Exact nodes mean L and r are exact there; between nodes the Hermite error
//! is h⁴|L⁗|/384 in length and ~h³|L⁗|/24 in lever arm (h = 0.5°: below
//! 1e-11 m and 1e-8 m for arm26), larger only next to a wrap's engagement,
//! where L is C¹ (tested against the exact geometry).
//!
//! Actuation from the table: the force of every path segment that crosses
//! the coordinate's joint acts along the segment's line; a rigid body does
//! not distinguish where on that line it is applied, so the table keeps the
//! segment's distal end point (a fixed path point) and the unit direction
//! towards its proximal end, both in the distal link's frame, and applies
//! +F at that point on the distal body and −F at the same point on the
//! proximal body. Its lever arm ((p − o) × û)·a is the lever arm the plant
//! sees; [`JointTable::lever_arm`] returns exactly that.

use nalgebra::{Unit, Vector3};

use super::kinematics::{LinkPoses, is_below};
use super::lever_arm::LeverArmScratch;
use super::path::{PathState, PointKind};
use rayon::prelude::*;

use crate::error::{Error, Result};
use crate::model::{JointKind, Model};

/// Node spacing of the tabulated geometry (rad): 0.5°.
pub const TABLE_STEP: f64 = 0.5 * std::f64::consts::PI / 180.0;

/// The line of action of one MTC's joint-crossing segment.
#[derive(Debug, Clone)]
pub struct ForceLine {
    /// Distal link (below the joint).
    pub distal: usize,
    /// Proximal link (above the joint) the reaction acts on.
    pub proximal: usize,
    /// Distal end point in the distal link frame (m).
    pub point: Vector3<f64>,
    /// Unit direction towards the proximal end, distal link frame, per node.
    dirs: Vec<Vector3<f64>>,
}

impl ForceLine {
    /// From its parts (as [`super::table_cache`] reads them).
    pub(super) fn from_parts(distal: usize, proximal: usize, point: Vector3<f64>, dirs: Vec<Vector3<f64>>) -> Self {
        Self { distal, proximal, point, dirs }
    }

    /// Unit direction towards the proximal end at each node (distal link frame).
    pub fn dirs(&self) -> &[Vector3<f64>] {
        &self.dirs
    }
}

/// Tabulated geometry of one MTC.
#[derive(Debug, Clone)]
pub struct MtcTable {
    length: Vec<f64>,
    slope: Vec<f64>,
    /// Line of action, if the path crosses the joint.
    pub line: Option<ForceLine>,
}

impl MtcTable {
    /// From its parts (as [`super::table_cache`] reads them).
    pub(super) fn from_parts(length: Vec<f64>, slope: Vec<f64>, line: Option<ForceLine>) -> Self {
        Self { length, slope, line }
    }

    /// Length at each node (m).
    pub fn lengths(&self) -> &[f64] {
        &self.length
    }

    /// dL/dq at each node (m/rad).
    pub fn slopes(&self) -> &[f64] {
        &self.slope
    }
}

/// Tabulated geometry of every MTC over one coordinate.
#[derive(Debug, Clone)]
pub struct JointTable {
    /// The tabulated coordinate.
    pub coordinate: usize,
    /// Coordinates at which the table was built (the tabulated one varies).
    pub base: Vec<f64>,
    /// First node (rad).
    pub q0: f64,
    /// Node spacing (rad).
    pub step: f64,
    /// Per MTC.
    pub mtcs: Vec<MtcTable>,
    axis_child: Unit<Vector3<f64>>,
    child: usize,
}

/// Length, slope and line of action of MTC `k` at the `n` nodes q0 + i·step
/// of `coordinate` (the others at `base`).
fn tabulate_mtc(model: &Model, base: &[f64], coordinate: usize, q0: f64, step: f64, n: usize, k: usize) -> Result<MtcTable> {
    let joint = &model.joints[model.coordinates[coordinate].joint];
    let jdx = model.coordinates[coordinate].joint;
    let mtc = &model.mtcs[k];
    let mut q = base.to_vec();
    let mut poses = LinkPoses::new(model);
    let mut scratch = LeverArmScratch::new(model, &mtc.path);
    let mut path = PathState::new(&mtc.path);
    let (mut length, mut slope) = (Vec::with_capacity(n), Vec::with_capacity(n));
    let mut line: Option<ForceLine> = None;
    for i in 0..n {
        q[coordinate] = q0 + i as f64 * step;
        length.push(scratch.length_at(model, &mtc.path, &q));
        slope.push(-scratch.lever_arm(model, &mtc.path, &q, coordinate));
        poses.update(model, &q);
        path.compute(model, &mtc.path, &q, &poses);
        // The (single) segment crossing the joint.
        let mut found = None;
        for s in 1..path.points.len() {
            let (a, b) = (&path.points[s - 1], &path.points[s]);
            let (ab, bb) = (is_below(model, jdx, a.body), is_below(model, jdx, b.body));
            if ab == bb {
                continue;
            }
            if found.is_some() {
                return Err(Error::invalid("<geometry table>", format!("mtcs[{}]", model.mtcs[k].name), "the path crosses the joint more than once", "use exact geometry for this model"));
            }
            let (d, p) = if ab { (a, b) } else { (b, a) };
            if d.body != joint.child {
                return Err(Error::invalid(
                    "<geometry table>",
                    format!("mtcs[{}]", model.mtcs[k].name),
                    "the path's distal end at the joint is not on the joint's child link",
                    "use exact geometry for this model",
                ));
            }
            if !matches!(d.kind, PointKind::Fixed(_)) {
                return Err(Error::invalid("<geometry table>", format!("mtcs[{}]", model.mtcs[k].name), "the path's distal end at the joint is a wrap point", "use exact geometry for this model"));
            }
            let inv = poses.world[d.body].inverse();
            let dir = inv.rotation * (p.world - d.world).normalize();
            found = Some((d.body, p.body, d.local, dir));
        }
        match (found, line.as_mut()) {
            (None, None) => {}
            (Some((db, pb, pt, dir)), None) if i == 0 => {
                let mut dirs = Vec::with_capacity(n);
                dirs.push(dir);
                line = Some(ForceLine { distal: db, proximal: pb, point: pt, dirs });
            }
            (Some((db, _, pt, dir)), Some(l)) if db == l.distal && (pt - l.point).norm() < 1e-12 => l.dirs.push(dir),
            _ => {
                return Err(Error::invalid(
                    "<geometry table>",
                    format!("mtcs[{}]", model.mtcs[k].name),
                    "the joint-crossing segment changes end point within the range",
                    "use exact geometry for this model",
                ));
            }
        }
    }
    Ok(MtcTable { length, slope, line })
}

impl JointTable {
    /// Build over `range` (rad, widened by two nodes each side) with node spacing `step`.
    pub fn build(model: &Model, base: &[f64], coordinate: usize, range: [f64; 2], step: f64) -> Result<JointTable> {
        let joint = &model.joints[model.coordinates[coordinate].joint];
        let JointKind::Revolute { axis, .. } = joint.kind else {
            return Err(Error::invalid("<geometry>", "coordinate", "not revolute", "tabulate a revolute coordinate"));
        };
        let q0 = range[0] - 2.0 * step;
        let n = ((range[1] + 2.0 * step - q0) / step).ceil() as usize + 1;
        // The MTCs are independent: tabulated in parallel, each its own scratch
        // (the result does not depend on the thread count).
        let mtcs = (0..model.mtcs.len()).into_par_iter().map(|k| tabulate_mtc(model, base, coordinate, q0, step, n, k)).collect::<Result<Vec<_>>>()?;
        Ok(JointTable { coordinate, base: base.to_vec(), q0, step, mtcs, axis_child: axis, child: joint.child })
    }

    /// From its parts (as [`super::table_cache`] reads them); `None` unless
    /// every MTC has the same number (≥ 2) of nodes in every series.
    pub(super) fn from_parts(coordinate: usize, base: Vec<f64>, q0: f64, step: f64, mtcs: Vec<MtcTable>, axis_child: Unit<Vector3<f64>>, child: usize) -> Option<JointTable> {
        let n = mtcs.first().map(|m| m.length.len()).unwrap_or(2);
        let consistent = n >= 2 && mtcs.iter().all(|m| m.length.len() == n && m.slope.len() == n && m.line.as_ref().is_none_or(|l| l.dirs.len() == n));
        (consistent && step > 0.0 && q0.is_finite()).then_some(JointTable { coordinate, base, q0, step, mtcs, axis_child, child })
    }

    /// The joint axis in the child link's frame.
    pub fn axis_child(&self) -> Unit<Vector3<f64>> {
        self.axis_child
    }

    fn locate(&self, q: f64) -> (usize, f64) {
        let n = self.mtcs.first().map(|m| m.length.len()).unwrap_or(2);
        let s = ((q - self.q0) / self.step).clamp(0.0, (n - 2) as f64 + 0.999_999_999);
        let i = s.floor() as usize;
        (i.min(n - 2), s - i as f64)
    }

    /// Length (m) of MTC `k` at coordinate value `q` (cubic Hermite).
    pub fn length(&self, k: usize, q: f64) -> f64 {
        let (i, t) = self.locate(q);
        let m = &self.mtcs[k];
        let h = self.step;
        let (t2, t3) = (t * t, t * t * t);
        (2.0 * t3 - 3.0 * t2 + 1.0) * m.length[i] + (t3 - 2.0 * t2 + t) * h * m.slope[i] + (-2.0 * t3 + 3.0 * t2) * m.length[i + 1] + (t3 - t2) * h * m.slope[i + 1]
    }

    /// −dL/dq of the Hermite length (m).
    pub fn length_slope_lever_arm(&self, k: usize, q: f64) -> f64 {
        let (i, t) = self.locate(q);
        let m = &self.mtcs[k];
        let h = self.step;
        let t2 = t * t;
        -((6.0 * t2 - 6.0 * t) / h * m.length[i] + (3.0 * t2 - 4.0 * t + 1.0) * m.slope[i] + (-6.0 * t2 + 6.0 * t) / h * m.length[i + 1] + (3.0 * t2 - 2.0 * t) * m.slope[i + 1])
    }

    /// Line of action of MTC `k` at `q`: distal link, point and unit direction (distal frame).
    pub fn line(&self, k: usize, q: f64) -> Option<(usize, usize, Vector3<f64>, Vector3<f64>)> {
        let l = self.mtcs[k].line.as_ref()?;
        let (i, t) = self.locate(q);
        let d = (l.dirs[i] * (1.0 - t) + l.dirs[i + 1] * t).normalize();
        Some((l.distal, l.proximal, l.point, d))
    }

    /// Lever arm (m) of MTC `k` about the coordinate at `q`: the moment arm of
    /// its tabulated line of action (what the plant sees).
    pub fn lever_arm(&self, k: usize, q: f64) -> f64 {
        let Some((_, _, p, d)) = self.line(k, q) else { return 0.0 };
        // Point and direction are in the joint's child frame, whose origin is on the axis.
        p.cross(&d).dot(&self.axis_child.into_inner())
    }

    /// The joint's child link.
    pub fn child(&self) -> usize {
        self.child
    }
}
