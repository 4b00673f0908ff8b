//! Seed 001 (Kosterina et al. 2012): the paper's state-space method
//! (2nd-order 60 Hz Butterworth, midpoint differences, straight-line fits)
//! recovers the time constant of first-order force histories (analytic), and
//! a simulated mouse-soleus isometric tetanus — the Günther/Haeufle MTC with
//! the paper's Table 1 parameters, activation generated with τ₀ 0.076 s rise
//! and τ₁ 0.100 s fall (Table 2, SOL) — gives back τ₁ within 10 %. Its rise
//! comes out ≈ 38 % slower than τ₀: with Table 1's compliant SEE (13.8 %
//! strain at F₀) the CE shortening adds its own lag to the activation's, so
//! the force τ₀ is not the activation τ₀ in this model (printed, not asserted).
//!
//! Table 1 leaves l_m and F₀ to the individual muscle (their values are in
//! Kosterina et al. 2009, not in the seeds); the time constants do not depend
//! on them, so this check uses F₀ = 1 N and l_m = 10 mm as test inputs
//! (l_CE,opt = 0.6 l_m, l_SE,0 = 0.4 l_m as Table 1 prescribes).

use brachium::analysis::{StateSpaceOptions, state_space, time_constant_632};
use brachium::model::{Haeufle2014Params, HillParameters};
use brachium::muscle::ActivationDynamics;
use brachium::muscle::contraction::haeufle2014::Haeufle2014;
use brachium::protocol::ergometer::{ERGOMETER_FORMAT, ErgometerProtocol, LengthProgram, Stimulus, StimulusMeaning};
use brachium::sim::ergometer::run;

const TAU0: f64 = 0.076;
const TAU1: f64 = 0.100;

#[test]
fn state_space_recovers_the_activation_time_constants() {
    let lm = 0.010;
    let hill = HillParameters { max_isometric_force: 1.0, optimal_fiber_length: 0.6 * lm, tendon_slack_length: 0.4 * lm, pennation_angle_at_optimal: 0.0, max_contraction_velocity: 10.0 };
    let m = Haeufle2014::new(hill, Haeufle2014Params::kosterina2012_soleus(), 0.005);
    // Activation: first order with τ₀ while stimulated (0.1–0.7 s) and τ₁ after, sampled at 0.5 ms.
    let (on, off) = (0.1, 0.7);
    let dt = 5e-4;
    let times: Vec<f64> = (0..=2400).map(|i| i as f64 * dt).collect();
    let q_off = 1.0 - (-(off - on) / TAU0).exp();
    let level: Vec<f64> = times
        .iter()
        .map(|&t| {
            if t < on {
                0.0
            } else if t < off {
                1.0 - (-(t - on) / TAU0).exp()
            } else {
                q_off * (-(t - off) / TAU1).exp()
            }
        })
        .collect();
    let protocol = ErgometerProtocol {
        format: ERGOMETER_FORMAT.into(),
        name: "SOL isometric tetanus".into(),
        duration_s: 1.2,
        dt_s: 1e-4,
        record_every: 20, // 500 Hz, the paper's sampling rate
        stimulus_is: StimulusMeaning::Activation,
        length: LengthProgram::Isometric { length_m: lm },
        stimulus: Stimulus::Table { time_s: times, level },
    };
    protocol.check("test").unwrap();
    let res = run(&m, &ActivationDynamics::Direct, &protocol).unwrap();
    let f = res.force();
    let ss = state_space(&res.time, &f, on, off, &StateSpaceOptions::default()).unwrap();
    let e0 = (ss.rise.tau - TAU0).abs() / TAU0;
    let e1 = (ss.fall.tau - TAU1).abs() / TAU1;
    println!(
        "state space: τ₀ {:.4} s (generated {TAU0}, {:.1} %, R² {:.4}), τ₁ {:.4} s (generated {TAU1}, {:.1} %, R² {:.4}); t_Δ {:.3} s, t_∇ {:.3} s; peak {:.3} N",
        ss.rise.tau,
        100.0 * e0,
        ss.rise.r2,
        ss.fall.tau,
        100.0 * e1,
        ss.fall.r2,
        ss.t_delta,
        ss.t_nabla,
        f.iter().cloned().fold(0.0, f64::max)
    );
    assert!(ss.rise.tau > TAU0, "the SEE can only slow the rise: τ₀ {} vs {TAU0}", ss.rise.tau);
    assert!(e1 < 0.10, "τ₁ {} vs {TAU1}", ss.fall.tau);
    assert!(ss.rise.r2 > 0.95 && ss.fall.r2 > 0.95);
}

#[test]
fn time_constant_of_an_exponential_is_tau() {
    // Analytic: F = 1 − e^{−t/τ} reaches 63.2 % at t = τ.
    let t: Vec<f64> = (0..=20000).map(|i| i as f64 * 1e-4).collect();
    let f: Vec<f64> = t.iter().map(|t| 1.0 - (-t / 0.21f64).exp()).collect();
    let tau = time_constant_632(&t, &f, 0.0).unwrap();
    assert!((tau - 0.21).abs() < 1e-4 * 0.21 + 1e-3 * 0.21, "{tau}");
}

#[test]
fn state_space_of_an_exponential_is_exact() {
    // Analytic: a first-order rise and decay has a straight state-space line of slope −1/τ.
    let dt = 0.002;
    let t: Vec<f64> = (0..600).map(|i| i as f64 * dt).collect();
    let f: Vec<f64> = t
        .iter()
        .map(|&t| {
            if t < 0.1 {
                0.0
            } else if t < 0.7 {
                5.0 * (1.0 - (-(t - 0.1) / 0.05f64).exp())
            } else {
                5.0 * (1.0 - (-0.6 / 0.05f64).exp()) * (-(t - 0.7) / 0.08f64).exp()
            }
        })
        .collect();
    let ss = state_space(&t, &f, 0.1, 0.7, &StateSpaceOptions::default()).unwrap();
    println!("exponential: τ₀ {:.4}, τ₁ {:.4}", ss.rise.tau, ss.fall.tau);
    assert!((ss.rise.tau - 0.05).abs() < 0.02 * 0.05 && (ss.fall.tau - 0.08).abs() < 0.02 * 0.08);
}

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
