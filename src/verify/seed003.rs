//! Seed 003: the thesis chapter 8 EMG-driven forward-dynamics elbow: its EMG
//! processing (§8.2.2), Buchanan et al. 2004's activation dynamics with the
//! chapter's presets (d 40 ms, γ₁ = γ₂ = 0.5 in magnitude, A = −0.1), the seven
//! MTCs with lever arms by the tendon-displacement method, and the Biodex
//! isokinetic speeds (§8.3).

use std::path::Path;

use super::{Check, Reference, Tolerance, need};
use crate::control::Constant;
use crate::emg::filter::Butterworth;
use crate::error::Result;
use crate::geometry::{LengthConvention, sweep};
use crate::model::{BuchananParams, Model};
use crate::muscle::activation::BuchananFilter;
use crate::protocol::{DynamometerSettings, Mode};
use crate::session;
use crate::sim::SimOptions;

const R: Reference = Reference::Seed003;

/// Amplitude ratio of a zero-lag filtered 1 kHz sinusoid at `f_hz`, over its middle half.
fn zero_lag_gain(filter: Butterworth, f_hz: f64) -> Result<f64> {
    let fs = 1000.0;
    let x: Vec<f64> = (0..20_000).map(|i| (std::f64::consts::TAU * f_hz * i as f64 / fs).sin()).collect();
    let y = filter.filtfilt(&x, fs, "seed 003 check")?;
    let mid = &y[5000..15_000];
    Ok(mid.iter().map(|v| v.abs()).fold(0.0, f64::max))
}

/// The seed 003 checks on the shipped arm26 model in `arm26`.
pub fn checks(arm26: &Path) -> Result<Vec<Check>> {
    let mut out = Vec::new();
    // §8.2.2: fourth-order Butterworth 6 Hz high-pass, rectify, 6 Hz low-pass, applied without lag
    // (forward and backward): each pass is −3 dB at the cut-off, the pair 0.5.
    let src = "seed 003 §8.2.2: 4th-order Butterworth, 6 Hz; zero-lag (two passes, each 1/√2 at the cut-off)";
    out.push(Check::new(R, "EMG high-pass gain at 6 Hz (1 kHz EMG)", src, 0.5, zero_lag_gain(Butterworth::Highpass { order: 4, cutoff_hz: 6.0 }, 6.0)?, "", Tolerance::Absolute(2e-3)));
    out.push(Check::new(R, "EMG low-pass gain at 6 Hz (1 kHz EMG)", src, 0.5, zero_lag_gain(Butterworth::Lowpass { order: 4, cutoff_hz: 6.0 }, 6.0)?, "", Tolerance::Absolute(2e-3)));
    // Eqs 8.9–8.11 with the chapter's presets, at the γ's 100 Hz rate.
    let p = BuchananParams::default();
    let f = BuchananFilter::new(&p, 0.01, "seed 003 check", "buchanan")?;
    let step: Vec<f64> = (0..200).map(|i| if i >= 10 { 1.0 } else { 0.0 }).collect();
    let a = f.run(&step);
    out.push(Check::new(
        R,
        "Buchanan activation after 1.9 s of unit excitation",
        "Buchanan 2004 / seed 003 eqs 8.9–8.10: α = 1 + β₁ + β₂ gives unity gain",
        1.0,
        a[199],
        "",
        Tolerance::Absolute(1e-9),
    ));
    let first = a.iter().position(|v| *v > 0.0).map(|i| i as f64 * 0.01 - 0.10).unwrap_or(f64::NAN);
    out.push(Check::new(R, "time from the excitation step to the first activation", "seed 003 §8.2.2: electromechanical delay preset d = 40 ms", 0.040, first, "s", Tolerance::Absolute(1e-9)));
    let shape = p.shape_factor;
    out.push(Check::new(
        R,
        "muscle activation at neural activation u = 0.5 (A = −0.1)",
        "seed 003 eq 8.11: a = (e^{Au} − 1)/(e^A − 1)",
        ((0.5 * shape).exp() - 1.0) / (shape.exp() - 1.0),
        f.muscle(0.5),
        "",
        Tolerance::Absolute(1e-12),
    ));
    // §8.2: seven MTCs; the brachioradialis (MoBL-ARMS, Saul 2015) has a flexor lever arm
    // by the tendon-displacement method (eq 7.1) in the range Murray et al. 2000 report.
    let m = Model::load(arm26)?;
    out.push(Check::new(R, "MTCs actuating the elbow (3 triceps, 2 biceps, BRA, BRD)", "seed 003 §8.2: seven MTCs", 7.0, m.mtcs.len() as f64, "", Tolerance::Absolute(0.0)));
    let elbow = need(m.coordinate_index("r_elbow_flex"), "coordinate r_elbow_flex")?;
    let brd = need(m.mtc_index("BRD"), "MTC BRD")?;
    let rows = sweep(&m, &m.default_pose(), elbow, &[90f64.to_radians()], LengthConvention::Consistent);
    out.push(
        Check::new(
            R,
            "brachioradialis lever arm at 90° elbow flexion (r = −∂L/∂q)",
            "seed 003 eq 7.1 (tendon displacement); Murray et al. 2000: 50–80 mm at 90°",
            0.065,
            rows[0][brd].1,
            "m",
            Tolerance::Absolute(0.015),
        )
        .with_note("BRD path from MoBL-ARMS (Saul et al. 2015)"),
    );
    // §8.3: isokinetic flexion at 60, 120 and 180 °/s, 100 % effort: the simulated Biodex holds the set speed.
    for v in [60.0f64, 120.0, 180.0] {
        let (from, to) = (10.0, 130.0);
        let opts = SimOptions { initial_speed: v.to_radians(), ..Default::default() };
        let mut ctl = Constant { values: session::levels(&m, "flexors=1", 0.0)?, as_activation: false };
        let mode = Mode::Isokinetic { from_deg: from, to_deg: to, velocity_dps: v, ramp_s: 0.0, preactivate_s: 0.0, free_when_slower: false };
        let res = session::trial(&m, "isokinetic", mode, DynamometerSettings::default(), (to - from) / v, &opts, &mut ctl)?;
        // The load range: the middle 80 % of the excursion.
        let speeds: Vec<f64> = res.elbow.iter().zip(&res.elbow_velocity).filter(|(q, _)| (22f64.to_radians()..118f64.to_radians()).contains(*q)).map(|(_, w)| w.to_degrees()).collect();
        let mean = if speeds.is_empty() { f64::NAN } else { speeds.iter().sum::<f64>() / speeds.len() as f64 };
        out.push(Check::new(
            R,
            format!("isokinetic flexion at {v} °/s, 100 % effort: mean speed in the load range (22–118°)"),
            "seed 003 §8.3 Biodex protocol (60/120/180 °/s)",
            v,
            mean,
            "°/s",
            Tolerance::Relative(0.01),
        ));
    }
    Ok(out)
}
