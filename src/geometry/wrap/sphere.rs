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
    let mut code = WrapCode::Wrapped;
    let mut far_side = false;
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
    let (mut r1, mut r2);
    if hp2.norm() < 0.00001 {
        // The line passes through the centre: keep the previous tangent points.
        let (a, b) = previous.unwrap_or((p1, p2));
        r1 = a;
        r2 = b;
    } else {
        let n = normalize_or_zero(hp2);
        let tangents = |p: &Vector3<f64>, pm: &Vector3<f64>| -> (Vector3<f64>, Vector3<f64>) {
            let y = normalize_or_zero(origin - p);
            let z = n.cross(&y);
            let ang = (radius / pm.norm()).asin();
            let reach = pm.norm() * ang.cos();
            let ra = Matrix3::from_columns(&[n, y, z]);
            let col = |s: f64| ra * Vector3::new(0.0, ang.cos(), -s * ang.sin());
            (p + col(1.0) * reach, p + col(-1.0) * reach)
        };
        let (r1a, r1b) = tangents(&p1, &p1m);
        let (r2a, r2b) = tangents(&p2, &p2m);
        let r1am = normalize_or_zero(r1a - origin);
        let r1bm = normalize_or_zero(r1b - origin);
        let r2am = normalize_or_zero(r2a - origin);
        let r2bm = normalize_or_zero(r2b - origin);
        let (j1, j2, j3, j4) = (r1am.dot(&r2am), r1am.dot(&r2bm), r1bm.dot(&r2am), r1bm.dot(&r2bm));
        if j1 > j2 && j1 > j3 && j1 > j4 {
            (r1, r2) = (r1a, r2a);
        } else if j2 > j3 && j2 > j4 {
            (r1, r2) = (r1a, r2b);
        } else if j3 > j4 {
            (r1, r2) = (r1b, r2a);
        } else {
            (r1, r2) = (r1b, r2b);
        }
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
                let mut wrapaxis = Vector3::zeros();
                wrapaxis[ax] = sign as f64;
                let sum_musc = normalize_or_zero((origin - p1) + (origin - p2));
                let (r11, r22);
                if r1am.dot(&sum_musc) > r1bm.dot(&sum_musc) {
                    (r1, r11) = (r1a, r1b);
                } else {
                    (r1, r11) = (r1b, r1a);
                }
                if r2am.dot(&sum_musc) > r2bm.dot(&sum_musc) {
                    (r2, r22) = (r2a, r2b);
                } else {
                    (r2, r22) = (r2b, r2a);
                }
                let s = normalize_or_zero((r1 - p1) + (r2 - p2));
                if s.dot(&wrapaxis) < 0.0 {
                    r1 = r11;
                    r2 = r22;
                }
                let sum_musc = (r1 - p1) + (r2 - p2);
                let sum_r = (r1 - origin) + (r2 - origin);
                if sum_r.dot(&sum_musc) < 0.0 {
                    far_side = true;
                }
            }
        }
    }
    let r1n = normalize_or_zero(r1 - origin);
    let r2n = normalize_or_zero(r2 - origin);
    let mut angle = r1n.dot(&r2n).clamp(-1.0, 1.0).acos();
    if far_side {
        angle = 2.0 * std::f64::consts::PI - angle;
    }
    WrapOutcome { code, r1, r2, length: radius * angle, valid: true }
}
