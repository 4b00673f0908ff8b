//! Hof & van den Berg (1981) Fig 11: the processor's isometric response to
//! impulses with the Fig 11 settings (τ₁ 25 ms smoothing, τ₂ 30 ms plateau,
//! τ₃ 60 ms decay, b 2.25 rad/s, n 0.75, c 0.2, β 10 rad⁻¹, K 1000 N m/rad,
//! f(φ_c) = 1). The figure's behaviour: the torque lags and stays below the
//! active state of one impulse (a twitch); a second impulse 100 ms later sums
//! with the first; impulses 50 ms apart fuse into a torque well above a single
//! twitch ("the well known twitch fusion effects").

use brachium::emg::filter::hof_average;
use brachium::model::{HillParameters, Hof1981Params, HofActiveStateParams};
use brachium::muscle::activation::ActivationDynamics;
use brachium::muscle::contraction::hof1981::Hof1981;
use brachium::muscle::effects::Effects;
use brachium::muscle::unit::UnitRef;
use brachium::protocol::ergometer::{ERGOMETER_FORMAT, ErgometerProtocol, LengthProgram, Stimulus, StimulusMeaning};
use brachium::sim::ergometer::run_unit;

/// Active state and torque for 10 ms impulses at `starts` (s), smoothed by Hof's 25 ms filter.
fn run(starts: &[f64]) -> (Vec<f64>, Vec<f64>, Vec<f64>) {
    let fs = 10_000.0;
    let n = 8000;
    let raw: Vec<f64> = (0..n).map(|i| i as f64 / fs).map(|t| if starts.iter().any(|s| t >= *s && t < s + 0.010) { 1.0 } else { 0.0 }).collect();
    let smooth = hof_average(&raw, fs, 0.025);
    let time: Vec<f64> = (0..n).map(|i| i as f64 / fs).collect();
    // 100 N m active state for a unit input; the joint held at φ = 0, far below φ₂ (f = 1).
    let p = Hof1981Params::fig11(100.0);
    let hill = HillParameters { max_isometric_force: 100.0, optimal_fiber_length: 1.0, tendon_slack_length: 1.0, pennation_angle_at_optimal: 0.0, max_contraction_velocity: 1.0 };
    let model = Hof1981::new(hill, p);
    let act = ActivationDynamics::Hof(HofActiveStateParams::default());
    let fx = Effects::default();
    let protocol = ErgometerProtocol {
        format: ERGOMETER_FORMAT.into(),
        name: "Hof Fig 11".into(),
        duration_s: 0.79,
        dt_s: 1e-4,
        record_every: 1,
        stimulus_is: StimulusMeaning::Excitation,
        length: LengthProgram::Isometric { length_m: 0.0 },
        stimulus: Stimulus::Table { time_s: time.clone(), level: smooth },
    };
    let r = run_unit(UnitRef { contraction: &model, activation: &act, effects: &fx }, &protocol).unwrap();
    (r.time.clone(), r.activation.iter().map(|a| 100.0 * a).collect(), r.force())
}

fn peaks(t: &[f64], x: &[f64]) -> Vec<(f64, f64)> {
    (1..x.len() - 1).filter(|&i| x[i] > x[i - 1] && x[i] >= x[i + 1] && x[i] > 1.0).map(|i| (t[i], x[i])).collect()
}

#[test]
fn twitches_and_fusion_as_in_fig11() {
    let (t, a, m) = run(&[0.05]);
    let (ta, pa) = peaks(&t, &a)[0];
    let (tm, pm) = peaks(&t, &m)[0];
    println!("one impulse: active state peak {pa:.1} N m at {:.0} ms, torque peak {pm:.1} N m at {:.0} ms", ta * 1e3, tm * 1e3);
    assert!(tm > ta && pm < pa, "the torque lags and stays below the active state");
    let (t2, _, m2) = run(&[0.05, 0.15]);
    let p2 = peaks(&t2, &m2);
    println!("two impulses 100 ms apart: torque peaks {:?}", p2.iter().map(|p| (p.0 * 1e3, p.1)).collect::<Vec<_>>());
    let top2 = m2.iter().cloned().fold(0.0, f64::max);
    assert!(top2 > 1.3 * pm, "summation of two twitches: {top2} vs {pm}");
    let train: Vec<f64> = (0..8).map(|k| 0.05 + 0.05 * k as f64).collect();
    let (t3, _, m3) = run(&train);
    let top = m3.iter().cloned().fold(0.0, f64::max);
    let i_end = t3.iter().position(|x| *x >= 0.40).unwrap();
    let trough = m3[(0.2 / 1e-4) as usize..i_end].iter().cloned().fold(f64::MAX, f64::min);
    println!("impulses 50 ms apart: torque up to {top:.1} N m, never below {trough:.1} N m between 0.2 and 0.4 s (single twitch {pm:.1})");
    assert!(top > 1.5 * pm && trough > pm, "summation and fusion");
}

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
