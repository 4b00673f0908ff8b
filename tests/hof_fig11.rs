//! Hof & van den Berg (1981, seed 002): the accuracy measures. Fig 11's
//! impulse responses (twitch lag, summation, fusion) with the paper's
//! settings are checks of `brachium verify` (`src/verify/seed002.rs`), run by
//! `tests/verify.rs`.

/// Audit defect D5. Hof & van den Berg 1981 (seed 002), "Evaluation of the
/// processing method" (c): the peak error is "the highest value of (M − M_m)",
/// the largest instantaneous difference, not the difference of the peaks.
/// Analytic case: M_m = 10 sin(2πt), M = 10 sin(2π(t − 0.05)) over whole
/// periods have equal peaks, and max |M − M_m| = 20 sin(π·0.05) = 3.129 N m.
#[test]
fn hof_peak_error_is_the_largest_instantaneous_difference() {
    let n = 20_001;
    let time: Vec<f64> = (0..n).map(|i| i as f64 * 1e-4).collect();
    let tau = std::f64::consts::TAU;
    let measured: Vec<f64> = time.iter().map(|t| 10.0 * (tau * t).sin()).collect();
    let sim: Vec<f64> = time.iter().map(|t| 10.0 * (tau * (t - 0.05)).sin()).collect();
    let velocity = vec![1.0; n];
    let acc = brachium::analysis::hof_accuracy(&time, &sim, &measured, &velocity);
    let expected = 20.0 * (std::f64::consts::PI * 0.05).sin();
    println!("peak error {:.4} N m (analytic {expected:.4})", acc.peak_error);
    assert!((acc.peak_error - expected).abs() < 1e-4);
}
