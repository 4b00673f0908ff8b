//! Digital filters for EMG: Butterworth designs (sci-rs `butter`, second-order
//! sections) applied forward–backward for zero lag (sci-rs `sosfiltfilt`,
//! the same padding as scipy), and Hof's third-order averaging filter.

use sci_rs::signal::filter::design::{DigitalFilter, FilterBandType, FilterOutputType, Sos, butter_dyn};
use sci_rs::signal::filter::sosfiltfilt_dyn;
use serde::{Deserialize, Serialize};

use crate::error::{Error, Result};

/// A Butterworth filter specification.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(tag = "type", rename_all = "snake_case", deny_unknown_fields)]
pub enum Butterworth {
    /// Low-pass at `cutoff_hz`.
    Lowpass {
        /// Order.
        order: usize,
        /// Cut-off (Hz).
        cutoff_hz: f64,
    },
    /// High-pass at `cutoff_hz`.
    Highpass {
        /// Order.
        order: usize,
        /// Cut-off (Hz).
        cutoff_hz: f64,
    },
    /// Band-pass between `low_hz` and `high_hz`.
    Bandpass {
        /// Order (of the low-pass prototype, as scipy).
        order: usize,
        /// Lower edge (Hz).
        low_hz: f64,
        /// Upper edge (Hz).
        high_hz: f64,
    },
}

impl Butterworth {
    /// Second-order sections for sample rate `fs` (Hz).
    pub fn sos(&self, fs: f64, what: &str) -> Result<Vec<Sos<f64>>> {
        let nyq = fs / 2.0;
        let (order, wn, band) = match *self {
            Butterworth::Lowpass { order, cutoff_hz } => (order, vec![cutoff_hz], FilterBandType::Lowpass),
            Butterworth::Highpass { order, cutoff_hz } => (order, vec![cutoff_hz], FilterBandType::Highpass),
            Butterworth::Bandpass { order, low_hz, high_hz } => (order, vec![low_hz, high_hz], FilterBandType::Bandpass),
        };
        if order == 0 || order > 12 {
            return Err(Error::invalid(what, "order", format!("order {order}"), "use an order between 1 and 12"));
        }
        if wn.iter().any(|w| !(*w > 0.0 && *w < nyq)) || (wn.len() == 2 && wn[0] >= wn[1]) {
            return Err(Error::invalid(what, "cutoff", format!("cut-off {wn:?} Hz is not inside (0, {nyq}) Hz for a {fs} Hz signal"), "choose cut-offs below half the sample rate"));
        }
        match butter_dyn(order, wn, Some(band), Some(false), Some(FilterOutputType::Sos), Some(fs)) {
            DigitalFilter::Sos(s) => Ok(s.sos),
            _ => Err(Error::Numerical { context: what.into(), message: "Butterworth design did not return sections".into() }),
        }
    }

    /// Zero-lag (forward–backward) filtering of `x` sampled at `fs`.
    pub fn filtfilt(&self, x: &[f64], fs: f64, what: &str) -> Result<Vec<f64>> {
        let sos = self.sos(fs, what)?;
        let ntaps = 2 * sos.len() + 1;
        if x.len() <= 3 * ntaps {
            return Err(Error::invalid(what, "samples", format!("{} samples are too few for zero-lag filtering", x.len()), format!("give more than {} samples", 3 * ntaps)));
        }
        Ok(sosfiltfilt_dyn(x.iter(), &sos))
    }
}

/// Hof & van den Berg's (1981) smoothing of the rectified EMG: a third-order
/// averaging filter with time constant τ (25 ms in the paper), realised as
/// three identical first-order low-pass stages of τ/3 each (a critically
/// damped filter with mean delay τ), applied causally as in the analogue
/// processor.
pub fn hof_average(x: &[f64], fs: f64, tau: f64) -> Vec<f64> {
    let dt = 1.0 / fs;
    let tc = tau / 3.0;
    // Exact discretisation of a first-order lag for piecewise-constant input.
    let alpha = 1.0 - (-dt / tc).exp();
    let mut out = x.to_vec();
    for _ in 0..3 {
        let mut y = out.first().copied().unwrap_or(0.0);
        for v in out.iter_mut() {
            y += alpha * (*v - y);
            *v = y;
        }
    }
    out
}
