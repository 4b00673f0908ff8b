//! EMG playback: per-MTC excitation from processed EMG envelopes.

use super::{Controller, Observation};
use crate::emg::Channel;

/// Excitations from envelopes (one per MTC, or a default where none).
#[derive(Debug, Clone)]
pub struct EmgPlayback {
    /// Envelope per MTC.
    pub envelopes: Vec<Option<Channel>>,
    /// Excitation of MTCs without an envelope.
    pub default: f64,
}

impl Controller for EmgPlayback {
    fn excitations(&mut self, obs: &Observation, out: &mut [f64]) {
        for (k, e) in self.envelopes.iter().enumerate() {
            out[k] = match e {
                Some(c) => c.at(obs.t).clamp(0.0, 1.0),
                None => self.default,
            };
        }
    }
}
