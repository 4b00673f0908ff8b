//! Protocol phases of a dynamometer trial, read off its recorded excitation
//! and motion, and the residual's RMS in each: where a missing effect shows
//! (onsets for delay and activation dynamics, holds after a ramp for history,
//! rest for offsets; DISCOVERY.md §4).

use serde::Serialize;

use crate::fitting::calibration::ReplayTrial;

/// Excitation above which a muscle counts as active.
const ACTIVE: f64 = 0.1;
/// How long after the activity starts an onset lasts (s).
const ONSET_S: f64 = 0.3;
/// Speed above which the lever counts as moving (rad/s, 5 °/s).
const MOVING: f64 = 5.0 * std::f64::consts::PI / 180.0;
/// How long a hold counts as "after the ramp" (s).
const AFTER_RAMP_S: f64 = 2.0;

/// The phases, in report order.
pub const PHASES: &[&str] = &["rest", "onset", "movement", "hold", "after movement"];

/// Phase index of every sample of `t`.
pub fn classify(t: &ReplayTrial) -> Vec<usize> {
    let n = t.len();
    let mut out = Vec::with_capacity(n);
    let mut active_since: Option<f64> = None;
    let mut moved_until: Option<f64> = None;
    for i in 0..n {
        let time = t.time[i];
        let level = t.excitation.iter().map(|u| u[i]).fold(0.0, f64::max);
        let moving = t.velocity[i].abs() > MOVING;
        if level < ACTIVE {
            active_since = None;
            moved_until = None;
            out.push(0);
            continue;
        }
        let since = *active_since.get_or_insert(time);
        if moving {
            moved_until = Some(time);
            out.push(2);
        } else if time - since < ONSET_S {
            out.push(1);
        } else if moved_until.is_some_and(|m| time - m < AFTER_RAMP_S) {
            out.push(4);
        } else {
            out.push(3);
        }
    }
    out
}

/// Residual RMS of one phase before and after.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct PhaseRow {
    /// Phase.
    pub phase: String,
    /// Samples in it, over all trials.
    pub samples: usize,
    /// Residual RMS of the baseline (N m).
    pub rmse_before: f64,
    /// Residual RMS with the named effects (N m).
    pub rmse_after: f64,
}

/// Residual RMS per phase over `trials`, simulated `before` and `after`.
pub fn by_phase(trials: &[ReplayTrial], before: &[Vec<f64>], after: &[Vec<f64>]) -> Vec<PhaseRow> {
    let mut acc = vec![(0usize, 0.0f64, 0.0f64); PHASES.len()];
    for (k, t) in trials.iter().enumerate() {
        for (i, ph) in classify(t).into_iter().enumerate() {
            if t.weight[i] == 0.0 {
                continue;
            }
            let a = &mut acc[ph];
            a.0 += 1;
            a.1 += (before[k][i] - t.measured[i]).powi(2);
            a.2 += (after[k][i] - t.measured[i]).powi(2);
        }
    }
    PHASES
        .iter()
        .zip(acc)
        .map(|(p, (n, b, a))| PhaseRow {
            phase: p.to_string(),
            samples: n,
            rmse_before: if n > 0 { (b / n as f64).sqrt() } else { f64::NAN },
            rmse_after: if n > 0 { (a / n as f64).sqrt() } else { f64::NAN },
        })
        .collect()
}
