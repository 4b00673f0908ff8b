//! Fitting and discovery: minimisers behind one small interface, fits of
//! effect constants to measurements.

pub mod benchmark;
pub mod calibration;
pub mod discovery;
pub mod elastic_constants;
pub mod history_fit;
pub mod synthetic;
pub mod twitch_fit;

use argmin::core::{CostFunction, Executor, State};
use argmin::solver::neldermead::NelderMead;

use crate::error::{Error, Result};

struct Cost<'a>(&'a dyn Fn(&[f64]) -> f64);

impl CostFunction for Cost<'_> {
    type Param = Vec<f64>;
    type Output = f64;
    fn cost(&self, p: &Vec<f64>) -> std::result::Result<f64, argmin::core::Error> {
        let v = (self.0)(p);
        Ok(if v.is_finite() { v } else { f64::MAX })
    }
}

/// Minimise `f` from `x0` by Nelder–Mead (argmin), the initial simplex spanned
/// by `step` along each axis; stops at `max_iters` or when the simplex's cost
/// spread falls below `tol`. Returns the best point and its cost.
pub fn nelder_mead(f: &dyn Fn(&[f64]) -> f64, x0: &[f64], step: &[f64], tol: f64, max_iters: u64) -> Result<(Vec<f64>, f64)> {
    let mut simplex = vec![x0.to_vec()];
    for (i, s) in step.iter().enumerate() {
        let mut p = x0.to_vec();
        p[i] += s;
        simplex.push(p);
    }
    let solver = NelderMead::new(simplex).with_sd_tolerance(tol).map_err(|e| Error::Numerical { context: "Nelder–Mead".into(), message: e.to_string() })?;
    let res = Executor::new(Cost(f), solver).configure(|s| s.max_iters(max_iters)).run().map_err(|e| Error::Numerical { context: "Nelder–Mead".into(), message: e.to_string() })?;
    let best = res.state.get_best_param().cloned().ok_or_else(|| Error::Numerical { context: "Nelder–Mead".into(), message: "no best point".into() })?;
    let cost = res.state.get_best_cost();
    Ok((best, cost))
}
