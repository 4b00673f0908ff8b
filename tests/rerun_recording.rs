//! rerun recordings: written headless, read back with rerun's own decoder,
//! scalar series identical to the trial's CSV values, blueprint present.
#![cfg(feature = "rerun")]

mod common;
use common::root;

use brachium::control::Constant;
use brachium::model::Model;
use brachium::protocol::{DynamometerSettings, Mode};
use brachium::record;
use brachium::session;
use brachium::sim::SimOptions;

#[test]
fn recording_reads_back_with_the_trial_values() {
    let m = Model::load(root("models/arm26")).unwrap();
    let mut ctl = Constant { values: session::levels(&m, "flexors=1", 0.0).unwrap(), as_activation: true };
    let mode = Mode::Isokinetic { from_deg: 20.0, to_deg: 110.0, velocity_dps: 180.0, ramp_s: 0.0, preactivate_s: 0.1, free_when_slower: false };
    let opts = SimOptions { record_every: 2, ..Default::default() };
    let res = session::trial(&m, "iso 180", mode, DynamometerSettings::default(), 0.8, &opts, &mut ctl).unwrap();
    let path = std::env::temp_dir().join(format!("brachium-rrd-{}.rrd", std::process::id()));
    let mut rec = record::rerun::Recorder::create(&path, true, 100.0).unwrap();
    rec.log_trial(&m, &res, opts.dt, 0.0).unwrap();
    rec.finish().unwrap();
    let c = record::rerun::read_back(&path).unwrap();
    assert!(c.has_blueprint);
    for e in
        ["world/r_ulna_radius_hand", "world/mtc/BIClong", "plots/angle_deg", "plots/torque_nm/simulated", "plots/activation/BRA", "plots/force_n/TRIlong", "plots/fiber_length_m/BRD", "session/trial"]
    {
        assert!(c.rows.contains_key(e), "missing {e}; have {:?}", c.rows.keys().collect::<Vec<_>>());
    }
    assert!(c.rows.keys().any(|k| k.starts_with("world/r_humerus/")), "humerus mesh");
    // 100 Hz logging of a 0.5 ms, every-2nd-step result: every 10th row.
    let angle = &c.scalars["plots/angle_deg"];
    let expected: Vec<(f64, f64)> = (0..res.len()).step_by(10).map(|r| (res.step[r] as f64 * opts.dt, res.elbow[r].to_degrees())).collect();
    assert_eq!(angle.len(), expected.len());
    for ((t, v), (te, ve)) in angle.iter().zip(&expected) {
        assert!((t - te).abs() < 1e-9, "time {t} vs {te}");
        assert_eq!(v, ve, "angle values are stored exactly");
    }
    // Poses and paths are sent as columns, one row per 3-D frame: every
    // third scalar sample.
    let frames = (0..res.len()).step_by(10 * record::rerun::POSE_DECIMATION).count();
    for e in ["world/r_ulna_radius_hand", "world/mtc/BIClong", "world/mtc/TRIlong"] {
        assert_eq!(c.rows[e], frames, "{e}: one row per 3-D frame");
    }
    let torque = &c.scalars["plots/torque_nm/simulated"];
    assert_eq!(torque[5].1, res.torque[50]);
    let _ = std::fs::remove_file(&path);
}
