//! Line and plane helpers used by the wrap algorithms (OpenSim `WrapMath`
//! semantics: parameters are fractions of the given segment).

use nalgebra::Vector3;

/// Smallest value OpenSim treats as non-zero (`SimmMacros.h` ROUNDOFF_ERROR).
pub const ROUNDOFF: f64 = 0.000_000_000_000_2;

/// +1 for x ≥ 0, −1 otherwise (`DSIGN`).
#[inline]
pub fn dsign(x: f64) -> i32 {
    if x >= 0.0 { 1 } else { -1 }
}

/// Normalise, returning the zero vector for a zero input.
#[inline]
pub fn normalize_or_zero(v: Vector3<f64>) -> Vector3<f64> {
    let n = v.norm();
    if n > 0.0 { v / n } else { Vector3::zeros() }
}

/// Closest point on the line through `line_pt` along `line` to `pt`, and its
/// parameter in units of `|line|`.
#[inline]
pub fn closest_point_on_line(pt: &Vector3<f64>, line_pt: &Vector3<f64>, line: &Vector3<f64>) -> (Vector3<f64>, f64) {
    let v1 = pt - line_pt;
    let mag2 = line.norm();
    let v2 = line / mag2;
    let t = v1.dot(&v2);
    (line_pt + t * v2, t / mag2)
}

/// Squared distance of `pt` from the line through `line_pt` along `line`.
#[inline]
pub fn distance_sq_point_to_line(pt: &Vector3<f64>, line_pt: &Vector3<f64>, line: &Vector3<f64>) -> f64 {
    let (c, _) = closest_point_on_line(pt, line_pt, line);
    (pt - c).norm_squared()
}

/// Closest points between the lines p1→p2 and p3→p4: (point on first, its
/// fraction along p1→p2, point on second, its fraction along p3→p4).
/// `None` when the lines are parallel.
pub fn intersect_lines(p1: &Vector3<f64>, p2: &Vector3<f64>, p3: &Vector3<f64>, p4: &Vector3<f64>) -> Option<(Vector3<f64>, f64, Vector3<f64>, f64)> {
    let d1 = p2 - p1;
    let mag1 = d1.norm();
    let v1 = d1 / mag1;
    let d2 = p4 - p3;
    let mag2 = d2.norm();
    let v2 = d2 / mag2;
    let cross = v1.cross(&v2);
    let denom = cross.norm_squared();
    if denom.abs() <= ROUNDOFF {
        return None;
    }
    let w = p3 - p1;
    // det[w; v; cross] = w · (v × cross)
    let t = w.dot(&v1.cross(&cross)) / denom;
    let s = w.dot(&v2.cross(&cross)) / denom;
    Some((p1 + s * v1, s / mag1, p3 + t * v2, t / mag2))
}

/// Intersection of segment pt1→pt2 with the plane n·x + d = 0 (within a
/// small tolerance of the segment's ends).
pub fn intersect_segment_plane(pt1: &Vector3<f64>, pt2: &Vector3<f64>, n: &Vector3<f64>, d: f64) -> Option<Vector3<f64>> {
    const EPS: f64 = 0.00001;
    let v = pt2 - pt1;
    let dot = v.dot(n);
    if dot.abs() < EPS {
        return None;
    }
    let t = (-d - n.dot(pt1)) / dot;
    if !(-EPS..=1.0 + EPS).contains(&t) {
        return None;
    }
    Some(pt1 + t * v)
}
