//! Seed 001 (Kosterina et al. 2012): the state-space method's force
//! redevelopment fit. The rise and fall time constants of exponentials and of
//! the SOL model, t_Δ, the 63.2 % time and Table 1's constants are checks of
//! `brachium verify` (`src/verify/seed001.rs`), run by `tests/verify.rs`.

use brachium::analysis::StateSpaceOptions;

/// Table 2's τ_r method (seed 001 §3, eq 8), analytic: after a ramp ending at
/// 0.5 s the force recovers as F = 4 − 1.5 e^{−(t − 0.5)/0.03} (upwards, as
/// after shortening) or relaxes as F = 4 + 2 e^{−(t − 0.5)/0.045} (after
/// stretch); the state-space line gives τ_r back within 2 %, and k = τ_r/τ₀.
#[test]
fn redevelopment_time_constant_of_exponential_recoveries() {
    use brachium::analysis::redevelopment;
    let dt = 0.002;
    let t: Vec<f64> = (0..600).map(|i| i as f64 * dt).collect();
    for (amp, tau) in [(-1.5, 0.03), (2.0, 0.045)] {
        let f: Vec<f64> = t.iter().map(|&t| if t < 0.5 { 4.0 + amp } else { 4.0 + amp * (-(t - 0.5) / tau).exp() }).collect();
        let fit = redevelopment(&t, &f, 0.5, 1.1, &StateSpaceOptions::default()).unwrap();
        println!("τ_r {:.4} s (analytic {tau}), F∞ {:.3}, k against τ₀ 0.076: {:.3}", fit.tau, fit.f_inf, fit.tau / 0.076);
        assert!((fit.tau - tau).abs() < 0.02 * tau && (fit.f_inf - 4.0).abs() < 0.02, "{fit:?}");
    }
}
