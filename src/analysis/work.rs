//! Muscle work split into positive and negative parts and the accuracy
//! measures of Hof & van den Berg (1981, seed 002): the processor integrates
//! W = ∫ M φ̇ dt (eq 11) resetting at each zero crossing of φ̇, which separates
//! positive (shortening) and negative (lengthening) work; the model's
//! accuracy is judged by the errors in work, in integrated torque and in peak
//! torque against the measured torque.

/// Positive and negative work (J) of a power history.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct WorkSplit {
    /// Work done while the power is positive (J, ≥ 0).
    pub positive: f64,
    /// Work done while the power is negative (J, ≤ 0).
    pub negative: f64,
}

/// Split ∫ M φ̇ dt into positive and negative parts (trapezoidal rule, with
/// the exact zero crossing of the power inside a step).
pub fn work_split(time: &[f64], torque: &[f64], velocity: &[f64]) -> WorkSplit {
    let mut w = WorkSplit::default();
    for i in 1..time.len().min(torque.len()).min(velocity.len()) {
        let (p0, p1) = (torque[i - 1] * velocity[i - 1], torque[i] * velocity[i]);
        let h = time[i] - time[i - 1];
        if p0 * p1 >= 0.0 {
            let a = 0.5 * (p0 + p1) * h;
            if p0 + p1 >= 0.0 { w.positive += a } else { w.negative += a }
        } else {
            let s = p0 / (p0 - p1);
            let (a0, a1) = (0.5 * p0 * s * h, 0.5 * p1 * (1.0 - s) * h);
            for a in [a0, a1] {
                if a >= 0.0 { w.positive += a } else { w.negative += a }
            }
        }
    }
    w
}

/// Hof's accuracy measures of a simulated torque against a measured one.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct HofAccuracy {
    /// Relative error of positive work, (W⁺_sim − W⁺_meas)/W⁺_meas.
    pub positive_work_error: f64,
    /// Relative error of negative work.
    pub negative_work_error: f64,
    /// Relative error of the integrated torque ∫M dt.
    pub integrated_torque_error: f64,
    /// Peak error (N m): the largest instantaneous difference max_t |M − M_m|
    /// (Hof & van den Berg 1981 I, "Evaluation of the processing method" (c):
    /// "the highest value of (M − M_m) over a series of contractions").
    pub peak_error: f64,
}

fn trapz(t: &[f64], y: &[f64]) -> f64 {
    (1..t.len()).map(|i| 0.5 * (y[i] + y[i - 1]) * (t[i] - t[i - 1])).sum()
}

fn rel(a: f64, b: f64) -> f64 {
    if b.abs() > 0.0 {
        (a - b) / b.abs()
    } else if a == 0.0 {
        0.0
    } else {
        f64::INFINITY
    }
}

/// Hof's measures for torque `sim` against `measured`, both at `time`, with joint velocity `velocity`.
pub fn hof_accuracy(time: &[f64], sim: &[f64], measured: &[f64], velocity: &[f64]) -> HofAccuracy {
    let ws = work_split(time, sim, velocity);
    let wm = work_split(time, measured, velocity);
    HofAccuracy {
        positive_work_error: rel(ws.positive, wm.positive),
        negative_work_error: rel(ws.negative, wm.negative),
        integrated_torque_error: rel(trapz(time, sim), trapz(time, measured)),
        peak_error: sim.iter().zip(measured).fold(0.0f64, |m, (a, b)| m.max((a - b).abs())),
    }
}
