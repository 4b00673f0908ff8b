//! Wrapping over a sphere at the origin (OpenSim `WrapSphere`): tangent points
//! of the plane through both end points and the centre, a great-circle arc
//! between them, and OpenSim's rules for constrained quadrants.
//!
//! Deliberate difference: for a far-side wrap OpenSim stores the arc length
//! with a negative sign (−R(2π − θ)); here it is the positive R(2π − θ).

use nalgebra::{Matrix3, Vector3};

use super::math::{closest_point_on_line, dsign, normalize_or_zero};
use super::{WrapCode, WrapOutcome};
use crate::model::Quadrant;

/// Wrap segment p1→p2 (sphere frame) over a sphere of `radius`. `previous`
/// holds the last valid tangent points, used when the segment passes through
/// the centre (as OpenSim does).
pub fn wrap(p1: Vector3<f64>, p2: Vector3<f64>, radius: f64, quadrant: Quadrant, previous: Option<(Vector3<f64>, Vector3<f64>)>) -> WrapOutcome {
    let origin = Vector3::zeros();
    let p1m = p1 - origin;
    let p2m = p2 - origin;
    let ri = p1 - p2;
    let mp = origin - p2;
    if p1m.norm() < radius || p2m.norm() < radius {
        return WrapOutcome::none(WrapCode::InsideRadius);
    }
    let a = ri.dot(&ri);
    let b = -2.0 * mp.dot(&ri);
    let c = mp.dot(&mp) - radius * radius;
    let disc = b * b - 4.0 * a * c;
    if disc < 0.0 {
        return WrapOutcome::none(WrapCode::NoWrap);
    }
    let l1 = (-b + disc.sqrt()) / (2.0 * a);
    let l2 = (-b - disc.sqrt()) / (2.0 * a);
    if !(0.0 < l1 && l1 < 1.0) || !(0.0 < l2 && l2 < 1.0) || l1 < l2 {
        return WrapOutcome::none(WrapCode::NoWrap);
    }
    let p1p2 = normalize_or_zero(p1 - p2);
    let np2 = normalize_or_zero(p2m);
    let hp2 = p1p2.cross(&np2);
    if hp2.norm() < 0.00001 {
        // The line passes through the centre: keep the previous tangent points.
        let (r1, r2) = previous.unwrap_or((p1, p2));
        return arc(WrapCode::Wrapped, r1, r2, radius, false);
    }
    let n = normalize_or_zero(hp2);
    let t1 = Tangents::from(&p1, &n, radius);
    let t2 = Tangents::from(&p2, &n, radius);
    let (mut r1, mut r2) = t1.nearest(&t2);
    let mut code = WrapCode::Wrapped;
    let mut far_side = false;
    if quadrant.sign != 0 {
        let (ax, sign) = (quadrant.axis, quadrant.sign);
        if dsign(p1[ax]) == sign || dsign(p2[ax]) == sign {
            // OpenSim's parameter here is in metres along the unit line (kept as is).
            let (mm, tt) = closest_point_on_line(&origin, &p1, &p1p2);
            let tt = -tt;
            if (origin - mm).norm_squared() < radius * radius && tt > 0.0 && tt < 1.0 {
                code = WrapCode::Mandatory;
            } else if dsign(p1[ax]) != dsign(p2[ax]) && dsign(mm[ax]) != sign {
                code = WrapCode::Wrapped;
            } else {
                return WrapOutcome::none(WrapCode::NoWrap);
            }
        }
        if dsign(p1[ax]) != sign || dsign(p2[ax]) != sign {
            (r1, r2, far_side) = quadrant_side(&p1, &p2, &t1, &t2, ax, sign);
        }
    }
    arc(code, r1, r2, radius, far_side)
}

/// The great-circle arc from r1 to r2 (the long way round when `far_side`).
fn arc(code: WrapCode, r1: Vector3<f64>, r2: Vector3<f64>, radius: f64, far_side: bool) -> WrapOutcome {
    let origin = Vector3::zeros();
    let r1n = normalize_or_zero(r1 - origin);
    let r2n = normalize_or_zero(r2 - origin);
    let mut angle = r1n.dot(&r2n).clamp(-1.0, 1.0).acos();
    if far_side {
        angle = 2.0 * std::f64::consts::PI - angle;
    }
    WrapOutcome { code, r1, r2, length: radius * angle, valid: true }
}

/// The two tangent points from an end point in the plane of normal `n`
/// through the centre, and their directions from the centre.
struct Tangents {
    a: Vector3<f64>,
    b: Vector3<f64>,
    am: Vector3<f64>,
    bm: Vector3<f64>,
}

impl Tangents {
    fn from(p: &Vector3<f64>, n: &Vector3<f64>, radius: f64) -> Self {
        let origin = Vector3::zeros();
        let pm = p - origin;
        let y = normalize_or_zero(origin - p);
        let z = n.cross(&y);
        let ang = (radius / pm.norm()).asin();
        let reach = pm.norm() * ang.cos();
        let ra = Matrix3::from_columns(&[*n, y, z]);
        let col = |s: f64| ra * Vector3::new(0.0, ang.cos(), -s * ang.sin());
        let (a, b) = (p + col(1.0) * reach, p + col(-1.0) * reach);
        Tangents { a, b, am: normalize_or_zero(a - origin), bm: normalize_or_zero(b - origin) }
    }

    /// The pair (this end's, the other end's) whose directions agree most.
    fn nearest(&self, other: &Tangents) -> (Vector3<f64>, Vector3<f64>) {
        let (j1, j2, j3, j4) = (self.am.dot(&other.am), self.am.dot(&other.bm), self.bm.dot(&other.am), self.bm.dot(&other.bm));
        if j1 > j2 && j1 > j3 && j1 > j4 {
            (self.a, other.a)
        } else if j2 > j3 && j2 > j4 {
            (self.a, other.b)
        } else if j3 > j4 {
            (self.b, other.a)
        } else {
            (self.b, other.b)
        }
    }
}

/// OpenSim's tangent points when an end point lies outside the allowed
/// quadrant (axis `ax`, side `sign`): (r1, r2, whether the wrap goes the far way round).
fn quadrant_side(p1: &Vector3<f64>, p2: &Vector3<f64>, t1: &Tangents, t2: &Tangents, ax: usize, sign: i32) -> (Vector3<f64>, Vector3<f64>, bool) {
    let origin = Vector3::zeros();
    let mut wrapaxis = Vector3::zeros();
    wrapaxis[ax] = sign as f64;
    let sum_musc = normalize_or_zero((origin - p1) + (origin - p2));
    let (mut r1, r11) = if t1.am.dot(&sum_musc) > t1.bm.dot(&sum_musc) { (t1.a, t1.b) } else { (t1.b, t1.a) };
    let (mut r2, r22) = if t2.am.dot(&sum_musc) > t2.bm.dot(&sum_musc) { (t2.a, t2.b) } else { (t2.b, t2.a) };
    let s = normalize_or_zero((r1 - p1) + (r2 - p2));
    if s.dot(&wrapaxis) < 0.0 {
        r1 = r11;
        r2 = r22;
    }
    let sum_musc = (r1 - p1) + (r2 - p2);
    let sum_r = (r1 - origin) + (r2 - origin);
    (r1, r2, sum_r.dot(&sum_musc) < 0.0)
}
