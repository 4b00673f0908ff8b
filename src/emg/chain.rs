//! EMG processing chains: an ordered list of steps, configurable in files,
//! with the chains of the source papers as presets.

use serde::{Deserialize, Serialize};

use super::Channel;
use super::bayes::BayesEnvelope;
use super::filter::{Butterworth, hof_average};
use crate::error::{Error, Result};

/// How envelopes are normalised.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(tag = "to", rename_all = "snake_case", deny_unknown_fields)]
pub enum Normalisation {
    /// Divide by the channel's maximum in this recording (seed 003).
    TrialMax,
    /// Divide by the processed envelope of a maximal voluntary contraction (same units as the envelope).
    Mvc {
        /// The MVC envelope value.
        value: f64,
    },
}

/// One processing step.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(tag = "step", rename_all = "snake_case", deny_unknown_fields)]
pub enum Step {
    /// Zero-lag (forward–backward) Butterworth filter.
    Filter {
        /// The filter.
        filter: Butterworth,
    },
    /// Full-wave rectification.
    Rectify,
    /// Normalisation.
    Normalise {
        /// How.
        normalisation: Normalisation,
    },
    /// Hof & van den Berg's third-order averaging filter (τ = 25 ms in the paper).
    HofAverage {
        /// Time constant (s).
        tau_s: f64,
    },
    /// Sanger's (2007) Bayesian amplitude estimate of the (high-passed, raw
    /// or rectified) EMG, in mean-rectified-value units ([`BayesEnvelope`]).
    BayesEnvelope {
        /// The estimator's settings.
        settings: BayesEnvelope,
    },
    /// Bound to [0, 1] (an excitation is neither negative nor above maximal;
    /// removes the small undershoot of zero-lag low-pass filters; CEINMS clamps too).
    ClampUnit,
}

/// The processing chains brachium ships, by the names trial files, protocol
/// files and `--envelope` use.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Serialize, Deserialize)]
pub enum ChainPreset {
    /// Seed 003's (Buchanan et al. 2004).
    #[serde(rename = "seed003")]
    Seed003,
    /// CEINMS's.
    #[serde(rename = "ceinms")]
    Ceinms,
    /// Hof & van den Berg 1981's (seed 002).
    #[serde(rename = "hof1981")]
    Hof1981,
    /// Sanger 2007's Bayesian amplitude estimate.
    #[serde(rename = "sanger2007")]
    Sanger2007,
}

impl ChainPreset {
    /// Every preset.
    pub const ALL: [ChainPreset; 4] = [ChainPreset::Seed003, ChainPreset::Ceinms, ChainPreset::Hof1981, ChainPreset::Sanger2007];

    /// The name files use.
    pub fn name(self) -> &'static str {
        match self {
            ChainPreset::Seed003 => "seed003",
            ChainPreset::Ceinms => "ceinms",
            ChainPreset::Hof1981 => "hof1981",
            ChainPreset::Sanger2007 => "sanger2007",
        }
    }
}

impl std::fmt::Display for ChainPreset {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(self.name())
    }
}

impl std::str::FromStr for ChainPreset {
    type Err = String;
    /// A preset by name; the error lists the names.
    fn from_str(s: &str) -> std::result::Result<Self, String> {
        Self::ALL.iter().copied().find(|p| p.name() == s.trim()).ok_or_else(|| format!("unknown EMG chain `{s}`: use one of {}", Self::ALL.map(|p| p.name()).join(", ")))
    }
}

/// A processing chain.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Chain {
    /// Name (for reports).
    pub name: String,
    /// Steps in order.
    pub steps: Vec<Step>,
}

impl Chain {
    /// Seed 003 (Buchanan et al. 2004 as used there): 4th-order 6 Hz
    /// high-pass, rectify, 4th-order 6 Hz low-pass, normalise, bound to [0, 1].
    /// The seed normalises the rectified signal before the low-pass; both are
    /// linear, so normalising the envelope instead only changes the scale, and
    /// lets the envelope reach 1 at the reference effort, as the seed intends
    /// ("the final activation is within zero and one").
    pub fn seed003(normalisation: Normalisation) -> Chain {
        Chain {
            name: "seed003".into(),
            steps: vec![
                Step::Filter { filter: Butterworth::Highpass { order: 4, cutoff_hz: 6.0 } },
                Step::Rectify,
                Step::Filter { filter: Butterworth::Lowpass { order: 4, cutoff_hz: 6.0 } },
                Step::Normalise { normalisation },
                Step::ClampUnit,
            ],
        }
    }

    /// CEINMS: 4th-order 30 Hz high-pass, rectify, 6 Hz low-pass, normalise.
    pub fn ceinms(normalisation: Normalisation) -> Chain {
        Chain {
            name: "ceinms".into(),
            steps: vec![
                Step::Filter { filter: Butterworth::Highpass { order: 4, cutoff_hz: 30.0 } },
                Step::Rectify,
                Step::Filter { filter: Butterworth::Lowpass { order: 4, cutoff_hz: 6.0 } },
                Step::Normalise { normalisation },
                Step::ClampUnit,
            ],
        }
    }

    /// Hof & van den Berg 1981 (seed 002): 30–600 Hz band-pass, rectify,
    /// third-order averaging filter with τ = 25 ms, normalise.
    pub fn hof1981(normalisation: Normalisation) -> Chain {
        Chain {
            name: "hof1981".into(),
            steps: vec![
                Step::Filter { filter: Butterworth::Bandpass { order: 2, low_hz: 30.0, high_hz: 600.0 } },
                Step::Rectify,
                Step::HofAverage { tau_s: 0.025 },
                Step::Normalise { normalisation },
                Step::ClampUnit,
            ],
        }
    }

    /// Sanger 2007: seed 003's 4th-order 6 Hz high-pass, then the Bayesian
    /// amplitude estimate (jump–diffusion prior, Gaussian samples, smoothed;
    /// [`BayesEnvelope::default`]) instead of rectify + low-pass, normalise,
    /// bound to [0, 1]. The estimate is a mean rectified value, so seed 003's
    /// MVC values normalise it alike.
    pub fn sanger2007(normalisation: Normalisation) -> Chain {
        Chain {
            name: "sanger2007".into(),
            steps: vec![
                Step::Filter { filter: Butterworth::Highpass { order: 4, cutoff_hz: 6.0 } },
                Step::BayesEnvelope { settings: BayesEnvelope::default() },
                Step::Normalise { normalisation },
                Step::ClampUnit,
            ],
        }
    }

    /// A preset chain.
    pub fn preset(preset: ChainPreset, normalisation: Normalisation) -> Chain {
        match preset {
            ChainPreset::Seed003 => Chain::seed003(normalisation),
            ChainPreset::Ceinms => Chain::ceinms(normalisation),
            ChainPreset::Hof1981 => Chain::hof1981(normalisation),
            ChainPreset::Sanger2007 => Chain::sanger2007(normalisation),
        }
    }

    /// Replace every normalisation step's method.
    pub fn with_normalisation(mut self, n: Normalisation) -> Chain {
        for s in &mut self.steps {
            if let Step::Normalise { normalisation } = s {
                *normalisation = n.clone();
            }
        }
        self
    }

    /// Process one channel.
    pub fn apply(&self, ch: &Channel) -> Result<Channel> {
        ch.validate("<emg>")?;
        let what = format!("EMG channel `{}` ({} chain)", ch.name, self.name);
        let mut x = ch.samples.clone();
        for s in &self.steps {
            match s {
                Step::Filter { filter } => x = filter.filtfilt(&x, ch.rate, &what)?,
                Step::Rectify => x.iter_mut().for_each(|v| *v = v.abs()),
                Step::HofAverage { tau_s } => x = hof_average(&x, ch.rate, *tau_s),
                Step::BayesEnvelope { settings } => x = settings.estimate(&x, ch.rate, &what)?,
                Step::ClampUnit => x.iter_mut().for_each(|v| *v = v.clamp(0.0, 1.0)),
                Step::Normalise { normalisation } => {
                    let scale = match normalisation {
                        Normalisation::TrialMax => x.iter().fold(0.0f64, |m, v| m.max(v.abs())),
                        Normalisation::Mvc { value } => *value,
                    };
                    if !(scale.is_finite() && scale > 0.0) {
                        return Err(Error::invalid(&what, "normalisation", format!("scale {scale} (a flat or empty channel?)"), "check the channel or give an MVC value"));
                    }
                    x.iter_mut().for_each(|v| *v /= scale);
                }
            }
        }
        Ok(Channel { name: ch.name.clone(), rate: ch.rate, samples: x })
    }
}
