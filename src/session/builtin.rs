//! The built-in Biodex session of seed 003.

use crate::emg::ChainPreset;
use crate::model::Model;
use crate::protocol::files::{Drive, PROTOCOL_FORMAT, ProtocolFile, SimSection, TrialSpec};
use crate::protocol::{DynamometerSettings, Mode};

/// The Biodex session of seed 003, with synthetic EMG: isometric holds at
/// ten angles from 1° to 140° (clamped to the model's elbow range), each a
/// flexion then an extension effort; isokinetic 60, 120 and 180 °/s in
/// flexion (flexors) and in extension (extensors); each at 50 % and 100 %
/// effort; and one passive 10 °/s sweep with relaxed muscles.
pub fn builtin_session(model: &Model, seed: u64) -> ProtocolFile {
    let range = model.coordinates[model.elbow_coordinate()].range;
    let (lo, hi) = (range[0].to_degrees(), range[1].to_degrees());
    let clamp = |d: f64| d.clamp(lo, hi);
    let mut trials = Vec::new();
    let mut s = seed;
    let mut next_seed = || {
        s += 1;
        s
    };
    for effort in [0.5, 1.0] {
        let pct = (effort * 100.0) as u32;
        for i in 0..10 {
            let a = clamp(1.0 + (140.0 - 1.0) * i as f64 / 9.0).round();
            for (dir, agonists) in [("flex", "flexors"), ("ext", "extensors")] {
                trials.push(TrialSpec {
                    name: format!("isometric_{a:03.0}deg_{dir}_{pct}"),
                    duration_s: Some(2.0),
                    mode: Mode::Isometric { angle_deg: a },
                    drive: Drive::SyntheticEmg { agonists: agonists.into(), effort, co_contraction: 0.05, start_s: 0.2, ramp_s: 0.3, end_s: Some(1.5), seed: next_seed(), chain: ChainPreset::Seed003 },
                    effort: Some(effort),
                });
            }
        }
        for v in [60.0, 120.0, 180.0] {
            for (dir, agonists, from, to) in [("flexion", "flexors", lo.max(10.0), hi), ("extension", "extensors", hi, lo.max(10.0))] {
                let pre = 0.4;
                let mode = Mode::Isokinetic { from_deg: from, to_deg: to, velocity_dps: v, ramp_s: 0.05, preactivate_s: pre, free_when_slower: true };
                let dur = pre + (to - from).abs() / v + 0.4;
                trials.push(TrialSpec {
                    name: format!("isokinetic_{v:.0}dps_{dir}_{pct}"),
                    duration_s: Some(dur),
                    mode,
                    drive: Drive::SyntheticEmg {
                        agonists: agonists.into(),
                        effort,
                        co_contraction: 0.05,
                        start_s: 0.05,
                        ramp_s: 0.25,
                        end_s: Some(dur - 0.2),
                        seed: next_seed(),
                        chain: ChainPreset::Seed003,
                    },
                    effort: Some(effort),
                });
            }
        }
    }
    trials.push(TrialSpec {
        name: "passive_10dps".into(),
        duration_s: Some((hi - lo) / 10.0 + 0.5),
        mode: Mode::Passive { from_deg: lo, to_deg: hi, velocity_dps: 10.0 },
        drive: Drive::SyntheticEmg { agonists: String::new(), effort: 0.0, co_contraction: 0.0, start_s: 0.2, ramp_s: 0.2, end_s: None, seed: next_seed(), chain: ChainPreset::Seed003 },
        effort: None,
    });
    ProtocolFile {
        format: PROTOCOL_FORMAT.into(),
        name: "seed003_biodex".into(),
        model: None,
        sim: SimSection { dt_s: 0.5e-3, muscle_model: None, exclude: Vec::new(), record_hz: 500.0, ..Default::default() },
        dynamometer: DynamometerSettings::default(),
        trials,
    }
}
