//! The discrete geodesic over an ellipsoid between two points off it, for
//! [`super::ellipsoid::wrap_exact`]: points on the surface relaxed by
//! Newton's method on the constraint manifold.

use nalgebra::{Matrix2, Matrix3, Vector2, Vector3};

use crate::numerics::SymmetricBand;

/// Relax points x_k on the ellipsoid (semi-axes `a`, centred at the origin)
/// to the discrete geodesic from p1 to p2: minimise
/// |p1 − x₀| + |x_{n−1} − p2| + √((n−1)·Σ|x_{k+1} − x_k|²), whose surface term
/// equals the polyline length when the chords are equal (Cauchy–Schwarz) and
/// penalises unequal ones, so points cannot bunch up. The end points are kept
/// tangent to the lines from p1 and p2 — on the polar plane of p1 (xᵀA p1 = 1,
/// A = diag(1/a²)), where the tangent points from p1 lie — so the straight
/// segments never cut through the solid (`tangency`). With the tangency
/// constraint the minimum is robust but not exactly stationary for the free
/// problem; a second pass without it, started there, converges to the nearby
/// free minimum (whose length is then stationary in every point). Newton's
/// method on the constraint manifold with a backtracking line search; each
/// Newton system is a band (points couple to their neighbours) less a rank-one
/// term, solved in O(n) by a band Cholesky and Sherman–Morrison.
pub(super) fn relax_geodesic(p1: &Vector3<f64>, p2: &Vector3<f64>, a: &Vector3<f64>, x: &mut [Vector3<f64>], tangency: bool) {
    let problem = Geodesic::new(p1, p2, a, x.len(), tangency);
    // Start on the constraint manifold.
    if tangency {
        let n = x.len();
        x[0] = problem.project(0, x[0]);
        x[n - 1] = problem.project(n - 1, x[n - 1]);
    }
    let mut current = problem.objective(x);
    for _ in 0..60 {
        let system = problem.newton_system(x);
        if system.gr.iter().fold(0.0f64, |acc, v| acc.max(v.abs())) < 1e-12 {
            return;
        }
        let Some(delta) = system.solve() else { return };
        if !problem.line_search(x, &system.step_of(&delta, &problem), &mut current) {
            return;
        }
    }
}

/// The relaxation's fixed data: end points, the ellipsoid's A = diag(1/a²),
/// the polar planes of the end points and the reduced coordinates.
struct Geodesic<'p> {
    p1: &'p Vector3<f64>,
    p2: &'p Vector3<f64>,
    inv_a2: Vector3<f64>,
    /// A p1, A p2: the polar planes wᵀx = 1.
    w1: Vector3<f64>,
    w2: Vector3<f64>,
    /// The centres of the sections by those planes.
    c1: Vector3<f64>,
    c2: Vector3<f64>,
    n: usize,
    tangency: bool,
    /// Point k's first reduced coordinate.
    offset: Vec<usize>,
    reduced: usize,
}

/// One Newton system in reduced coordinates: the band Tᵀ H T less β v vᵀ, the
/// reduced gradient, and the tangent bases T.
struct NewtonSystem {
    gr: Vec<f64>,
    v: Vec<f64>,
    band: SymmetricBand,
    beta: f64,
    basis: Vec<[Vector3<f64>; 2]>,
}

impl<'p> Geodesic<'p> {
    fn new(p1: &'p Vector3<f64>, p2: &'p Vector3<f64>, a: &Vector3<f64>, n: usize, tangency: bool) -> Self {
        let inv_a2 = Vector3::new(1.0 / (a.x * a.x), 1.0 / (a.y * a.y), 1.0 / (a.z * a.z));
        let quad = |v: &Vector3<f64>| v.component_mul(v).dot(&inv_a2);
        let mut g = Geodesic { p1, p2, inv_a2, w1: p1.component_mul(&inv_a2), w2: p2.component_mul(&inv_a2), c1: p1 / quad(p1), c2: p2 / quad(p2), n, tangency, offset: Vec::new(), reduced: 0 };
        // Reduced coordinates: two tangent directions per point, one at a
        // tangency-constrained end.
        g.offset = (0..n)
            .scan(0, |o, k| {
                let at = *o;
                *o += g.dims_of(k);
                Some(at)
            })
            .collect();
        g.reduced = g.offset[n - 1] + g.dims_of(n - 1);
        g
    }

    fn quad(&self, v: &Vector3<f64>) -> f64 {
        v.component_mul(v).dot(&self.inv_a2)
    }

    /// Whether point k is a tangency-constrained end.
    fn ends(&self, k: usize) -> bool {
        self.tangency && (k == 0 || k == self.n - 1)
    }

    fn dims_of(&self, k: usize) -> usize {
        if self.ends(k) { 1 } else { 2 }
    }

    /// Onto the surface (radially), or at a constrained end onto the section
    /// by the polar plane of its end point.
    fn project(&self, k: usize, v: Vector3<f64>) -> Vector3<f64> {
        if !self.ends(k) {
            return v / self.quad(&v).sqrt();
        }
        let (w, c) = if k == 0 { (&self.w1, &self.c1) } else { (&self.w2, &self.c2) };
        let y = v - w * ((w.dot(&v) - 1.0) / w.dot(w));
        let d = y - c;
        // (c + s d)ᵀA(c + s d) = 1 with cᵀA d = 0 in the plane: s² dᵀA d = 1 − cᵀA c.
        let s2 = (1.0 - self.quad(c)) / self.quad(&d);
        c + d * s2.max(0.0).sqrt()
    }

    fn objective(&self, x: &[Vector3<f64>]) -> f64 {
        let m = (self.n - 1) as f64;
        let s: f64 = x.windows(2).map(|w| (w[1] - w[0]).norm_squared()).sum();
        (x[0] - self.p1).norm() + (self.p2 - x[self.n - 1]).norm() + (m * s).sqrt()
    }

    /// The Newton system at `x`, projected onto the tangent spaces.
    fn newton_system(&self, x: &[Vector3<f64>]) -> NewtonSystem {
        let n = self.n;
        let m = (n - 1) as f64;
        let s: f64 = x.windows(2).map(|w| (w[1] - w[0]).norm_squared()).sum();
        let w = (m * s).sqrt();
        // Gradient of Σ|x_{k+1} − x_k|² (gs) and of the objective (g).
        let gs: Vec<Vector3<f64>> = (0..n)
            .map(|k| {
                let mut v = Vector3::zeros();
                if k > 0 {
                    v += 2.0 * (x[k] - x[k - 1]);
                }
                if k + 1 < n {
                    v += 2.0 * (x[k] - x[k + 1]);
                }
                v
            })
            .collect();
        let c = m / (2.0 * w);
        let mut g: Vec<Vector3<f64>> = gs.iter().map(|v| v * c).collect();
        // The Hessian is block tridiagonal (point k couples to k ± 1 only)
        // minus the rank-one term β gs gsᵀ of the square root: its diagonal
        // blocks here, the off-diagonal ones −2c I.
        let mut diag: Vec<Matrix3<f64>> = (0..n).map(|k| Matrix3::identity() * (c * 2.0 * ((k > 0) as usize + (k + 1 < n) as usize) as f64)).collect();
        let beta = m * m / (4.0 * w * w * w);
        for (k, p, sign) in [(0usize, self.p1, 1.0f64), (n - 1, self.p2, -1.0)] {
            let d = if sign > 0.0 { x[k] - p } else { p - x[k] };
            let l = d.norm();
            let u = d / l;
            g[k] += u * sign;
            diag[k] += (Matrix3::identity() - u * u.transpose()) / l;
        }
        let basis = self.curvature_and_bases(x, &g, &mut diag);
        // Reduced gradient Tᵀg, rank-one vector Tᵀgs and band Tᵀ H T
        // (half-bandwidth 3: two coordinates per point, neighbours only).
        let mut gr = vec![0.0; self.reduced];
        let mut v = vec![0.0; self.reduced];
        let mut band = SymmetricBand::zeros(self.reduced, 3);
        for k in 0..n {
            let ok = self.offset[k];
            for a in 0..self.dims_of(k) {
                let ta = basis[k][a];
                gr[ok + a] = ta.dot(&g[k]);
                v[ok + a] = ta.dot(&gs[k]);
                for b in 0..=a {
                    band.add(ok + a, ok + b, ta.dot(&(diag[k] * basis[k][b])));
                }
                if k + 1 < n {
                    for b in 0..self.dims_of(k + 1) {
                        band.add(ok + a, self.offset[k + 1] + b, -2.0 * c * ta.dot(&basis[k + 1][b]));
                    }
                }
            }
        }
        NewtonSystem { gr, v, band, beta, basis }
    }

    /// The constraint multipliers' curvature added to the diagonal blocks, and
    /// each point's tangent basis (one direction at a constrained end).
    fn curvature_and_bases(&self, x: &[Vector3<f64>], g: &[Vector3<f64>], diag: &mut [Matrix3<f64>]) -> Vec<[Vector3<f64>; 2]> {
        let mut basis: Vec<[Vector3<f64>; 2]> = Vec::with_capacity(self.n);
        for k in 0..self.n {
            let normal = 2.0 * x[k].component_mul(&self.inv_a2);
            let gk = g[k];
            let wp = if k == 0 { self.w1 } else { self.w2 };
            let lambda = if self.ends(k) {
                // ∇L + λ ∇g + μ w = 0 in the least-squares sense.
                let mm = Matrix2::new(normal.dot(&normal), normal.dot(&wp), normal.dot(&wp), wp.dot(&wp));
                let rhs = -Vector2::new(gk.dot(&normal), gk.dot(&wp));
                mm.try_inverse().map(|i| (i * rhs)[0]).unwrap_or(0.0)
            } else {
                -gk.dot(&normal) / normal.dot(&normal)
            };
            for i in 0..3 {
                diag[k][(i, i)] += 2.0 * lambda * self.inv_a2[i];
            }
            let nu = normal.normalize();
            basis.push(if self.ends(k) {
                [nu.cross(&wp).normalize(), Vector3::zeros()]
            } else {
                let t1 = (if nu.x.abs() < 0.9 { Vector3::x() } else { Vector3::y() }).cross(&nu).normalize();
                [t1, nu.cross(&t1)]
            });
        }
        basis
    }

    /// Backtracking line search along `step3` from `x`; true when a step was taken.
    fn line_search(&self, x: &mut [Vector3<f64>], step3: &[Vector3<f64>], current: &mut f64) -> bool {
        let mut step = 1.0;
        for _ in 0..30 {
            let trial: Vec<Vector3<f64>> = (0..self.n).map(|k| self.project(k, x[k] + step3[k] * step)).collect();
            let l = self.objective(&trial);
            if l < *current || (l == *current && step == 1.0) {
                x.copy_from_slice(&trial);
                *current = l;
                return true;
            }
            step *= 0.5;
        }
        false
    }
}

impl NewtonSystem {
    /// The Newton step in reduced coordinates, with a Levenberg–Marquardt
    /// shift μ until (B + μI − β v vᵀ) is positive definite: B + μI by its
    /// band Cholesky, the rank-one downdate by Sherman–Morrison (positive
    /// definite iff 1 − β vᵀ(B + μI)⁻¹v > 0). `None` when no shift helps.
    fn solve(&self) -> Option<Vec<f64>> {
        let (v, beta) = (&self.v, self.beta);
        let rhs: Vec<f64> = self.gr.iter().map(|v| -v).collect();
        let diag_max = (0..v.len()).map(|i| (self.band.get(i, i) - beta * v[i] * v[i]).abs()).fold(0.0, f64::max);
        let mut mu = 0.0;
        loop {
            let mut shifted = self.band.clone();
            shifted.add_diagonal(mu);
            let solved = shifted.cholesky().and_then(|ch| {
                let y = ch.solve(&rhs);
                let z = ch.solve(v);
                let vz: f64 = v.iter().zip(&z).map(|(a, b)| a * b).sum();
                let vy: f64 = v.iter().zip(&y).map(|(a, b)| a * b).sum();
                let denom = 1.0 - beta * vz;
                (denom > 0.0).then(|| y.iter().zip(&z).map(|(yi, zi)| yi + beta * zi * vy / denom).collect::<Vec<f64>>())
            });
            match solved {
                Some(d) => return Some(d),
                None => {
                    mu = if mu == 0.0 { 1e-6 * diag_max } else { mu * 10.0 };
                    if mu > 1e12 {
                        return None;
                    }
                }
            }
        }
    }

    /// A reduced step back in the points' 3-D coordinates.
    fn step_of(&self, delta: &[f64], g: &Geodesic) -> Vec<Vector3<f64>> {
        (0..g.n).map(|k| (0..g.dims_of(k)).map(|a| self.basis[k][a] * delta[g.offset[k] + a]).sum()).collect()
    }
}
