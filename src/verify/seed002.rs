//! Seed 002: Hof & van den Berg 1981 (J Biomech 14:747), the EMG-to-force
//! processor: averaging filter, torque–angle (eq 3), Hill torque–velocity with
//! the eccentric cap (eqs 5–6), its isometric impulse responses (Fig 11) and
//! the accuracy measures ("Evaluation of the processing method").

use super::{Check, Reference, Tolerance};
use crate::analysis::{hof_accuracy, work_split};
use crate::emg::filter::hof_average;
use crate::error::Result;
use crate::model::{HillParameters, Hof1981Params, HofActiveStateParams};
use crate::muscle::activation::ActivationDynamics;
use crate::muscle::contraction::hof1981::Hof1981;
use crate::muscle::effects::Effects;
use crate::muscle::unit::UnitRef;
use crate::protocol::ergometer::{ERGOMETER_FORMAT, ErgometerProtocol, LengthProgram, Stimulus, StimulusMeaning};
use crate::sim::ergometer::run_unit;

const R: Reference = Reference::Seed002;

fn fig11_model() -> (Hof1981, Hof1981Params) {
    let p = Hof1981Params::fig11(100.0);
    let hill = HillParameters { max_isometric_force: 100.0, optimal_fiber_length: 1.0, tendon_slack_length: 1.0, pennation_angle_at_optimal: 0.0, max_contraction_velocity: 1.0 };
    (Hof1981::new(hill, p), p)
}

/// Time and value of the first local maximum above 1 N m.
fn first_peak(t: &[f64], x: &[f64]) -> Option<(f64, f64)> {
    (1..x.len().saturating_sub(1)).find(|&i| x[i] > x[i - 1] && x[i] >= x[i + 1] && x[i] > 1.0).map(|i| (t[i], x[i]))
}

/// Active state (N m) and isometric torque (N m) for 10 ms impulses starting at `starts` (s), Fig 11's settings.
fn impulses(starts: &[f64]) -> Result<(Vec<f64>, Vec<f64>, Vec<f64>)> {
    let fs = 10_000.0;
    let n = 8000;
    let raw: Vec<f64> = (0..n).map(|i| i as f64 / fs).map(|t| if starts.iter().any(|s| t >= *s && t < s + 0.010) { 1.0 } else { 0.0 }).collect();
    let time: Vec<f64> = (0..n).map(|i| i as f64 / fs).collect();
    let (model, _) = fig11_model();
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
        stimulus: Stimulus::Table { time_s: time, level: hof_average(&raw, fs, 0.025) },
    };
    let r = run_unit(UnitRef { contraction: &model, activation: &act, effects: &fx }, &protocol)?;
    Ok((r.time.clone(), r.activation.iter().map(|a| 100.0 * a).collect(), r.force()))
}

/// Eqs 3, 5, 6 and the averaging filter.
fn relations(out: &mut Vec<Check>) -> Result<()> {
    let (m, p) = fig11_model();
    let eq3 = "Hof & van den Berg 1981 eq 3 with Fig 7's φ₁ = 159°, φ₁ − φ₂ = 31°";
    out.push(Check::new(R, "torque–angle factor f at φ_c = 120° (below φ₂)", eq3, 1.0, m.torque_angle(120f64.to_radians()), "", Tolerance::Absolute(1e-12)));
    out.push(Check::new(R, "torque–angle factor f at φ_c = 143.5° (midway)", eq3, 0.5, m.torque_angle(143.5f64.to_radians()), "", Tolerance::Absolute(1e-12)));
    out.push(Check::new(R, "torque–angle factor f at φ_c = 160° (beyond φ₁)", eq3, 0.0, m.torque_angle(160f64.to_radians()), "", Tolerance::Absolute(1e-12)));
    let (m0, f) = (100.0, 0.8);
    out.push(Check::new(R, "CC torque at zero speed / (M₀ f)", "Hof & van den Berg 1981 eq 5", 1.0, m.cc_torque(m0, f, 0.0) / (m0 * f), "", Tolerance::Absolute(1e-12)));
    out.push(Check::new(
        R,
        "CC torque at φ̇ = (b/n) f (b 2.25 rad/s, n 0.75)",
        "Hof & van den Berg 1981 eq 5: zero torque at φ̇₀ = b/n · f",
        0.0,
        m.cc_torque(m0, f, p.b / p.n * f),
        "N m",
        Tolerance::Absolute(1e-9),
    ));
    out.push(Check::new(
        R,
        "CC torque in fast lengthening / (M₀ f)",
        "Hof & van den Berg 1981 eq 6: capped at (1 + c) with c = 0.2",
        1.2,
        m.cc_torque(m0, f, -50.0) / (m0 * f),
        "",
        Tolerance::Absolute(1e-9),
    ));
    // The averaging filter: third order, time constant 25 ms = its mean delay (impulse-response centroid).
    let fs = 10_000.0;
    // The filter starts at rest at its first sample, so the impulse comes one sample later.
    let mut impulse = vec![0.0; 4000];
    impulse[1] = 1.0;
    let h = hof_average(&impulse, fs, 0.025);
    let centroid = h.iter().enumerate().map(|(i, v)| (i as f64 - 1.0) / fs * v).sum::<f64>() / h.iter().sum::<f64>();
    out.push(Check::new(
        R,
        "averaging filter's mean delay (impulse-response centroid, 10 kHz)",
        "Hof & van den Berg 1981: third-order averaging filter, τ₁ = 25 ms",
        0.025,
        centroid,
        "s",
        Tolerance::Relative(0.01),
    ));
    Ok(())
}

/// Fig 11: one impulse, two 100 ms apart, a series 50 ms apart.
fn fig11(out: &mut Vec<Check>) -> Result<()> {
    // Fig 11: one impulse, two 100 ms apart, a series 50 ms apart.
    let (t, a, torque) = impulses(&[0.05])?;
    let none = || crate::Error::Numerical { context: "seed 002 Fig 11".into(), message: "no peak in the response".into() };
    let (ta, _) = first_peak(&t, &a).ok_or_else(none)?;
    let (tm, pm) = first_peak(&t, &torque).ok_or_else(none)?;
    let fig = "Fig 11 settings (τ₁ 25, τ₂ 30, τ₃ 60 ms, b 2.25 rad/s, K 1000 N m/rad, β 10 rad⁻¹), 10 ms impulses";
    out.push(
        Check::new(R, "one impulse: delay of the torque peak after the active-state peak", "Hof & van den Berg 1981 Fig 11a: the torque lags the active state", 0.0, tm - ta, "s", Tolerance::AtLeast)
            .with_note(fig),
    );
    let (_, _, two) = impulses(&[0.05, 0.15])?;
    out.push(
        Check::new(
            R,
            "two impulses 100 ms apart: peak torque / one impulse's",
            "Hof & van den Berg 1981 Fig 11b: the twitches sum",
            1.0,
            two.iter().cloned().fold(0.0, f64::max) / pm,
            "",
            Tolerance::AtLeast,
        )
        .with_note(fig),
    );
    let train: Vec<f64> = (0..8).map(|k| 0.05 + 0.05 * k as f64).collect();
    let (t3, _, series) = impulses(&train)?;
    let trough = t3.iter().zip(&series).filter(|(t, _)| **t >= 0.2 && **t < 0.4).map(|(_, m)| *m).fold(f64::MAX, f64::min);
    out.push(
        Check::new(R, "impulses 50 ms apart: lowest torque 0.2–0.4 s / one impulse's peak", "Hof & van den Berg 1981 Fig 11d: twitch fusion", 1.0, trough / pm, "", Tolerance::AtLeast).with_note(fig),
    );
    Ok(())
}

/// The accuracy measures and the work split, on analytic histories.
fn accuracy(out: &mut Vec<Check>) -> Result<()> {
    // Accuracy measures, analytic: M_m = 10 sin 2πt, M = 10 sin 2π(t − 0.05), φ̇ = 1 over two periods.
    let n = 20_001;
    let time: Vec<f64> = (0..n).map(|i| i as f64 * 1e-4).collect();
    let tau = std::f64::consts::TAU;
    let measured: Vec<f64> = time.iter().map(|t| 10.0 * (tau * t).sin()).collect();
    let sim: Vec<f64> = time.iter().map(|t| 10.0 * (tau * (t - 0.05)).sin()).collect();
    let acc = hof_accuracy(&time, &sim, &measured, &vec![1.0; n]);
    out.push(Check::new(
        R,
        "peak error of a 50 ms lagged sinusoid (amplitude 10 N m, 1 Hz)",
        "Hof & van den Berg 1981 §Evaluation (c): max (M − M_m); analytic 20 sin(0.05π)",
        20.0 * (std::f64::consts::PI * 0.05).sin(),
        acc.peak_error,
        "N m",
        Tolerance::Absolute(1e-4),
    ));
    // Work split, analytic: M = sin 2πt, φ̇ = cos 2πt over one period: W⁺ = 1/(2π), W⁻ = −1/(2π).
    let time: Vec<f64> = (0..=10_000).map(|i| i as f64 * 1e-4).collect();
    let torque: Vec<f64> = time.iter().map(|t| (tau * t).sin()).collect();
    let speed: Vec<f64> = time.iter().map(|t| (tau * t).cos()).collect();
    let w = work_split(&time, &torque, &speed);
    out.push(Check::new(
        R,
        "positive work of M = sin 2πt, φ̇ = cos 2πt over one period",
        "Hof & van den Berg 1981 eq 11 (W split at φ̇ M sign changes); analytic 1/(2π)",
        1.0 / tau,
        w.positive,
        "J",
        Tolerance::Relative(1e-6),
    ));
    out.push(Check::new(R, "negative work of the same", "Hof & van den Berg 1981 eq 11; analytic −1/(2π)", -1.0 / tau, w.negative, "J", Tolerance::Relative(1e-6)));
    Ok(())
}

/// The seed 002 checks.
pub fn checks() -> Result<Vec<Check>> {
    let mut out = Vec::new();
    relations(&mut out)?;
    fig11(&mut out)?;
    accuracy(&mut out)?;
    Ok(out)
}
