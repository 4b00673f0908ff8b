//! State-space (F vs Ḟ) analysis of an isometric contraction (Kosterina et al.
//! 2012, seed 001 §2.2–2.3): the force is low-pass filtered (second-order
//! Butterworth, 60 Hz), differentiated at the midpoints of the samples
//! (eqs 3–5: t_{i+½} = (t_i + t_{i+1})/2, F_{i+½} = (F_i + F_{i+1})/2,
//! Ḟ_{i+½} = (F_{i+1} − F_i)/Δt), and each isometric phase that follows an
//! extremum of Ḟ is fitted by a straight line Ḟ = (F∞ − F)/τ (eq 2). The
//! times t_Δ and t_∇ run from stimulation on/off to the maximum/minimum of Ḟ.
//!
//! The paper filtered in Matlab without saying whether forward only or
//! forward–backward; brachium filters forward–backward (zero lag), so that
//! the time stamps are not shifted by the filter.

use crate::emg::filter::Butterworth;
use crate::error::{Error, Result};

/// Options of the state-space analysis.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct StateSpaceOptions {
    /// Butterworth low-pass cut-off (Hz); seed 001: 60 Hz.
    pub cutoff_hz: f64,
    /// Filter order; seed 001: 2.
    pub order: usize,
    /// Fraction of the distance to the asymptote up to which the rise is fitted
    /// (the line is fitted from the Ḟ maximum until F has covered this fraction
    /// of its remaining rise, where noise starts to dominate Ḟ).
    pub fit_until: f64,
}

impl Default for StateSpaceOptions {
    fn default() -> Self {
        Self { cutoff_hz: 60.0, order: 2, fit_until: 0.95 }
    }
}

/// A straight line Ḟ = slope · F + intercept fitted to a state-space segment.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct LineFit {
    /// Time constant τ = −1/slope (s).
    pub tau: f64,
    /// Asymptotic force F∞ = −intercept/slope (N).
    pub f_inf: f64,
    /// Coefficient of determination of the line.
    pub r2: f64,
    /// First and last time of the fitted segment (s).
    pub span: (f64, f64),
}

/// Result of the state-space analysis of one isometric contraction.
#[derive(Debug, Clone, PartialEq)]
pub struct StateSpace {
    /// Midpoint times (s).
    pub time: Vec<f64>,
    /// Midpoint forces (N).
    pub force: Vec<f64>,
    /// Force rate at the midpoints (N/s).
    pub rate: Vec<f64>,
    /// Time from stimulation onset to the maximum of Ḟ, t_Δ (s).
    pub t_delta: f64,
    /// Time from stimulation end to the minimum of Ḟ, t_∇ (s).
    pub t_nabla: f64,
    /// Line of the force rise (τ₀).
    pub rise: LineFit,
    /// Line of the force decay after the stimulation (τ₁).
    pub fall: LineFit,
}

fn fit_line(t: &[f64], f: &[f64], d: &[f64]) -> Option<LineFit> {
    let n = f.len() as f64;
    if f.len() < 3 {
        return None;
    }
    let (mf, md) = (f.iter().sum::<f64>() / n, d.iter().sum::<f64>() / n);
    let sff: f64 = f.iter().map(|x| (x - mf).powi(2)).sum();
    let sfd: f64 = f.iter().zip(d).map(|(x, y)| (x - mf) * (y - md)).sum();
    let sdd: f64 = d.iter().map(|y| (y - md).powi(2)).sum();
    if sff <= 0.0 {
        return None;
    }
    let slope = sfd / sff;
    let intercept = md - slope * mf;
    let r2 = if sdd > 0.0 { sfd * sfd / (sff * sdd) } else { 1.0 };
    Some(LineFit { tau: -1.0 / slope, f_inf: -intercept / slope, r2, span: (t[0], t[t.len() - 1]) })
}

/// State-space analysis of force `force` sampled at `time` (uniform), with
/// the stimulation on over [`stim_on`, `stim_off`).
pub fn state_space(time: &[f64], force: &[f64], stim_on: f64, stim_off: f64, opts: &StateSpaceOptions) -> Result<StateSpace> {
    let what = "state-space analysis";
    if time.len() != force.len() || time.len() < 20 {
        return Err(Error::invalid(what, "samples", format!("{} times and {} forces", time.len(), force.len()), "give at least 20 samples of a uniformly sampled force"));
    }
    let dt = time[1] - time[0];
    if !(dt > 0.0) || time.windows(2).any(|w| ((w[1] - w[0]) - dt).abs() > 1e-6 * dt) {
        return Err(Error::invalid(what, "time", "samples are not uniformly spaced", "resample the force to a constant rate first"));
    }
    if !(stim_off > stim_on) {
        return Err(Error::invalid(what, "stimulation", format!("off {stim_off} s is not after on {stim_on} s"), "give the stimulation window"));
    }
    let filtered = Butterworth::Lowpass { order: opts.order, cutoff_hz: opts.cutoff_hz }.filtfilt(force, 1.0 / dt, what)?;
    let m = filtered.len() - 1;
    let tm: Vec<f64> = (0..m).map(|i| 0.5 * (time[i] + time[i + 1])).collect();
    let fm: Vec<f64> = (0..m).map(|i| 0.5 * (filtered[i] + filtered[i + 1])).collect();
    let dm: Vec<f64> = (0..m).map(|i| (filtered[i + 1] - filtered[i]) / dt).collect();
    let tref = &tm;
    let idx = |t0: f64, t1: f64| (0..m).filter(move |&i| tref[i] >= t0 && tref[i] < t1);
    let i_max = idx(stim_on, stim_off).max_by(|&a, &b| dm[a].total_cmp(&dm[b])).ok_or_else(|| Error::invalid(what, "stimulation", "no samples while stimulated", "check the stimulation window"))?;
    let i_min = idx(stim_off, f64::INFINITY)
        .min_by(|&a, &b| dm[a].total_cmp(&dm[b]))
        .ok_or_else(|| Error::invalid(what, "stimulation", "no samples after the stimulation", "record beyond the end of the stimulation"))?;
    // Rise: from the Ḟ maximum until F covers `fit_until` of its remaining rise (before stim_off).
    let seg = |from: usize, to_time: f64, rising: bool| -> Option<LineFit> {
        let last = (from..m).take_while(|&i| tm[i] < to_time).last()?;
        let f_end = fm[last];
        let f_start = fm[from];
        let target = f_start + opts.fit_until * (f_end - f_start);
        let end = (from..=last).find(|&i| if rising { fm[i] >= target } else { fm[i] <= target }).unwrap_or(last);
        fit_line(&tm[from..=end], &fm[from..=end], &dm[from..=end])
    };
    let rise = seg(i_max, stim_off, true).ok_or_else(|| Error::invalid(what, "force", "too few samples in the rise", "lengthen the stimulation"))?;
    let fall = seg(i_min, f64::INFINITY, false).ok_or_else(|| Error::invalid(what, "force", "too few samples in the decay", "record longer after the stimulation"))?;
    Ok(StateSpace { t_delta: tm[i_max] - stim_on, t_nabla: tm[i_min] - stim_off, time: tm, force: fm, rate: dm, rise, fall })
}

/// The isometric force redevelopment after a length change (seed 001 §3,
/// Table 2's τ_r): the state-space line of `force` from the extremum of Ḟ
/// after `from_s` (the end of the ramp; the largest rise if the force
/// recovers upwards, the steepest fall if it relaxes down to the isometric
/// level) until the force has covered `fit_until` of its change before
/// `until_s` (the end of the stimulation). Eq 8's ratio is k = τ_r/τ₀.
pub fn redevelopment(time: &[f64], force: &[f64], from_s: f64, until_s: f64, opts: &StateSpaceOptions) -> Result<LineFit> {
    let what = "force redevelopment (state space)";
    if time.len() != force.len() || time.len() < 20 || !(until_s > from_s) {
        return Err(Error::invalid(
            what,
            "samples",
            format!("{} times, {} forces, window {from_s}–{until_s} s", time.len(), force.len()),
            "give a uniformly sampled force and a window after the ramp",
        ));
    }
    let dt = time[1] - time[0];
    let filtered = Butterworth::Lowpass { order: opts.order, cutoff_hz: opts.cutoff_hz }.filtfilt(force, 1.0 / dt, what)?;
    let m = filtered.len() - 1;
    let tm: Vec<f64> = (0..m).map(|i| 0.5 * (time[i] + time[i + 1])).collect();
    let fm: Vec<f64> = (0..m).map(|i| 0.5 * (filtered[i] + filtered[i + 1])).collect();
    let dm: Vec<f64> = (0..m).map(|i| (filtered[i + 1] - filtered[i]) / dt).collect();
    let window: Vec<usize> = (0..m).filter(|&i| tm[i] >= from_s && tm[i] < until_s).collect();
    let (first, last) = match (window.first(), window.last()) {
        (Some(a), Some(b)) if b > a => (*a, *b),
        _ => return Err(Error::invalid(what, "window", "no samples between the ramp's end and the stimulation's end", "record the isometric phase after the ramp")),
    };
    let rising = fm[last] > fm[first];
    let start = *window.iter().max_by(|&&a, &&b| if rising { dm[a].total_cmp(&dm[b]) } else { dm[b].total_cmp(&dm[a]) }).unwrap_or(&first);
    let target = fm[start] + opts.fit_until * (fm[last] - fm[start]);
    let end = (start..=last).find(|&i| if rising { fm[i] >= target } else { fm[i] <= target }).unwrap_or(last);
    fit_line(&tm[start..=end], &fm[start..=end], &dm[start..=end]).ok_or_else(|| Error::invalid(what, "force", "too few samples in the redevelopment", "lengthen the isometric phase after the ramp"))
}
