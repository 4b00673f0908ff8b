//! Wrapping over a finite cylinder along local z (OpenSim `WrapCylinder`):
//! tangent points from the 2-D tangent construction, slid along the axis to
//! the plane through both end points and the apex, and a helical path between
//! them. When the path has several wrap objects, the tangent points are
//! iterated until the straight segments meet the helix within 0.1°, as OpenSim
//! does; with a single wrap object they are not (OpenSim without a visualiser).
//!
//! [`wrap_exact`] keeps OpenSim's choice of side and its wrap/no-wrap rules but
//! places the tangent points on the exact geodesic: unrolled, the two straight
//! segments and the helix form one straight line, so the axial positions of
//! r1 and r2 follow from the projected lengths in closed form. That path is
//! the locally shortest one, so its lever arm −∂L/∂q equals the lever arm of
//! its force directions exactly.

use nalgebra::{Rotation3, Unit, Vector3};

use super::math::{closest_point_on_line, distance_sq_point_to_line, dsign, intersect_lines, intersect_segment_plane, normalize_or_zero};
use super::{WrapCode, WrapOutcome};
use crate::model::Quadrant;

const P0: Vector3<f64> = Vector3::new(0.0, 0.0, -1.0);
const DN: Vector3<f64> = Vector3::new(0.0, 0.0, 1.0);
const MAX_ITERATIONS: usize = 100;
/// Tangency is accepted within 0.1° (OpenSim's TANGENCY_THRESHOLD).
const TANGENCY_THRESHOLD: f64 = 0.1 * std::f64::consts::PI / 180.0;

fn acos(x: f64) -> f64 {
    x.acos()
}

/// Wrap segment p1→p2 (cylinder frame) over a cylinder of `radius` and `length`,
/// exactly as OpenSim 4.6 does.
pub fn wrap(p1: Vector3<f64>, p2: Vector3<f64>, radius: f64, length: f64, quadrant: Quadrant, single_wrap: bool) -> WrapOutcome {
    wrap_impl(p1, p2, radius, length, quadrant, single_wrap, false)
}

/// Wrap with OpenSim's side and wrap rules, tangent points on the exact geodesic.
pub fn wrap_exact(p1: Vector3<f64>, p2: Vector3<f64>, radius: f64, length: f64, quadrant: Quadrant) -> WrapOutcome {
    wrap_impl(p1, p2, radius, length, quadrant, true, true)
}

/// Exact helical geodesic between p1 and p2 through the tangent directions of
/// r1, r2 (only their angular positions are used); returns the length and sets
/// the axial positions of r1, r2.
fn geodesic(p1: &Vector3<f64>, p2: &Vector3<f64>, radius: f64, far_side: bool, r1: &mut Vector3<f64>, r2: &mut Vector3<f64>) -> f64 {
    let s1 = ((p1.x - r1.x).powi(2) + (p1.y - r1.y).powi(2)).sqrt();
    let s2 = ((p2.x - r2.x).powi(2) + (p2.y - r2.y).powi(2)).sqrt();
    let (u, v) = (Vector3::new(r1.x, r1.y, 0.0), Vector3::new(r2.x, r2.y, 0.0));
    let mut theta = (u.dot(&v) / (u.norm() * v.norm())).clamp(-1.0, 1.0).acos();
    if far_side {
        theta = 2.0 * std::f64::consts::PI - theta;
    }
    let arc = radius * theta;
    let total = s1 + arc + s2;
    let dz = p2.z - p1.z;
    r1.z = p1.z + dz * s1 / total;
    r2.z = p1.z + dz * (s1 + arc) / total;
    (total * total + dz * dz).sqrt() - ((s1 * s1 + (r1.z - p1.z).powi(2)).sqrt() + (s2 * s2 + (p2.z - r2.z).powi(2)).sqrt())
}

fn wrap_impl(p1: Vector3<f64>, p2: Vector3<f64>, radius: f64, length: f64, quadrant: Quadrant, single_wrap: bool, exact: bool) -> WrapOutcome {
    let r_sq = radius * radius;
    let constrained = quadrant.sign != 0;
    let (axis, sign) = (quadrant.axis, quadrant.sign);
    let mut code = WrapCode::Wrapped;

    if distance_sq_point_to_line(&p1, &P0, &DN) < r_sq || distance_sq_point_to_line(&p2, &P0, &DN) < r_sq {
        return WrapOutcome::none(WrapCode::InsideRadius);
    }
    let cyl_start = Vector3::new(0.0, 0.0, -0.5 * length);
    let cyl_end = Vector3::new(0.0, 0.0, 0.5 * length);
    let nan = Vector3::repeat(f64::NAN);
    let (near12, t12, near00, _t00) = intersect_lines(&p1, &p2, &cyl_start, &cyl_end).unwrap_or((nan, f64::NAN, nan, f64::NAN));
    let hits = (near12 - near00).norm_squared() < r_sq && t12 > 0.0 && t12 < 1.0;

    if !constrained {
        if hits {
            code = WrapCode::Mandatory;
        } else {
            return WrapOutcome::none(WrapCode::NoWrap);
        }
    }

    let (p11, _) = closest_point_on_line(&p1, &P0, &DN);
    let (p22, _) = closest_point_on_line(&p2, &P0, &DN);
    let t1 = Tangents::from(&p1, &p11, radius);
    let t2 = Tangents::from(&p2, &p22, radius);
    let (mut r1, mut r2, far_side_wrap, long_wrap) = if constrained {
        let on = |v: &Vector3<f64>| dsign(v[axis]) == sign;
        if on(&p1) || on(&p2) {
            if hits {
                code = WrapCode::Mandatory;
            } else if dsign(p1[axis]) != dsign(p2[axis]) && dsign(near12[axis]) != sign {
                code = WrapCode::Wrapped;
            } else {
                return WrapOutcome::none(WrapCode::NoWrap);
            }
        }
        let (r1, r2, far_side_wrap) = quadrant_side(&t1, &t2, &p11, &p22, on);
        let sum_musc = (r1 - p1) + (r2 - p2);
        let sum_r = (r1 - p11) + (r2 - p22);
        (r1, r2, far_side_wrap, sum_r.dot(&sum_musc) < 0.0)
    } else {
        let (r1, r2) = nearest_side(&t1, &t2, &p11, &p22);
        (r1, r2, false, false)
    };
    let apex = apex(&p1, &p2, radius, t1.dist, t2.dist, far_side_wrap);
    slide_to_plane(&p1, &p2, &apex, &p11, &p22, &mut r1, &mut r2);

    // OpenSim's end-of-cylinder test decides whether the path wraps (on its
    // plane-slid tangent points, in both modes).
    let half = length / 2.0;
    if (r1.z < -half || r1.z > half) && (r2.z < -half || r2.z > half) {
        return WrapOutcome::none(WrapCode::NoWrap);
    }
    let len = if exact { geodesic(&p1, &p2, radius, long_wrap, &mut r1, &mut r2) } else { spiral_path(&p1, &p2, long_wrap, single_wrap, radius, &mut r1, &mut r2) };
    WrapOutcome { code, r1, r2, length: len, valid: true }
}

/// The two tangent points from an end point `p` to the circle through its
/// axis point `pa`, and the distance |p − pa|.
struct Tangents {
    a: Vector3<f64>,
    b: Vector3<f64>,
    dist: f64,
}

impl Tangents {
    fn from(p: &Vector3<f64>, pa: &Vector3<f64>, radius: f64) -> Self {
        let d = p - pa;
        let dist_p = d.norm();
        let vv = normalize_or_zero(d);
        let sin_theta = radius / dist_p;
        let dist = radius * sin_theta;
        let pp = pa + dist * vv;
        let h = (radius * radius - dist * dist).sqrt();
        let uu = DN.cross(&vv);
        Tangents { a: pp + h * uu, b: pp - h * uu, dist: dist_p }
    }
}

/// OpenSim's choice of tangent points with a quadrant constraint (`on`: in
/// the allowed half-space): (r1, r2, whether the wrap goes the far way round).
fn quadrant_side(t1: &Tangents, t2: &Tangents, p11: &Vector3<f64>, p22: &Vector3<f64>, on: impl Fn(&Vector3<f64>) -> bool) -> (Vector3<f64>, Vector3<f64>, bool) {
    let (r1a, r1b, r2a, r2b) = (t1.a, t1.b, t2.a, t2.b);
    let r1am = r1a - p11;
    let r1bm = r1b - p11;
    let r2am = r2a - p22;
    let r2bm = r2b - p22;
    let alpha = acos(r1am.dot(&r2bm) / (r1am.norm() * r2bm.norm()));
    let beta = acos(r1bm.dot(&r2am) / (r1bm.norm() * r2am.norm()));
    let (a_on, b_on) = (on(&r1a), on(&r1b));
    if a_on && b_on {
        if on(&r2a) { (r1b, r2a, !(alpha > beta)) } else { (r1a, r2b, alpha > beta) }
    } else if a_on && !b_on {
        (r1a, r2b, alpha > beta)
    } else if b_on || on(&r2a) {
        // (here a is off: the first tangent point is b's)
        (r1b, r2a, !(alpha > beta))
    } else if on(&r2b) {
        (r1a, r2b, alpha > beta)
    } else if alpha > beta {
        (r1a, r2b, true)
    } else {
        (r1b, r2a, true)
    }
}

/// Without a constraint, the pair of tangent points whose directions from the axis agree most.
fn nearest_side(t1: &Tangents, t2: &Tangents, p11: &Vector3<f64>, p22: &Vector3<f64>) -> (Vector3<f64>, Vector3<f64>) {
    let r1am = normalize_or_zero(t1.a - p11);
    let r1bm = normalize_or_zero(t1.b - p11);
    let r2am = normalize_or_zero(t2.a - p22);
    let r2bm = normalize_or_zero(t2.b - p22);
    let dot1 = r1am.dot(&r2am);
    let dot2 = r1am.dot(&r2bm);
    let dot3 = r1bm.dot(&r2am);
    let dot4 = r1bm.dot(&r2bm);
    if dot1 > dot2 && dot1 > dot3 && dot1 > dot4 {
        (t1.a, t2.a)
    } else if dot2 > dot3 && dot2 > dot4 {
        (t1.a, t2.b)
    } else if dot3 > dot4 {
        (t1.b, t2.a)
    } else {
        (t1.b, t2.b)
    }
}

/// Apex edge of the cylinder, from the ratio of the end points' axial distances.
fn apex(p1: &Vector3<f64>, p2: &Vector3<f64>, radius: f64, p11_dist: f64, p22_dist: f64, far_side_wrap: bool) -> Vector3<f64> {
    let t = p11_dist / (p11_dist + p22_dist);
    let mpt = p1 + t * (p2 - p1);
    let (axispt, _) = closest_point_on_line(&mpt, &P0, &DN);
    let l1 = normalize_or_zero(p1 - axispt);
    let l2 = normalize_or_zero(p2 - axispt);
    let plane_normal = normalize_or_zero(l1.cross(&l2));
    let vert1 = normalize_or_zero(DN.cross(&plane_normal));
    let vert2 = normalize_or_zero(plane_normal.cross(&DN));
    let apex1 = axispt + radius * vert1;
    let apex2 = axispt + radius * vert2;
    let dist1 = (mpt - apex1).norm_squared();
    let dist2 = (mpt - apex2).norm_squared();
    if far_side_wrap {
        if dist1 < dist2 { apex2 } else { apex1 }
    } else if dist1 < dist2 {
        apex1
    } else {
        apex2
    }
}

/// Slide r1, r2 along their lines of tangency to the plane (p1, p2, apex).
fn slide_to_plane(p1: &Vector3<f64>, p2: &Vector3<f64>, apex: &Vector3<f64>, p11: &Vector3<f64>, p22: &Vector3<f64>, r1: &mut Vector3<f64>, r2: &mut Vector3<f64>) {
    let uu = normalize_or_zero(p1 - apex);
    let vv = normalize_or_zero(p2 - apex);
    let n = uu.cross(&vv);
    let n = n / n.norm();
    let d = -p1.dot(&n);
    let slide = |r: &Vector3<f64>| intersect_segment_plane(&(r - 10.0 * DN), &(r + 10.0 * DN), &n, d);
    // OpenSim passes p22 itself as the line direction here; both points lie on
    // the axis, so this is the axis unless p22 is the origin.
    if let Some(r1p) = slide(r1) {
        let (c, _) = closest_point_on_line(&r1p, p11, p22);
        if (c - p22).norm_squared() < (p11 - p22).norm_squared() {
            *r1 = r1p;
        }
    }
    if let Some(r2p) = slide(r2) {
        let (c, _) = closest_point_on_line(&r2p, p11, p22);
        if (c - p11).norm_squared() < (p22 - p11).norm_squared() {
            *r2 = r2p;
        }
    }
}

/// Helix length between r1 and r2 (adjusting r1, r2 for tangency unless
/// `single_wrap`), OpenSim `_make_spiral_path`.
fn spiral_path(p1: &Vector3<f64>, p2: &Vector3<f64>, far_side_wrap: bool, single_wrap: bool, radius: f64, r1: &mut Vector3<f64>, r2: &mut Vector3<f64>) -> f64 {
    let sense = if far_side_wrap { -1.0 } else { 1.0 };
    let mut iterations = 0;
    loop {
        let (r1a, _) = closest_point_on_line(r1, &P0, &DN);
        let (r2a, _) = closest_point_on_line(r2, &P0, &DN);
        let axial_vec = r2a - r1a;
        let axial_dist = axial_vec.norm();
        let uu = (*r1 - r1a) / radius;
        let vv = (*r2 - r2a) / radius;
        let mut theta = acos(uu.dot(&vv) / (uu.norm() * vv.norm()));
        if far_side_wrap {
            theta = 2.0 * std::f64::consts::PI - theta;
        }
        let x = radius * theta;
        let len = (x * x + axial_dist * axial_dist).sqrt();
        if single_wrap {
            return len;
        }
        let ax = normalize_or_zero(uu.cross(&vv));
        let n_segments = ((len / 0.002) as i64).max(1);
        if n_segments < 2 || iterations >= MAX_ITERATIONS {
            return len;
        }
        let point = |t: f64| -> Vector3<f64> {
            let rot = Rotation3::from_axis_angle(&Unit::new_unchecked(ax), sense * t * theta);
            r1a + radius * (rot * uu) + t * axial_vec
        };
        let t = 1.0 / n_segments as f64;
        let w1 = point(t);
        let adj1 = adjust_tangent_point(p1, r1, &w1);
        let w2 = point(1.0 - t);
        let adj2 = adjust_tangent_point(p2, r2, &w2);
        if adj1 || adj2 {
            iterations += 1;
            continue;
        }
        return len;
    }
}

/// Slide tangent point `r` along the axis so that the line pt→r meets the
/// helix (towards wrap point `w`) within the tangency threshold.
fn adjust_tangent_point(pt: &Vector3<f64>, r: &mut Vector3<f64>, w: &Vector3<f64>) -> bool {
    let pr = normalize_or_zero(*r - pt);
    let rw = normalize_or_zero(w - *r);
    let alpha = pr.dot(&DN).acos();
    let omega = rw.dot(&DN).acos();
    if (alpha - omega).abs() > TANGENCY_THRESHOLD {
        let (p1a, _) = closest_point_on_line(pt, r, &DN);
        let (w1a, _) = closest_point_on_line(w, r, &DN);
        if let Some((_, _, on_axis, _)) = intersect_lines(pt, w, &p1a, &w1a) {
            *r += 1.5 * (on_axis - *r);
        }
        true
    } else {
        false
    }
}
