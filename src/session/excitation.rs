//! Synthetic EMG as a trial's drive: raw EMG per electrode from an effort
//! profile, processed by the protocol's chain and normalised to a synthetic MVC.

use std::collections::BTreeMap;

use super::levels::select;
use crate::control::emg::EmgPlayback;
use crate::emg::synthetic::synthetic_channel;
use crate::emg::{self, Chain, Normalisation};
use crate::error::{Error, Result};
use crate::model::Model;
use crate::protocol::files::Drive;

/// Excitation envelopes from synthetic EMG for a trial, normalised to the
/// processed envelope of a synthetic MVC.
pub fn synthetic_excitation(model: &Model, drive: &Drive, duration: f64) -> Result<EmgPlayback> {
    let Drive::SyntheticEmg { agonists, effort, co_contraction, start_s, ramp_s, end_s, seed, chain } = drive else {
        return Err(Error::invalid("<drive>", "kind", "not synthetic EMG", "use kind = \"synthetic_emg\""));
    };
    let rate = 2000.0;
    let ag = select(model, agonists, "drive.agonists")?;
    let relaxed = !ag.iter().any(|x| *x);
    let mut channels: Vec<String> = (0..model.mtcs.len()).map(|k| synthetic_channel(model, k)).collect();
    channels.sort();
    channels.dedup();
    let end = end_s.unwrap_or(duration - 0.3).max(*start_s + *ramp_s);
    let mut env_of: BTreeMap<String, emg::Channel> = BTreeMap::new();
    for (ci, ch) in channels.iter().enumerate() {
        let members: Vec<usize> = (0..model.mtcs.len()).filter(|k| &synthetic_channel(model, *k) == ch).collect();
        let level = if relaxed {
            0.0
        } else if members.iter().any(|k| ag[*k]) {
            *effort
        } else {
            *co_contraction
        };
        let s = seed.wrapping_mul(1000).wrapping_add(ci as u64);
        let mvc_raw = emg::synthetic::emg(ch, &emg::synthetic::Profile { knots: vec![(0.0, 1.0)] }, 3.0, rate, s ^ 0x5eed, 0.0);
        let mvc_env = Chain::preset(*chain, Normalisation::Mvc { value: 1.0 }).apply(&mvc_raw)?;
        let mut mid: Vec<f64> = mvc_env.samples[2000..4000].to_vec();
        mid.sort_by(|a, b| a.total_cmp(b));
        let mvc = mid[mid.len() / 2];
        let profile = emg::synthetic::Profile::plateau(*start_s, *ramp_s, end, level, 0.0);
        let raw = emg::synthetic::emg(ch, &profile, duration + 0.1, rate, s, 0.01);
        env_of.insert(ch.clone(), Chain::preset(*chain, Normalisation::Mvc { value: mvc }).apply(&raw)?);
    }
    let envelopes = (0..model.mtcs.len()).map(|k| Some(env_of[&synthetic_channel(model, k)].clone())).collect();
    Ok(EmgPlayback { envelopes, default: 0.0 })
}
