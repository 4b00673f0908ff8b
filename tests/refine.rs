//! The projected Levenberg–Marquardt refinement against analytic optima:
//! Rosenbrock's valley inside the box and with its minimum cut off by a
//! bound, and a linear least-squares problem whose unconstrained optimum lies
//! outside the box (its box-constrained optimum by the KKT conditions).

use brachium::fitting::calibration::refine::{MINPACK_TOLERANCE, refine};

fn rosenbrock(x: &[f64]) -> Option<Vec<f64>> {
    Some(vec![10.0 * (x[1] - x[0] * x[0]), 1.0 - x[0]])
}

#[test]
fn rosenbrock_minimum_inside_the_box() {
    // Analytic minimum (1, 1), objective 0.
    let (x, evals, why) = refine(&rosenbrock, &[-1.2, 1.0], &[[-2.0, 2.0], [-2.0, 2.0]], 2000, MINPACK_TOLERANCE);
    assert!((x[0] - 1.0).abs() < 1e-6 && (x[1] - 1.0).abs() < 1e-6, "{x:?} after {evals} evaluations ({why})");
}

#[test]
fn rosenbrock_minimum_cut_off_by_a_bound() {
    // With x ≤ 0.5: for fixed x the valley floor is y = x², and 1 − x is
    // smallest at the bound, so the optimum is (0.5, 0.25) exactly on it.
    let (x, evals, why) = refine(&rosenbrock, &[-1.2, 1.0], &[[-2.0, 0.5], [-2.0, 2.0]], 2000, MINPACK_TOLERANCE);
    assert_eq!(x[0], 0.5, "held on its bound ({why})");
    assert!((x[1] - 0.25).abs() < 1e-6, "{x:?} after {evals} evaluations ({why})");
}

#[test]
fn linear_problem_with_the_optimum_outside_the_box() {
    // r = A x − b with A = [[1, 0.5], [0, 1], [1, 1]], b = (2, −1, 1):
    // unconstrained optimum x₂ < 0; with x₂ ≥ 0 the optimum has x₂ = 0 and
    // x₁ = argmin (x₁ − 2)² + (x₁ − 1)² = 1.5 (KKT: ∂/∂x₂ = 0.5·(−0.5) + 1 + 0.5 > 0 at the bound).
    let f = |x: &[f64]| Some(vec![x[0] + 0.5 * x[1] - 2.0, x[1] + 1.0, x[0] + x[1] - 1.0]);
    let (x, _, why) = refine(&f, &[0.0, 0.5], &[[-5.0, 5.0], [0.0, 5.0]], 500, MINPACK_TOLERANCE);
    assert_eq!(x[1], 0.0, "{why}");
    assert!((x[0] - 1.5).abs() < 1e-7, "{x:?} ({why})");
}
