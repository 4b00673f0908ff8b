//! Wrapping over an ellipsoid (OpenSim `WrapEllipsoid`, SIMM's "hybrid"
//! method): the wrapping plane is chosen from the muscle line and a surface
//! point c1 (axial "Frans" technique blended with a fan of closest points),
//! tangent points r1, r2 are found in that plane by a damped Gauss–Newton
//! solve, and the path runs along the plane's section of the ellipsoid.
//!
//! One deliberate difference: OpenSim sums 1 mm chords of the section; here
//! the section's arc length is integrated (Gauss–Legendre), which differs by
//! micrometres but is smooth in the pose, so lever arms by finite differences
//! of the length are clean.
//!
//! OpenSim's planar path is not a geodesic, so its length is not stationary
//! in the tangent points and −∂L/∂q differs from the lever arm of the path's
//! force directions. [`wrap_exact`] starts from OpenSim's solution (same side,
//! same wrap/no-wrap decision) and relaxes it to the shortest path over the
//! surface: a polyline of [`GEODESIC_POINTS`] surface points whose total
//! length with the two straight segments is minimised by Newton's method on
//! the tangent planes (a discrete geodesic; its chords underestimate the
//! surface length by ≈ s³κ²/(24 n²), below 0.01 mm for arm26's wraps).

use nalgebra::{Matrix4, Vector3, Vector4};

use super::math::{ROUNDOFF, dsign};
use super::{WrapCode, WrapOutcome};
use crate::model::{Quadrant, WrapMethod};

const MU_BLEND_MIN: f64 = 0.7073;
const MU_BLEND_MAX: f64 = 0.9;
const NUM_FAN_SAMPLES: usize = 300;
const SV_BOUNDARY_BLEND: f64 = 0.3;
const ELLIPSOID_TINY: f64 = 0.000_000_01;

#[inline]
fn sqr(x: f64) -> f64 {
    x * x
}

#[inline]
fn eq0(x: f64) -> bool {
    x.abs() <= ROUNDOFF
}

#[inline]
fn normalize(v: Vector3<f64>) -> Vector3<f64> {
    let n = v.norm();
    if n > 0.0 { v / n } else { v }
}

/// Closest point on the ellipse (x/a)²+(y/b)²=1 to (u, v) (Eberly, Graphics Gems IV).
fn closest_point_to_ellipse(a: f64, b: f64, u: f64, v: f64) -> (f64, f64) {
    let (a2, b2) = (a * a, b * b);
    let (a2u2, b2v2) = (a2 * u * u, b2 * v * v);
    let near_x = eq0(u);
    let near_y = eq0(v);
    if near_x && near_y {
        return if a < b { (if u < 0.0 { -a } else { a }, v) } else { (u, if v < 0.0 { -b } else { b }) };
    }
    if near_x {
        if a >= b || v.abs() >= b - a2 / b {
            return (u, if v >= 0.0 { b } else { -b });
        }
        let y = b2 * v / (b2 - a2);
        let ydb = y / b;
        return (a * (1.0 - ydb * ydb).abs().sqrt(), y);
    }
    if near_y {
        if b >= a || u.abs() >= a - b2 / a {
            return (if u >= 0.0 { a } else { -a }, v);
        }
        let x = a2 * u / (a2 - b2);
        let xda = x / a;
        return (x, b * (1.0 - xda * xda).abs().sqrt());
    }
    let mut t = if sqr(u / a) + sqr(v / b) < 1.0 { 0.0 } else { a.max(b) * (u * u + v * v).sqrt() };
    let (mut p, mut q) = (t + a2, t + b2);
    for _ in 0..64 {
        p = t + a2;
        q = t + b2;
        let f = p * p * q * q - a2u2 * q * q - b2v2 * p * p;
        if f.abs() < 1e-9 {
            break;
        }
        let fp = 2.0 * (p * q * (p + q) - a2u2 * q - b2v2 * p);
        t -= f / fp;
    }
    (a2 * u / p, b2 * v / q)
}

/// Closest point on the ellipsoid with semi-axes `r` to `p`; `special` forces
/// the 2-D reduction in the plane normal to that axis (OpenSim `findClosestPoint`).
/// `dims` are the un-normalised dimensions used to choose among special cases.
fn closest_point(r: &Vector3<f64>, p: &Vector3<f64>, special: Option<usize>, dims: &Vector3<f64>) -> Vector3<f64> {
    let (a, b, c) = (r.x, r.y, r.z);
    let (u, v, w) = (p.x, p.y, p.z);
    let mut axis = special;
    if axis.is_none() {
        let mut min_sum = f64::INFINITY;
        for i in 0..3 {
            if eq0(p[i]) {
                let sum: f64 = (0..3).filter(|j| *j != i).map(|j| dims[j]).sum();
                if min_sum > sum {
                    axis = Some(i);
                    min_sum = sum;
                }
            }
        }
    }
    match axis {
        Some(0) => {
            let (y, z) = closest_point_to_ellipse(b, c, v, w);
            return Vector3::new(u, y, z);
        }
        Some(1) => {
            let (z, x) = closest_point_to_ellipse(c, a, w, u);
            return Vector3::new(x, v, z);
        }
        Some(2) => {
            let (x, y) = closest_point_to_ellipse(a, b, u, v);
            return Vector3::new(x, y, w);
        }
        _ => {}
    }
    let (a2, b2, c2) = (a * a, b * b, c * c);
    let (a2u2, b2v2, c2w2) = (a2 * u * u, b2 * v * v, c2 * w * w);
    let mut t = if sqr(u / a) + sqr(v / b) + sqr(w / c) < 1.0 { 0.0 } else { a.max(b).max(c) * (u * u + v * v + w * w).sqrt() };
    let mut last = Vector3::new(u, v, w);
    for _ in 0..64 {
        let (pp, q, rr) = (t + a2, t + b2, t + c2);
        let (p2, q2, r2) = (pp * pp, q * q, rr * rr);
        let f = p2 * q2 * r2 - a2u2 * q2 * r2 - b2v2 * p2 * r2 - c2w2 * p2 * q2;
        last = Vector3::new(a2 * u / pp, b2 * v / q, c2 * w / rr);
        if f.abs() < 1e-9 {
            return last;
        }
        let (pq, pr, qr) = (pp * q, pp * rr, q * rr);
        let pqr = pp * q * rr;
        let fp = 2.0 * (pqr * (qr + pr + pq) - a2u2 * qr * (q + rr) - b2v2 * pr * (pp + rr) - c2w2 * pq * (pp + q));
        t -= f / fp;
    }
    last
}

/// Move `r1` to the point of the plane (vs, vs4) on the ellipsoid whose
/// tangent line passes through `p1` (OpenSim `calcTangentPoint`).
fn tangent_point(p1e: f64, r1: &mut Vector3<f64>, p1: &Vector3<f64>, m: &Vector3<f64>, a: &Vector3<f64>, vs: &Vector3<f64>, vs4: f64) {
    if p1e.abs() < 0.0001 {
        *r1 = *p1;
        return;
    }
    let a2 = a.component_mul(a);
    let residual = |r1: &Vector3<f64>, d1: f64| -> Vector4<f64> {
        let nr1 = 2.0 * (r1 - m).component_div(&a2);
        let mut e1 = -1.0;
        for i in 0..3 {
            e1 += sqr((r1[i] - m[i]) / a[i]);
        }
        Vector4::new(vs.dot(r1) + vs4, e1, nr1.dot(r1) + d1, nr1.dot(p1) + d1)
    };
    let nr1 = 2.0 * (*r1 - m).component_div(&a2);
    let mut d1 = -nr1.dot(r1);
    let mut ee = residual(r1, d1);
    let mut ssqo = ee.norm_squared();
    let mut ssq = ssqo;
    let mut alpha = 0.01;
    let (maxit, maxit2) = (50, 1000);
    let mut nit = 0;
    while ssq > ELLIPSOID_TINY && nit < maxit {
        nit += 1;
        let mut dedth = Matrix4::<f64>::zeros();
        for i in 0..3 {
            dedth[(i, 0)] = vs[i];
            dedth[(i, 1)] = 2.0 * (r1[i] - m[i]) / a2[i];
            dedth[(i, 2)] = 2.0 * (2.0 * r1[i] - m[i]) / a2[i];
            dedth[(i, 3)] = 2.0 * p1[i] / a2[i];
        }
        dedth[(3, 2)] = 1.0;
        dedth[(3, 3)] = 1.0;
        let p1r1 = normalize(p1 - *r1);
        let p1m = normalize(p1 - m);
        let pcos = p1r1.dot(&p1m);
        let dd = if pcos > 0.1 { 1.0 - pcos.powi(100) } else { 1.0 };
        let v = -(dedth * ee);
        let mut dedth2 = dedth * dedth.transpose();
        let diag = dedth2.diagonal();
        let mut vt = Vector4::zeros();
        let mut nit2 = 0;
        while ssq >= ssqo && nit2 < maxit2 {
            for i in 0..4 {
                dedth2[(i, i)] = diag[i] * (1.0 + alpha);
            }
            let inv = dedth2.try_inverse().unwrap_or_else(Matrix4::identity);
            vt = dd * (inv * v) / 16.0;
            for i in 0..3 {
                r1[i] += vt[i];
            }
            d1 += vt[3];
            ee = residual(r1, d1);
            ssqo = ssq;
            ssq = ee.norm_squared();
            alpha *= 4.0;
            nit2 += 1;
        }
        alpha /= 8.0;
        let mut fakt = 0.5;
        nit2 = 0;
        while ssq <= ssqo && nit2 < maxit2 {
            fakt *= 2.0;
            for i in 0..3 {
                r1[i] += vt[i] * fakt;
            }
            d1 += vt[3] * fakt;
            ee = residual(r1, d1);
            ssqo = ssq;
            ssq = ee.norm_squared();
            nit2 += 1;
        }
        for i in 0..3 {
            r1[i] -= vt[i] * fakt;
        }
        d1 -= vt[3] * fakt;
        ee = residual(r1, d1);
        ssq = ee.norm_squared();
        ssqo = ssq;
    }
}

/// The section of the ellipsoid by the plane (vs, vs4), parameterised by the
/// angle φ about the point a0 where the plane meets the coordinate axis most
/// normal to it (OpenSim `CalcDistanceOnEllipsoid`).
struct Section {
    a0: Vector3<f64>,
    ar1: Vector3<f64>,
    vsy: Vector3<f64>,
    f2: Vector3<f64>,
    inv_a: Vector3<f64>,
    cc: f64,
    /// Signed total angle from r1 to r2.
    span: f64,
}

impl Section {
    fn new(r1: &Vector3<f64>, r2: &Vector3<f64>, m: &Vector3<f64>, a: &Vector3<f64>, vs: &Vector3<f64>, vs4: f64, far_side: bool) -> Section {
        let mut imax = 0;
        for i in 1..3 {
            if vs[i].abs() > vs[imax].abs() {
                imax = i;
            }
        }
        let mut u = Vector3::zeros();
        u[imax] = 1.0;
        let mu = (-vs.dot(m) - vs4) / vs.dot(&u);
        let a0 = m + mu * u;
        let ar1 = normalize(r1 - a0);
        let ar2 = normalize(r2 - a0);
        let phi0 = ar1.dot(&ar2).acos();
        let span = if far_side { -(2.0 * std::f64::consts::PI - phi0) } else { phi0 };
        let vsz = normalize(ar1.cross(&ar2));
        let vsy = vsz.cross(&ar1);
        let inv_a = Vector3::new(1.0 / a.x, 1.0 / a.y, 1.0 / a.z);
        let f2 = (a0 - m).component_mul(&inv_a);
        let cc = f2.dot(&f2) - 1.0;
        Section { a0, ar1, vsy, f2, inv_a, cc, span }
    }

    /// Point at angle φ.
    fn point(&self, phi: f64) -> Vector3<f64> {
        let r = phi.cos() * self.ar1 + phi.sin() * self.vsy;
        let f1 = r.component_mul(&self.inv_a);
        let aa = f1.dot(&f1);
        let bb = 2.0 * f1.dot(&self.f2);
        let mu3 = (-bb + (bb * bb - 4.0 * aa * self.cc).sqrt()) / (2.0 * aa);
        self.a0 + mu3 * r
    }

    /// |ds/dφ| at angle φ.
    fn speed(&self, phi: f64) -> f64 {
        let (s, c) = phi.sin_cos();
        let r = c * self.ar1 + s * self.vsy;
        let dr = -s * self.ar1 + c * self.vsy;
        let f1 = r.component_mul(&self.inv_a);
        let df1 = dr.component_mul(&self.inv_a);
        let aa = f1.dot(&f1);
        let bb = 2.0 * f1.dot(&self.f2);
        let mu = (-bb + (bb * bb - 4.0 * aa * self.cc).sqrt()) / (2.0 * aa);
        let daa = 2.0 * f1.dot(&df1);
        let dbb = 2.0 * df1.dot(&self.f2);
        let dmu = -(daa * mu * mu + dbb * mu) / (2.0 * aa * mu + bb);
        (dmu * r + mu * dr).norm()
    }

    /// Arc length from r1 to r2 by composite 8-point Gauss–Legendre quadrature.
    fn arc_length(&self) -> f64 {
        const X: [f64; 4] = [0.183_434_642_495_649_8, 0.525_532_409_916_329, 0.796_666_477_413_626_7, 0.960_289_856_497_536_3];
        const W: [f64; 4] = [0.362_683_783_378_362, 0.313_706_645_877_887_3, 0.222_381_034_453_374_5, 0.101_228_536_290_376_3];
        let panels = ((self.span.abs() / (std::f64::consts::PI / 8.0)).ceil() as usize).max(1);
        let h = self.span / panels as f64;
        let mut sum = 0.0;
        for k in 0..panels {
            let mid = (k as f64 + 0.5) * h;
            for i in 0..4 {
                sum += W[i] * (self.speed(mid + 0.5 * h * X[i]) + self.speed(mid - 0.5 * h * X[i]));
            }
        }
        (sum * 0.5 * h).abs()
    }
}

/// Number of surface points of the discrete geodesic in [`wrap_exact`].
pub const GEODESIC_POINTS: usize = 24;

/// Wrap segment p1→p2 (ellipsoid frame) over an ellipsoid with semi-axes `dims`,
/// as OpenSim 4.6 does (with the section's exact arc length).
pub fn wrap(p1: Vector3<f64>, p2: Vector3<f64>, dims: Vector3<f64>, quadrant: Quadrant, method: WrapMethod) -> WrapOutcome {
    wrap_impl(p1, p2, dims, quadrant, method, false)
}

/// OpenSim's wrap decision and side, relaxed to the shortest path over the surface.
pub fn wrap_exact(p1: Vector3<f64>, p2: Vector3<f64>, dims: Vector3<f64>, quadrant: Quadrant, method: WrapMethod) -> WrapOutcome {
    wrap_impl(p1, p2, dims, quadrant, method, true)
}

fn wrap_impl(p1: Vector3<f64>, p2: Vector3<f64>, dims: Vector3<f64>, quadrant: Quadrant, method: WrapMethod, exact: bool) -> WrapOutcome {
    // OpenSim works on the ellipsoid scaled to a mean semi-axis of 1.
    let factor = 3.0 / (dims.x + dims.y + dims.z);
    let p1 = p1 * factor;
    let p2 = p2 * factor;
    let m = Vector3::zeros();
    let a = dims * factor;
    let (p1e, p2e) = (level(&p1, &m, &a), level(&p2, &m, &a));
    if p1e < -0.0001 || p2e < -0.0001 {
        return WrapOutcome::none(WrapCode::InsideRadius);
    }
    let Some((mut r1, mut r2)) = chord_intersections(&p1, &p2, &m, &a) else { return WrapOutcome::none(WrapCode::NoWrap) };
    let plane = plane_point(method, &r1, &r2, &(p1 - p2), &m, &a, &dims);
    let mut c1 = plane.c1;
    if plane.use_c1 {
        r1 = c1;
        r2 = c1;
    }
    if quadrant.sign != 0 {
        flip_to_quadrant(&mut c1, &mut r1, &mut r2, plane.fan_weight, quadrant, &m, &a, &dims);
    }

    // Wrapping plane through p1, p2 and c1.
    let p1c1 = p1 - c1;
    let vs = normalize((p1 - p2).cross(&p1c1));
    let vs4 = -vs.dot(&c1);
    tangent_point(p1e, &mut r1, &p1, &m, &a, &vs, vs4);
    tangent_point(p2e, &mut r2, &p2, &m, &a, &vs, vs4);
    let section = wrapping_side(&p1, &p2, &r1, &r2, &m, &a, &vs, vs4, quadrant.sign != 0, factor);
    if exact {
        return relaxed_outcome(&section, &p1, &p2, &a, factor);
    }
    let length = section.arc_length() / factor;
    WrapOutcome { code: WrapCode::Mandatory, r1: r1 / factor, r2: r2 / factor, length, valid: true }
}

/// Σ((p − m)ᵢ/aᵢ)² − 1: negative inside the ellipsoid.
fn level(p: &Vector3<f64>, m: &Vector3<f64>, a: &Vector3<f64>) -> f64 {
    let mut e = -1.0;
    for i in 0..3 {
        e += sqr((p[i] - m[i]) / a[i]);
    }
    e
}

/// Where the segment p1→p2 enters and leaves the ellipsoid; `None` when it
/// does not cross it (or its ends are in the same direction from the centre).
fn chord_intersections(p1: &Vector3<f64>, p2: &Vector3<f64>, m: &Vector3<f64>, a: &Vector3<f64>) -> Option<(Vector3<f64>, Vector3<f64>)> {
    let p1p2 = p1 - p2;
    let p1m = normalize(p1 - m);
    let p2m = normalize(p2 - m);
    let ppm = p1m.dot(&p2m) - 1.0;
    if ppm.abs() < 0.0001 {
        return None;
    }
    let f1 = p1p2.component_div(a);
    let f2 = (p2 - m).component_div(a);
    let aa = f1.dot(&f1);
    let bb = 2.0 * f1.dot(&f2);
    let cc = f2.dot(&f2) - 1.0;
    let disc = bb * bb - 4.0 * aa * cc;
    if disc < 0.0 {
        return None;
    }
    let l1 = (-bb + disc.sqrt()) / (2.0 * aa);
    let l2 = (-bb - disc.sqrt()) / (2.0 * aa);
    if !(0.0 < l1 && l1 < 1.0) || !(0.0 < l2 && l2 < 1.0) {
        return None;
    }
    Some((p2 + l1 * p1p2, p2 + l2 * p1p2))
}

/// The surface point c1 that fixes the wrapping plane.
struct PlanePoint {
    c1: Vector3<f64>,
    /// Whether c1 also starts the tangent-point solves (else the chord's intersections do).
    use_c1: bool,
    /// Weight of the fan technique in c1 (−∞: none).
    fan_weight: f64,
}

/// c1 by the axial ("Frans") technique along the axis most parallel to the
/// muscle line, blended with the fan technique (hybrid), or the closest point
/// to the chord's midpoint (midpoint method). OpenSim's plane point `sv` is
/// only drawn, never used, and is not computed here.
fn plane_point(method: WrapMethod, r1: &Vector3<f64>, r2: &Vector3<f64>, p1p2: &Vector3<f64>, m: &Vector3<f64>, a: &Vector3<f64>, dims: &Vector3<f64>) -> PlanePoint {
    let r1r2 = r2 - r1;
    if !matches!(method, WrapMethod::Hybrid | WrapMethod::Axial) {
        let sv = r1 + 0.5 * (r2 - r1);
        return PlanePoint { c1: closest_point(a, &sv, None, dims), use_c1: true, fan_weight: f64::NEG_INFINITY };
    }
    let mut mu = normalize(*p1p2);
    let mut t = Vector3::zeros();
    let mut t_c1 = [Vector3::zeros(); 3];
    for i in 0..3 {
        mu[i] = mu[i].abs();
        t[i] = (m[i] - r1[i]) / r1r2[i];
        t_c1[i] = closest_point(a, &(r1 + t[i] * r1r2), Some(i), dims);
    }
    let mut best = 0;
    for i in 1..3 {
        if mu[i] > mu[best] {
            best = i;
        }
    }
    if method == WrapMethod::Hybrid && mu[best] > MU_BLEND_MIN {
        let tb = t[best];
        let s = if !(0.0..=1.0).contains(&tb) {
            0.0
        } else if tb < SV_BOUNDARY_BLEND {
            tb / SV_BOUNDARY_BLEND
        } else if tb > 1.0 - SV_BOUNDARY_BLEND {
            (1.0 - tb) / SV_BOUNDARY_BLEND
        } else {
            1.0
        };
        if s < 1.0 {
            mu[best] = MU_BLEND_MIN + s * (mu[best] - MU_BLEND_MIN);
        }
    }
    let mut c1 = Vector3::zeros();
    let mut fan_weight = f64::NEG_INFINITY;
    if method == WrapMethod::Axial || mu[best] > MU_BLEND_MIN {
        c1 = t_c1[best];
    }
    if method == WrapMethod::Hybrid && mu[best] < MU_BLEND_MAX {
        // Fan technique: average the directions from chord samples to their closest surface points.
        let mut v_sum = Vector3::zeros();
        let mid = r1 + 0.5 * r1r2;
        for i in 1..NUM_FAN_SAMPLES - 1 {
            let tt = i as f64 / NUM_FAN_SAMPLES as f64;
            let s = r1 + tt * r1r2;
            let c = closest_point(a, &s, None, dims);
            v_sum += normalize(c - s);
        }
        let v_sum = normalize(v_sum);
        let fan_c1 = mid + v_sum;
        if mu[best] <= MU_BLEND_MIN {
            c1 = closest_point(a, &fan_c1, None, dims);
            fan_weight = 1.0;
        } else {
            let tt = (mu[best] - MU_BLEND_MIN) / (MU_BLEND_MAX - MU_BLEND_MIN);
            let one_minus = 1.0 - tt;
            let fan_surface = closest_point(a, &fan_c1, None, dims);
            let blended = tt * c1 + one_minus * fan_surface;
            c1 = closest_point(a, &blended, None, dims);
            fan_weight = one_minus;
        }
    }
    let use_c1 = if method == WrapMethod::Axial { t[best] > 0.0 && t[best] < 1.0 } else { true };
    PlanePoint { c1, use_c1, fan_weight }
}

/// Flip c1 to the active side of a constrained ellipsoid (r1, r2 restart there).
#[allow(clippy::too_many_arguments)]
fn flip_to_quadrant(c1: &mut Vector3<f64>, r1: &mut Vector3<f64>, r2: &mut Vector3<f64>, fan_weight: f64, quadrant: Quadrant, m: &Vector3<f64>, a: &Vector3<f64>, dims: &Vector3<f64>) {
    let (wrap_axis, wrap_sign) = (quadrant.axis, quadrant.sign);
    let dist = c1[wrap_axis] - m[wrap_axis];
    if dsign(dist) == wrap_sign {
        return;
    }
    let orig_c1 = *c1;
    c1[wrap_axis] = -c1[wrap_axis];
    *r1 = *c1;
    *r2 = *c1;
    // OpenSim tests `EQUAL_WITHIN_ERROR(fanWeight, -Infinity)` here, which is
    // never true (−∞ − −∞ is NaN), so a pure axial c1 is flipped unblended.
    let fan_weight = fan_weight.min(1.0);
    if fan_weight > 0.0 {
        let bisection = (orig_c1[wrap_axis] + c1[wrap_axis]) / 2.0;
        c1[wrap_axis] += fan_weight * (bisection - c1[wrap_axis]);
        let tc1 = *c1;
        *c1 = closest_point(a, &tc1, None, dims);
    }
}

/// The section of the wrapping plane from r1 to r2, the far way round when a
/// constrained ellipsoid's wrong-way check (on the first and last interior
/// samples of OpenSim's 1 mm discretisation) says so.
#[allow(clippy::too_many_arguments)]
fn wrapping_side(
    p1: &Vector3<f64>,
    p2: &Vector3<f64>,
    r1: &Vector3<f64>,
    r2: &Vector3<f64>,
    m: &Vector3<f64>,
    a: &Vector3<f64>,
    vs: &Vector3<f64>,
    vs4: f64,
    constrained: bool,
    factor: f64,
) -> Section {
    let section = Section::new(r1, r2, m, a, vs, vs4, false);
    if !constrained {
        return section;
    }
    let chord = (r1 - r2).norm() / factor;
    let n = ((chord / 0.001) as usize).min(499);
    if n >= 2 {
        let dphi = section.span / n as f64;
        let w1 = section.point(dphi);
        let w2 = section.point((n - 1) as f64 * dphi);
        let r1p1 = normalize(p1 - r1);
        let r1w1 = normalize(w1 - r1);
        let r2p2 = normalize(p2 - r2);
        let r2w2 = normalize(w2 - r2);
        if r1p1.dot(&r1w1) > 0.0 || r2p2.dot(&r2w2) > 0.0 {
            return Section::new(r1, r2, m, a, vs, vs4, true);
        }
    }
    section
}

/// OpenSim's section relaxed to the discrete geodesic (see [`wrap_exact`]), in the unscaled frame.
fn relaxed_outcome(section: &Section, p1: &Vector3<f64>, p2: &Vector3<f64>, a: &Vector3<f64>, factor: f64) -> WrapOutcome {
    let mut pts: Vec<Vector3<f64>> = (0..GEODESIC_POINTS).map(|k| section.point(section.span * k as f64 / (GEODESIC_POINTS - 1) as f64)).collect();
    super::geodesic::relax_geodesic(p1, p2, a, &mut pts, true);
    let guarded = pts.clone();
    let surface = |p: &[Vector3<f64>]| p.windows(2).map(|w| (w[1] - w[0]).norm()).sum::<f64>();
    super::geodesic::relax_geodesic(p1, p2, a, &mut pts, false);
    // If the free pass slid towards the degenerate shortcut through the
    // solid (surface part collapsing), keep the tangent-constrained path.
    if surface(&pts) < 0.5 * surface(&guarded) {
        pts = guarded;
    }
    // The minimised surface term √((n−1)Σℓ²) (= Σℓ for equal chords), so
    // that the total length is exactly the minimised objective.
    let s2: f64 = pts.windows(2).map(|w| (w[1] - w[0]).norm_squared()).sum();
    let length = ((GEODESIC_POINTS - 1) as f64 * s2).sqrt();
    WrapOutcome { code: WrapCode::Mandatory, r1: pts[0] / factor, r2: pts[GEODESIC_POINTS - 1] / factor, length: length / factor, valid: true }
}

/// Points along the wrapped section from r1 to r2 (surface frame), for drawing.
pub fn section_points(out: &mut Vec<Vector3<f64>>, r1: Vector3<f64>, r2: Vector3<f64>, p1: Vector3<f64>, dims: Vector3<f64>, samples: usize) {
    // Rebuild the plane from p1, r1, r2 (all on it) and sample it.
    let factor = 3.0 / (dims.x + dims.y + dims.z);
    let (r1s, r2s, p1s, a) = (r1 * factor, r2 * factor, p1 * factor, dims * factor);
    let vs = normalize((p1s - r1s).cross(&(r2s - r1s)));
    let vs4 = -vs.dot(&r1s);
    let sec = Section::new(&r1s, &r2s, &Vector3::zeros(), &a, &vs, vs4, false);
    out.clear();
    for k in 0..=samples {
        out.push(sec.point(sec.span * k as f64 / samples as f64) / factor);
    }
}
