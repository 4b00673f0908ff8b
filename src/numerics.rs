//! Small numerical building blocks shared by the stages: bracketed root
//! finding (argmin's Brent solver behind a bracket search) and quadrature.

use argmin::core::{CostFunction, Executor, State};
use argmin::solver::brent::BrentRoot;

use crate::error::{Error, Result};

/// Numerical fallbacks: places where a solver found no bracket or no
/// consistent branch and a documented substitute was used instead (audit
/// defect D8: they were silent). Each is counted by name, process-wide; the
/// CLI reports the counts at the end of a run, and they go into reports.
pub mod fallbacks {
    use std::collections::BTreeMap;
    use std::sync::Mutex;

    static COUNTS: Mutex<BTreeMap<&'static str, u64>> = Mutex::new(BTreeMap::new());

    /// Count one fallback of kind `what` (a short fixed description).
    pub fn note(what: &'static str) {
        if let Ok(mut c) = COUNTS.lock() {
            *c.entry(what).or_insert(0) += 1;
        }
    }

    /// The counts so far, by kind.
    pub fn counts() -> BTreeMap<&'static str, u64> {
        COUNTS.lock().map(|c| c.clone()).unwrap_or_default()
    }

    /// A one-paragraph summary of the counts (empty when there were none).
    pub fn summary() -> String {
        let c = counts();
        if c.is_empty() {
            return String::new();
        }
        let items: Vec<String> = c.iter().map(|(k, n)| format!("{k}: {n}")).collect();
        format!("numerical fallbacks used (the results there rest on a substitute, see the docs of each): {}", items.join("; "))
    }
}

struct Scalar<'a>(&'a dyn Fn(f64) -> f64);

impl CostFunction for Scalar<'_> {
    type Param = f64;
    type Output = f64;
    fn cost(&self, p: &f64) -> std::result::Result<f64, argmin::core::Error> {
        Ok((self.0)(*p))
    }
}

/// Value at time `t` (s) of a series sampled at `rate` (Hz) from t = 0, by
/// linear interpolation, held at the first and last samples outside (0 for
/// an empty series). The one interpolation of sampled signals: EMG channels,
/// measured trials and replays.
pub fn sample_at(samples: &[f64], rate: f64, t: f64) -> f64 {
    let s = (t * rate).max(0.0);
    let i = s.floor() as usize;
    if i + 1 >= samples.len() {
        return *samples.last().unwrap_or(&0.0);
    }
    let f = s - i as f64;
    samples[i] * (1.0 - f) + samples[i + 1] * f
}

/// Root of `f` in [lo, hi] by Brent's method (argmin). The bracket must
/// change sign; `context` names the caller in the error otherwise.
pub fn brent_root(f: &dyn Fn(f64) -> f64, lo: f64, hi: f64, tol: f64, context: &str) -> Result<f64> {
    let (flo, fhi) = (f(lo), f(hi));
    if !(flo.is_finite() && fhi.is_finite()) {
        return Err(Error::Numerical { context: context.into(), message: format!("non-finite residual at the bracket ends ({flo}, {fhi})") });
    }
    if flo == 0.0 {
        return Ok(lo);
    }
    if fhi == 0.0 {
        return Ok(hi);
    }
    if flo.signum() == fhi.signum() {
        return Err(Error::Numerical { context: context.into(), message: format!("no sign change in [{lo}, {hi}] (residuals {flo}, {fhi})") });
    }
    let res = Executor::new(Scalar(f), BrentRoot::new(lo, hi, tol))
        .configure(|s| s.param(0.5 * (lo + hi)).max_iters(200))
        .run()
        .map_err(|e| Error::Numerical { context: context.into(), message: e.to_string() })?;
    res.state.get_best_param().copied().ok_or_else(|| Error::Numerical { context: context.into(), message: "Brent's method returned no root".into() })
}

/// Find a sign change of `f` by scanning `n` equal steps over [lo, hi]; returns the sub-bracket.
pub fn scan_bracket(f: &dyn Fn(f64) -> f64, lo: f64, hi: f64, n: usize) -> Option<(f64, f64)> {
    let mut a = lo;
    let mut fa = f(a);
    for k in 1..=n {
        let b = lo + (hi - lo) * k as f64 / n as f64;
        let fb = f(b);
        if fa.is_finite() && fb.is_finite() && (fa == 0.0 || fa.signum() != fb.signum()) {
            return Some((a, b));
        }
        a = b;
        fa = fb;
    }
    None
}

/// Root of `f` on a sign-changing bracket [lo, hi] by the Illinois variant of
/// regula falsi, without allocation: for the inner solves that run once per
/// MTC per integration stage, where argmin's executor set-up would dominate.
/// Returns the best point after `max_iter` iterations even if `tol` is not met.
pub fn illinois_root(f: &dyn Fn(f64) -> f64, mut lo: f64, mut hi: f64, tol: f64, max_iter: usize) -> f64 {
    let (mut flo, mut fhi) = (f(lo), f(hi));
    if flo == 0.0 {
        return lo;
    }
    if fhi == 0.0 {
        return hi;
    }
    if !(flo.is_finite() && fhi.is_finite()) || flo.signum() == fhi.signum() {
        fallbacks::note("illinois_root without a bracket: the endpoint with the smaller residual");
        return if flo.abs() < fhi.abs() { lo } else { hi };
    }
    let mut side = 0i8;
    let mut x = 0.5 * (lo + hi);
    for _ in 0..max_iter {
        x = (lo * fhi - hi * flo) / (fhi - flo);
        if !x.is_finite() || x <= lo.min(hi) || x >= lo.max(hi) {
            x = 0.5 * (lo + hi);
        }
        let fx = f(x);
        if fx == 0.0 || (hi - lo).abs() < tol {
            return x;
        }
        if fx.signum() == fhi.signum() {
            hi = x;
            fhi = fx;
            if side == -1 {
                flo *= 0.5;
            }
            side = -1;
        } else {
            lo = x;
            flo = fx;
            if side == 1 {
                fhi *= 0.5;
            }
            side = 1;
        }
    }
    x
}

/// A cubic interpolating spline with the end conditions of Forsythe, Malcolm &
/// Moler (1977, *Computer Methods for Mathematical Computations*, §4.4: third
/// derivatives at the ends matched to divided differences of the end points),
/// the spline CEINMS (`Curve.cpp`) and OpenSim (`SimmSpline`) use. Outside the
/// knots the end values are held, as CEINMS does.
#[derive(Debug, Clone, PartialEq)]
pub struct FmmSpline {
    x: Vec<f64>,
    y: Vec<f64>,
    b: Vec<f64>,
    c: Vec<f64>,
    d: Vec<f64>,
}

impl FmmSpline {
    /// Build from knots (`x` strictly increasing, at least 2 points).
    pub fn new(x: &[f64], y: &[f64]) -> std::result::Result<Self, String> {
        let n = x.len();
        if n < 2 || y.len() != n {
            return Err(format!("a spline needs at least 2 knots and as many y as x values (got {} x, {} y)", x.len(), y.len()));
        }
        if let Some(i) = (1..n).find(|&i| !(x[i] > x[i - 1])) {
            return Err(format!("knot abscissae must increase strictly (x[{}] = {} after x[{}] = {})", i, x[i], i - 1, x[i - 1]));
        }
        if x.iter().chain(y).any(|v| !v.is_finite()) {
            return Err("knots must be finite numbers".into());
        }
        let (mut b, mut c, mut d) = (vec![0.0; n], vec![0.0; n], vec![0.0; n]);
        if n == 2 {
            b[0] = (y[1] - y[0]) / (x[1] - x[0]);
            b[1] = b[0];
            return Ok(Self { x: x.to_vec(), y: y.to_vec(), b, c, d });
        }
        let m = n - 1;
        // Tridiagonal system for σ_i (= c_i / 3 at the end): diagonal b, off-diagonal d, right-hand side c.
        d[0] = x[1] - x[0];
        c[1] = (y[1] - y[0]) / d[0];
        for i in 1..m {
            d[i] = x[i + 1] - x[i];
            b[i] = 2.0 * (d[i - 1] + d[i]);
            c[i + 1] = (y[i + 1] - y[i]) / d[i];
            c[i] = c[i + 1] - c[i];
        }
        b[0] = -d[0];
        b[m] = -d[m - 1];
        c[0] = 0.0;
        c[m] = 0.0;
        if n > 3 {
            let c0 = c[2] / (x[3] - x[1]) - c[1] / (x[2] - x[0]);
            let cm = c[m - 1] / (x[m] - x[n - 3]) - c[n - 3] / (x[m - 1] - x[n - 4]);
            c[0] = c0 * d[0] * d[0] / (x[3] - x[0]);
            c[m] = -cm * d[m - 1] * d[m - 1] / (x[m] - x[n - 4]);
        }
        for i in 1..n {
            let t = d[i - 1] / b[i - 1];
            b[i] -= t * d[i - 1];
            c[i] -= t * c[i - 1];
        }
        c[m] /= b[m];
        for i in (0..m).rev() {
            c[i] = (c[i] - d[i] * c[i + 1]) / b[i];
        }
        b[m] = (y[m] - y[m - 1]) / d[m - 1] + d[m - 1] * (c[m - 1] + 2.0 * c[m]);
        for i in 0..m {
            b[i] = (y[i + 1] - y[i]) / d[i] - d[i] * (c[i + 1] + 2.0 * c[i]);
            d[i] = (c[i + 1] - c[i]) / d[i];
            c[i] *= 3.0;
        }
        c[m] *= 3.0;
        d[m] = d[m - 1];
        Ok(Self { x: x.to_vec(), y: y.to_vec(), b, c, d })
    }

    fn segment(&self, x: f64) -> usize {
        // Index k with x_k ≤ x < x_{k+1}, last segment for x = x_n.
        let n = self.x.len();
        match self.x.partition_point(|&v| v <= x) {
            0 => 0,
            k if k >= n => n - 2,
            k => k - 1,
        }
    }

    /// Value at `x` (end values held outside the knots).
    pub fn value(&self, x: f64) -> f64 {
        let n = self.x.len();
        if x.is_nan() {
            return f64::NAN;
        }
        if x <= self.x[0] {
            return self.y[0];
        }
        if x >= self.x[n - 1] {
            return self.y[n - 1];
        }
        let k = self.segment(x);
        let dx = x - self.x[k];
        self.y[k] + dx * (self.b[k] + dx * (self.c[k] + dx * self.d[k]))
    }

    /// First derivative at `x` (zero outside the knots, where the value is held).
    pub fn derivative(&self, x: f64) -> f64 {
        let n = self.x.len();
        if !(x > self.x[0] && x < self.x[n - 1]) {
            return 0.0;
        }
        let k = self.segment(x);
        let dx = x - self.x[k];
        self.b[k] + dx * (2.0 * self.c[k] + 3.0 * dx * self.d[k])
    }

    /// The knots.
    pub fn knots(&self) -> (&[f64], &[f64]) {
        (&self.x, &self.y)
    }
}

/// Root of a residual that falls from positive at `lo` to negative at `hi`
/// (a fibre-length equilibrium: tendon minus fibre force). Never fails: a
/// residual that is ≥ 0 at `hi` returns `hi` (the MTC is stretched beyond
/// what the longest fibre balances), one ≤ 0 at `lo` returns `lo` (slack);
/// without a sign change at the ends the interval is scanned; Brent's method
/// then solves to `tol`.
pub fn falling_root(r: &dyn Fn(f64) -> f64, lo: f64, hi: f64, tol: f64, context: &str) -> Result<f64> {
    let (rlo, rhi) = (r(lo), r(hi));
    if rhi >= 0.0 {
        return Ok(hi);
    }
    if rlo <= 0.0 {
        return Ok(lo);
    }
    let (a, b) = if rlo.signum() != rhi.signum() { (lo, hi) } else { scan_bracket(r, lo, hi, 400).unwrap_or((lo, hi)) };
    brent_root(r, a, b, tol, context)
}

/// A symmetric band matrix of half-bandwidth `bw` (entries with |i − j| ≤ bw),
/// its lower band stored row by row: the Newton systems of chain-structured
/// problems (a discrete geodesic's points couple only to their neighbours),
/// factored and solved in O(n·bw²) instead of a dense O(n³).
#[derive(Debug, Clone, PartialEq)]
pub struct SymmetricBand {
    n: usize,
    bw: usize,
    lower: Vec<f64>,
}

impl SymmetricBand {
    /// The n × n zero matrix of half-bandwidth `bw`.
    pub fn zeros(n: usize, bw: usize) -> Self {
        Self { n, bw, lower: vec![0.0; n * (bw + 1)] }
    }

    /// Add `v` to entries (i, j) and (j, i); |i − j| must be within the band.
    pub fn add(&mut self, i: usize, j: usize, v: f64) {
        let (i, j) = if i >= j { (i, j) } else { (j, i) };
        assert!(i - j <= self.bw && i < self.n, "entry ({i}, {j}) outside the band");
        self.lower[i * (self.bw + 1) + (i - j)] += v;
    }

    /// Entry (i, j) (zero outside the band).
    pub fn get(&self, i: usize, j: usize) -> f64 {
        let (i, j) = if i >= j { (i, j) } else { (j, i) };
        if i - j > self.bw { 0.0 } else { self.lower[i * (self.bw + 1) + (i - j)] }
    }

    /// Add `v` to every diagonal entry.
    pub fn add_diagonal(&mut self, v: f64) {
        for i in 0..self.n {
            self.lower[i * (self.bw + 1)] += v;
        }
    }

    /// Cholesky factor L Lᵀ (L keeps the band); `None` unless positive definite.
    pub fn cholesky(&self) -> Option<BandCholesky> {
        let (n, bw) = (self.n, self.bw);
        let w = bw + 1;
        let mut l = vec![0.0; n * w];
        for i in 0..n {
            for j in i.saturating_sub(bw)..=i {
                let mut s = self.lower[i * w + (i - j)];
                for k in i.saturating_sub(bw)..j {
                    s -= l[i * w + (i - k)] * l[j * w + (j - k)];
                }
                if i == j {
                    if !(s > 0.0 && s.is_finite()) {
                        return None;
                    }
                    l[i * w] = s.sqrt();
                } else {
                    l[i * w + (i - j)] = s / l[j * w];
                }
            }
        }
        Some(BandCholesky { n, bw, l })
    }
}

/// The Cholesky factor of a [`SymmetricBand`] matrix.
#[derive(Debug, Clone, PartialEq)]
pub struct BandCholesky {
    n: usize,
    bw: usize,
    l: Vec<f64>,
}

impl BandCholesky {
    /// Solve A x = b.
    pub fn solve(&self, b: &[f64]) -> Vec<f64> {
        let (n, bw, w) = (self.n, self.bw, self.bw + 1);
        let l = &self.l;
        let mut y = b.to_vec();
        for i in 0..n {
            let mut s = y[i];
            for k in i.saturating_sub(bw)..i {
                s -= l[i * w + (i - k)] * y[k];
            }
            y[i] = s / l[i * w];
        }
        for i in (0..n).rev() {
            let mut s = y[i];
            for k in i + 1..n.min(i + bw + 1) {
                s -= l[k * w + (k - i)] * y[k];
            }
            y[i] = s / l[i * w];
        }
        y
    }
}

#[cfg(test)]
mod tests {
    use super::SymmetricBand;
    use nalgebra::{DMatrix, DVector};

    /// The band solve against nalgebra's dense Cholesky on the same matrix
    /// (an independent implementation): agreement to round-off.
    #[test]
    fn band_cholesky_matches_dense() {
        let (n, bw) = (23, 3);
        let mut band = SymmetricBand::zeros(n, bw);
        // A deterministic, diagonally dominant band matrix.
        let mut v = 0.37f64;
        let mut next = || {
            v = (v * 9301.0 + 0.49297).fract();
            v - 0.5
        };
        for i in 0..n {
            band.add(i, i, 4.0 + next());
            for j in i.saturating_sub(bw)..i {
                band.add(i, j, next());
            }
        }
        let dense = DMatrix::from_fn(n, n, |i, j| band.get(i, j));
        let b: Vec<f64> = (0..n).map(|i| (i as f64 * 0.7).sin()).collect();
        let x = band.cholesky().expect("positive definite").solve(&b);
        let xd = dense.cholesky().unwrap().solve(&DVector::from_vec(b));
        let err = x.iter().zip(xd.iter()).map(|(a, c)| (a - c).abs()).fold(0.0, f64::max);
        assert!(err < 1e-13, "band vs dense: {err:e}");
        // Indefinite: refused, as the dense factorisation refuses it.
        let mut bad = band.clone();
        bad.add(5, 5, -10.0);
        assert!(bad.cholesky().is_none());
        assert!(DMatrix::from_fn(n, n, |i, j| bad.get(i, j)).cholesky().is_none());
    }
}
