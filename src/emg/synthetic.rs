//! Synthetic surface EMG for demos and tests: Gaussian noise (ChaCha8,
//! reproducible from a seed) band-limited to the surface-EMG band by a
//! zero-lag 20–450 Hz Butterworth band-pass, scaled to unit RMS and
//! amplitude-modulated by an effort profile, plus a noise floor: a second,
//! independent band-limited noise of constant amplitude (electrode and
//! amplifier noise), so the measured amplitude is √(level² + floor²).
//! Same seed, same profile → same samples, bit for bit.

use rand::{RngExt, SeedableRng};
use rand_chacha::ChaCha8Rng;

use super::Channel;
use super::filter::Butterworth;
use crate::model::Model;

/// Piecewise-linear effort profile: (time s, level 0..1) knots; constant beyond the ends.
#[derive(Debug, Clone, PartialEq)]
pub struct Profile {
    /// Knots, increasing in time.
    pub knots: Vec<(f64, f64)>,
}

impl Profile {
    /// Level at `t`.
    pub fn at(&self, t: f64) -> f64 {
        let k = &self.knots;
        if k.is_empty() {
            return 0.0;
        }
        if t <= k[0].0 {
            return k[0].1;
        }
        for w in k.windows(2) {
            if t <= w[1].0 {
                let f = if w[1].0 > w[0].0 { (t - w[0].0) / (w[1].0 - w[0].0) } else { 1.0 };
                return w[0].1 + f * (w[1].1 - w[0].1);
            }
        }
        k[k.len() - 1].1
    }

    /// Rise to `level` over `ramp` from `start`, hold until `end`, fall over `ramp`.
    pub fn plateau(start: f64, ramp: f64, end: f64, level: f64, rest: f64) -> Profile {
        Profile { knots: vec![(0.0, rest), (start, rest), (start + ramp, level), (end, level), (end + ramp, rest)] }
    }
}

/// RMS amplitude (V) of the raw EMG at maximal voluntary effort.
pub const MVC_RMS_V: f64 = 0.5e-3;

/// A synthetic EMG channel of `duration` s at `rate` Hz following `profile`,
/// with independent noise of amplitude `noise_floor` (fraction of the MVC amplitude) added.
pub fn emg(name: &str, profile: &Profile, duration: f64, rate: f64, seed: u64, noise_floor: f64) -> Channel {
    let mut x = unit_band_noise(duration, rate, seed);
    let floor = if noise_floor != 0.0 { unit_band_noise(duration, rate, seed ^ 0x6e6f_6973_6566_6c72) } else { Vec::new() };
    for (k, v) in x.iter_mut().enumerate() {
        let t = k as f64 / rate;
        *v = MVC_RMS_V * (profile.at(t).max(0.0) * *v + floor.get(k).map(|f| noise_floor * f).unwrap_or(0.0));
    }
    Channel { name: name.to_string(), rate, samples: x }
}

/// Gaussian noise of `duration` s at `rate` Hz, band-limited to 20–450 Hz and scaled to unit RMS.
fn unit_band_noise(duration: f64, rate: f64, seed: u64) -> Vec<f64> {
    let n = (duration * rate).round() as usize;
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    let mut white: Vec<f64> = Vec::with_capacity(n + 1);
    while white.len() < n {
        // Box–Muller.
        let (u1, u2): (f64, f64) = (rng.random::<f64>().max(1e-300), rng.random::<f64>());
        let r = (-2.0 * u1.ln()).sqrt();
        white.push(r * (2.0 * std::f64::consts::PI * u2).cos());
        white.push(r * (2.0 * std::f64::consts::PI * u2).sin());
    }
    white.truncate(n);
    let band = Butterworth::Bandpass { order: 4, low_hz: 20.0, high_hz: 450.0_f64.min(0.45 * rate) };
    let mut x = band.filtfilt(&white, rate, "synthetic EMG").unwrap_or_else(|_| {
        // Too few samples to band-limit: the noise stays white.
        crate::numerics::fallbacks::note("synthetic EMG too short to band-limit: white noise");
        white
    });
    let rms = (x.iter().map(|v| v * v).sum::<f64>() / n.max(1) as f64).sqrt().max(1e-300);
    for v in x.iter_mut() {
        *v /= rms;
    }
    x
}

/// The EMG channel that drives MTC `k` in synthetic sessions: the biceps and
/// triceps heads share one electrode, as in seed 003.
pub fn synthetic_channel(model: &Model, k: usize) -> String {
    let m = &model.mtcs[k];
    for g in ["biceps", "triceps"] {
        if m.groups.iter().any(|x| x == g) {
            return g.to_string();
        }
    }
    m.name.clone()
}
