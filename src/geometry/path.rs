//! MTC paths: the ordered active points (fixed points, active conditional
//! points and wrap tangent points) and the path length, computed with
//! OpenSim's `GeometryPath` semantics: each wrap considers the segments of its
//! point range and takes the one that must wrap or lengthens the path least;
//! with several wraps the pass is repeated (up to 8 times) until the length
//! changes by less than 0.5 mm, and the first two wraps are swapped when the
//! first does not wrap and the second has an end point inside.

use nalgebra::Vector3;

use super::kinematics::LinkPoses;
use super::wrap::{WrapCode, WrapOutcome, cylinder, ellipsoid, sphere};
use crate::model::{Model, PathDef, WrapShape};

/// How the path length treats wrap tangent points.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum LengthConvention {
    /// Every segment uses the current positions of its points, and wraps lie
    /// on the shortest path over the surface (OpenSim's side and wrap rules;
    /// exact helix on cylinders, great circle on spheres, discrete geodesic on
    /// ellipsoids): the physical length, whose −∂L/∂q equals the lever arm of
    /// the path's force directions.
    #[default]
    Consistent,
    /// OpenSim 4.6 reproduced: its cylinder tangent points (slid to a plane,
    /// iterated to 0.1° only when a path has several wraps), and, for paths
    /// with several wraps, wrap points' ground positions cached the first time
    /// they are computed in a pose and not refreshed when later wrap iterations
    /// move them, so the length (and the convergence test of the wrap
    /// iterations) use first-iteration positions. Reproduces OpenSim's
    /// `getLength` (e.g. arm26 TRIlong at 90° shoulder elevation, 3.75 mm
    /// longer than OpenSim's own path points).
    OpenSim46,
}

/// What an active point is.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum PointKind {
    /// A fixed or active conditional path point (index into the path's points).
    Fixed(usize),
    /// First tangent point of a wrap (index into the path's wraps).
    WrapStart(usize),
    /// Second tangent point of a wrap.
    WrapEnd(usize),
}

/// A point of the current path.
#[derive(Debug, Clone, Copy)]
pub struct ActivePoint {
    /// What it is.
    pub kind: PointKind,
    /// Link it is fixed to (for wrap points, the wrap object's link).
    pub body: usize,
    /// Position in the link frame (m).
    pub local: Vector3<f64>,
    /// Position in the ground frame (m).
    pub world: Vector3<f64>,
}

/// The current path of one MTC and reusable scratch space; computing a path
/// into an existing `PathState` does not allocate once it has grown.
#[derive(Debug, Clone, Default)]
pub struct PathState {
    /// Active points, origin to insertion.
    pub points: Vec<ActivePoint>,
    /// Length on the surface per wrap (0 when not wrapping).
    pub wrap_lengths: Vec<f64>,
    /// Whether each wrap is currently wrapping.
    pub wrapping: Vec<bool>,
    /// Total path length (m).
    pub length: f64,
    /// Length convention (see [`LengthConvention`]).
    pub convention: LengthConvention,
    /// Ground positions of each wrap's tangent points when first computed in this pose.
    first_world: Vec<Option<(Vector3<f64>, Vector3<f64>)>>,
    previous: Vec<Option<(Vector3<f64>, Vector3<f64>)>>,
    result: Vec<WrapCode>,
    order: Vec<usize>,
}

/// Wrap one segment between two active points over wrap object `wo` of path
/// wrap `wi`, returning tangent points in the wrap object's link frame.
#[allow(clippy::too_many_arguments)]
fn wrap_segment(
    model: &Model,
    path: &PathDef,
    wi: usize,
    a: &ActivePoint,
    b: &ActivePoint,
    poses: &LinkPoses,
    single: bool,
    previous: Option<(Vector3<f64>, Vector3<f64>)>,
    convention: LengthConvention,
) -> WrapOutcome {
    let pw = path.wraps[wi];
    let wo = &model.wrap_objects[pw.object];
    let to_body = poses.world[wo.body].inverse();
    let to_obj = wo.pose.inverse();
    let p1 = to_obj.transform_point(&to_body.transform_point(&a.world.into())).coords;
    let p2 = to_obj.transform_point(&to_body.transform_point(&b.world.into())).coords;
    let prev_obj = previous.map(|(r1, r2)| (to_obj.transform_point(&r1.into()).coords, to_obj.transform_point(&r2.into()).coords));
    let mut out = match wo.shape {
        WrapShape::Cylinder { radius, length } => match convention {
            LengthConvention::OpenSim46 => cylinder::wrap(p1, p2, radius, length, wo.quadrant, single),
            LengthConvention::Consistent => cylinder::wrap_exact(p1, p2, radius, length, wo.quadrant),
        },
        WrapShape::Sphere { radius } => sphere::wrap(p1, p2, radius, wo.quadrant, prev_obj),
        WrapShape::Ellipsoid { radii } => match convention {
            LengthConvention::OpenSim46 => ellipsoid::wrap(p1, p2, radii, wo.quadrant, pw.method),
            LengthConvention::Consistent => ellipsoid::wrap_exact(p1, p2, radii, wo.quadrant, pw.method),
        },
    };
    if out.valid && matches!(out.code, WrapCode::Wrapped | WrapCode::Mandatory) {
        out.r1 = wo.pose.transform_point(&out.r1.into()).coords;
        out.r2 = wo.pose.transform_point(&out.r2.into()).coords;
    }
    out
}

fn wrap_object_of(path: &PathDef, p: &ActivePoint) -> Option<usize> {
    match p.kind {
        PointKind::Fixed(_) => None,
        PointKind::WrapStart(w) | PointKind::WrapEnd(w) => Some(path.wraps[w].object),
    }
}

/// Ground position of a point as used in lengths: current, or the wrap
/// point's first position under [`LengthConvention::OpenSim46`].
fn length_position(p: &ActivePoint, first: &[Option<(Vector3<f64>, Vector3<f64>)>], convention: LengthConvention) -> Vector3<f64> {
    match (convention, p.kind) {
        (LengthConvention::OpenSim46, PointKind::WrapStart(w)) => first[w].map(|f| f.0).unwrap_or(p.world),
        (LengthConvention::OpenSim46, PointKind::WrapEnd(w)) => first[w].map(|f| f.1).unwrap_or(p.world),
        _ => p.world,
    }
}

/// Length of the current point list (surface lengths between a wrap's two points).
fn path_length(path: &PathDef, points: &[ActivePoint], wrap_lengths: &[f64], first: &[Option<(Vector3<f64>, Vector3<f64>)>], convention: LengthConvention) -> f64 {
    let mut len = 0.0;
    for k in 1..points.len() {
        let (p1, p2) = (&points[k - 1], &points[k]);
        match (wrap_object_of(path, p1), wrap_object_of(path, p2)) {
            (Some(o1), Some(o2)) if o1 == o2 => {
                if let PointKind::WrapEnd(w) = p2.kind {
                    len += wrap_lengths[w];
                }
            }
            _ => len += (length_position(p2, first, convention) - length_position(p1, first, convention)).norm(),
        }
    }
    len
}

impl PathState {
    /// An empty state sized for `path`.
    pub fn new(path: &PathDef) -> Self {
        let n = path.wraps.len();
        PathState {
            points: Vec::with_capacity(path.points.len() + 2 * n),
            wrap_lengths: vec![0.0; n],
            wrapping: vec![false; n],
            length: 0.0,
            convention: LengthConvention::Consistent,
            first_world: vec![None; n],
            previous: vec![None; n],
            result: vec![WrapCode::NoWrap; n],
            order: (0..n).collect(),
        }
    }

    fn remove_wrap_points(&mut self, w: usize) {
        if let Some(k) = self.points.iter().position(|p| p.kind == PointKind::WrapStart(w)) {
            self.points.drain(k..k + 2);
        }
    }

    /// Compute the path for coordinates `q` and link poses `poses` (which must
    /// correspond to `q`).
    pub fn compute(&mut self, model: &Model, path: &PathDef, q: &[f64], poses: &LinkPoses) {
        self.points.clear();
        for (i, p) in path.points.iter().enumerate() {
            let active = match p.condition {
                None => true,
                Some(c) => q[c.coordinate] >= c.range[0] && q[c.coordinate] <= c.range[1],
            };
            if active {
                self.points.push(ActivePoint { kind: PointKind::Fixed(i), body: p.body, local: p.location, world: poses.point(p.body, &p.location) });
            }
        }
        let n = path.wraps.len();
        self.wrap_lengths.iter_mut().for_each(|l| *l = 0.0);
        self.wrapping.iter_mut().for_each(|w| *w = false);
        self.first_world.iter_mut().for_each(|f| *f = None);
        if n > 0 {
            self.apply_wraps(model, path, q, poses);
        }
        self.length = path_length(path, &self.points, &self.wrap_lengths, &self.first_world, self.convention);
    }

    fn apply_wraps(&mut self, model: &Model, path: &PathDef, q: &[f64], poses: &LinkPoses) {
        let n = path.wraps.len();
        for (i, o) in self.order.iter_mut().enumerate() {
            *o = i;
        }
        let max_iterations = if n < 2 { 1 } else { 8 };
        let single = n == 1;
        let mut last_length = f64::INFINITY;
        let npts = path.points.len();
        for kk in 0..max_iterations {
            for i in 0..n {
                self.result[i] = WrapCode::NoWrap;
                let wi = self.order[i];
                let pw = path.wraps[wi];
                self.remove_wrap_points(wi);
                self.wrapping[wi] = false;
                self.wrap_lengths[wi] = 0.0;
                if !model.wrap_objects[pw.object].active {
                    continue;
                }
                let wrap_start = if pw.range[0] < 1 { 0 } else { (pw.range[0] - 1) as usize };
                let wrap_end = if pw.range[1] < 1 { npts - 1 } else { ((pw.range[1] - 1) as usize).min(npts - 1) };
                let is_active = |k: usize| match path.points[k].condition {
                    None => true,
                    Some(c) => q[c.coordinate] >= c.range[0] && q[c.coordinate] <= c.range[1],
                };
                let Some(smp) = (wrap_start..=wrap_end).find(|&k| is_active(k)) else { return };
                let Some(emp) = (wrap_start..=wrap_end).rev().find(|&k| is_active(k)) else { return };
                let start = self.points.iter().position(|p| p.kind == PointKind::Fixed(smp));
                let end = self.points.iter().position(|p| p.kind == PointKind::Fixed(emp));
                let (Some(start), Some(end)) = (start, end) else { return };
                let mut best: Option<(WrapOutcome, usize)> = None;
                let mut min_change = f64::INFINITY;
                for pt1 in start..end {
                    let pt2 = pt1 + 1;
                    let (a, b) = (self.points[pt1], self.points[pt2]);
                    let same = match (wrap_object_of(path, &a), wrap_object_of(path, &b)) {
                        (Some(x), Some(y)) => x == y,
                        _ => false,
                    };
                    if same {
                        continue;
                    }
                    let out = wrap_segment(model, path, wi, &a, &b, poses, single, self.previous[wi], self.convention);
                    self.result[i] = out.code;
                    if out.code == WrapCode::Mandatory && out.valid {
                        best = Some((out, pt2));
                        break;
                    } else if out.code == WrapCode::Wrapped && out.valid {
                        let body = model.wrap_objects[pw.object].body;
                        let w1 = poses.point(body, &out.r1);
                        let w2 = poses.point(body, &out.r2);
                        let (pa, pb) = (length_position(&a, &self.first_world, self.convention), length_position(&b, &self.first_world, self.convention));
                        let straight = (pb - pa).norm();
                        let wrapped = (w1 - pa).norm() + out.length + (pb - w2).norm();
                        let change = wrapped - straight;
                        if change < min_change {
                            min_change = change;
                            best = Some((out, pt2));
                        }
                    }
                }
                match best {
                    None => self.previous[wi] = None,
                    Some((out, insert_at)) => {
                        let body = model.wrap_objects[pw.object].body;
                        self.previous[wi] = Some((out.r1, out.r2));
                        self.wrapping[wi] = true;
                        self.wrap_lengths[wi] = out.length;
                        let p1 = ActivePoint { kind: PointKind::WrapStart(wi), body, local: out.r1, world: poses.point(body, &out.r1) };
                        let p2 = ActivePoint { kind: PointKind::WrapEnd(wi), body, local: out.r2, world: poses.point(body, &out.r2) };
                        if self.first_world[wi].is_none() {
                            self.first_world[wi] = Some((p1.world, p2.world));
                        }
                        self.points.insert(insert_at, p1);
                        self.points.insert(insert_at + 1, p2);
                    }
                }
            }
            let length = path_length(path, &self.points, &self.wrap_lengths, &self.first_world, self.convention);
            if (length - last_length).abs() < 0.0005 {
                break;
            }
            last_length = length;
            if kk == 0 && n > 1 && self.result[0] == WrapCode::NoWrap && self.result[1] == WrapCode::InsideRadius {
                self.order[0] = 1;
                self.order[1] = 0;
                self.remove_wrap_points(0);
                self.wrapping[0] = false;
                self.wrap_lengths[0] = 0.0;
            }
        }
    }

    /// Lengthening speed from the lever arms and coordinate speeds:
    /// dL/dt = −Σ r_j q̇_j.
    pub fn lengthening_speed(lever_arms: &[f64], qdot: &[f64]) -> f64 {
        -lever_arms.iter().zip(qdot).map(|(r, v)| r * v).sum::<f64>()
    }
}
