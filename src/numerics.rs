//! Small numerical building blocks shared by the stages: bracketed root
//! finding (argmin's Brent solver behind a bracket search) and quadrature.

use argmin::core::{CostFunction, Executor, State};
use argmin::solver::brent::BrentRoot;

use crate::error::{Error, Result};

struct Scalar<'a>(&'a dyn Fn(f64) -> f64);

impl CostFunction for Scalar<'_> {
    type Param = f64;
    type Output = f64;
    fn cost(&self, p: &f64) -> std::result::Result<f64, argmin::core::Error> {
        Ok((self.0)(*p))
    }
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
