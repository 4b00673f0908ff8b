//! Geometry stage: pose → link poses → MTC paths (via points, conditional
//! points, wrapping) → lengths, lengthening speeds and lever arms.
//!
//! Knows nothing of physics engines or muscle dynamics.

pub mod clearance;
pub mod kinematics;
pub mod lever_arm;
pub mod path;
pub mod table;
pub mod table_cache;
pub mod wrap;

pub use kinematics::LinkPoses;
pub use lever_arm::{LEVER_ARM_STEP, LeverArmScratch, crossed_coordinates, force_lever_arm};
pub use path::{ActivePoint, LengthConvention, PathState, PointKind};
pub use table::JointTable;

use crate::model::Model;

/// Geometry of one MTC at the current pose.
#[derive(Debug, Clone, Default)]
pub struct MtcKinematics {
    /// Path length L (m).
    pub length: f64,
    /// Lengthening speed dL/dt (m/s).
    pub speed: f64,
    /// Lever arm about every model coordinate (m); zero for coordinates the path does not cross.
    pub lever_arms: Vec<f64>,
}

/// Everything the geometry stage keeps between steps: link poses, current
/// paths, and scratch for lever arms. Updating it does not allocate.
#[derive(Debug, Clone)]
pub struct GeometryState {
    /// Link poses at the current coordinates.
    pub poses: LinkPoses,
    /// Current path of every MTC.
    pub paths: Vec<PathState>,
    /// Per-MTC length, speed and lever arms.
    pub mtcs: Vec<MtcKinematics>,
    /// Coordinates each MTC crosses.
    pub crossed: Vec<Vec<usize>>,
    /// Tabulated geometry, used instead of the exact paths when set (one free coordinate).
    pub table: Option<std::sync::Arc<JointTable>>,
    scratch: Vec<LeverArmScratch>,
}

impl GeometryState {
    /// State for `model`, not yet evaluated.
    pub fn new(model: &Model) -> Self {
        let nc = model.coordinates.len();
        GeometryState {
            poses: LinkPoses::new(model),
            paths: model.mtcs.iter().map(|m| PathState::new(&m.path)).collect(),
            mtcs: model.mtcs.iter().map(|_| MtcKinematics { lever_arms: vec![0.0; nc], ..Default::default() }).collect(),
            crossed: model.mtcs.iter().map(|m| crossed_coordinates(model, &m.path)).collect(),
            table: None,
            scratch: model.mtcs.iter().map(|m| LeverArmScratch::new(model, &m.path)).collect(),
        }
    }

    /// Compute the exact current paths at `q` (for drawing; [`Self::update`]
    /// skips them when a table is in use).
    pub fn update_paths(&mut self, model: &Model, q: &[f64]) {
        self.poses.update(model, q);
        for (k, m) in model.mtcs.iter().enumerate() {
            self.paths[k].compute(model, &m.path, q, &self.poses);
        }
    }

    /// Evaluate all paths at coordinates `q` with speeds `qdot`. Lever arms
    /// are computed for crossed coordinates with `need[j]` true (all when `need` is empty).
    pub fn update(&mut self, model: &Model, q: &[f64], qdot: &[f64], need: &[bool]) {
        if let Some(t) = &self.table {
            let c = t.coordinate;
            for k in 0..model.mtcs.len() {
                let out = &mut self.mtcs[k];
                out.length = t.length(k, q[c]);
                out.lever_arms[c] = t.lever_arm(k, q[c]);
                out.speed = -out.lever_arms[c] * qdot[c];
            }
            return;
        }
        self.poses.update(model, q);
        for (k, m) in model.mtcs.iter().enumerate() {
            self.paths[k].compute(model, &m.path, q, &self.poses);
            let out = &mut self.mtcs[k];
            out.length = self.paths[k].length;
            out.lever_arms.iter_mut().for_each(|r| *r = 0.0);
            for &j in &self.crossed[k] {
                if need.is_empty() || need[j] {
                    out.lever_arms[j] = self.scratch[k].lever_arm(model, &m.path, q, j);
                }
            }
            out.speed = PathState::lengthening_speed(&out.lever_arms, qdot);
        }
    }
}

/// Length and lever arm of every MTC about coordinate `coord`, at each value
/// of `values` (rad) with the other coordinates at `base` — one row per value,
/// one `(length, lever_arm)` pair per MTC in model order.
pub fn sweep(model: &Model, base: &[f64], coord: usize, values: &[f64], convention: LengthConvention) -> Vec<Vec<(f64, f64)>> {
    let mut q = base.to_vec();
    let mut scratch: Vec<LeverArmScratch> = model.mtcs.iter().map(|m| LeverArmScratch::new(model, &m.path).with_convention(convention)).collect();
    values
        .iter()
        .map(|&v| {
            q[coord] = v;
            model.mtcs.iter().zip(scratch.iter_mut()).map(|(m, s)| (s.length_at(model, &m.path, &q), s.lever_arm(model, &m.path, &q, coord))).collect()
        })
        .collect()
}
