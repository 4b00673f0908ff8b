//! The discovery benchmark in its CI form: sessions written by the
//! synthetic generator (30 trials in session order with rests, raw surface
//! EMG at 1–2 kHz, the true muscles driven by the neural drive the EMG was
//! generated from, 0.3 N m torque noise) hiding one effect each, loaded as
//! trial files and discovered blind. Expected values are what was hidden
//! (issue 9's acceptance: the right answer, "no missing effect" on the
//! controls, the effect's parameter within 15 % — delay within 10 ms — and
//! the held-out gap to the clean control closed by at least half, or not
//! opened where there was none). The full
//! run over every effect and control × 3 seeds is
//! `examples/discovery_benchmark.rs`, with its numbers in the README.

mod common;
use common::root;

use brachium::fitting::benchmark::{Case, confusion_matrix, gap_closed, hidden_effects, run_case};
use brachium::fitting::discovery::{Answer, DiscoveryOptions};
use brachium::model::Model;

#[test]
fn discovery_names_hidden_effects_blind_and_nothing_on_controls() {
    let model = Model::load(root("models/arm26")).unwrap();
    let options = DiscoveryOptions::default();
    let mut cases: Vec<Case> = Vec::new();
    // The clean control, two wrong-parameter controls, and effects whose
    // parameter the workflow recovers within tolerance on seed 1 — among
    // them the dynamometer's angle and torque offsets (the README lists the
    // rest); about 10 minutes on the 2-core CI machine.
    for h in hidden_effects(&["none", "strength", "tendon_slack", "delay", "activation_dynamics", "history", "fatigue", "angle_offset", "torque_offset"]) {
        let dir = std::env::temp_dir().join(format!("brachium_discovery_{}_{}", std::process::id(), h.name));
        let (case, d) = run_case(&model, &h, 1, &dir, &options, None).unwrap();
        let _ = std::fs::remove_dir_all(&dir);
        println!("{}: {} ({:.1} s); validation RMSE {:.3} → {:.3} N m; parameter {:?}", h.name, case.answer, case.seconds, case.validation_rmse.0, case.validation_rmse.1, case.parameter);
        if h.control {
            assert_eq!(d.answer, Answer::NoMissingEffect, "control `{}` answered {}", h.name, case.answer);
        }
        cases.push(case);
    }
    println!("{}", confusion_matrix(&cases));
    for c in &cases {
        assert!(c.right, "hidden `{}` answered `{}`", c.hidden, c.answer);
        if let Some(ok) = c.parameter_ok {
            assert!(ok, "hidden `{}`: parameter {:?} out of tolerance", c.hidden, c.parameter);
        }
        if !["none", "strength", "tendon_slack"].contains(&c.hidden.as_str()) {
            let (before, after, closed) = gap_closed(&cases, c).unwrap();
            println!("{}: gap {before:.3} → {after:.3} N m ({:.0} % closed)", c.hidden, 100.0 * closed);
            if before > 0.0 {
                assert!(closed >= 0.5, "hidden `{}`: the held-out gap closed only {:.0} % ({before:.3} → {after:.3} N m)", c.hidden, 100.0 * closed);
            } else {
                // No gap to close (the baseline already predicts the
                // validation trials as well as on the clean control): the
                // named effect must not open one.
                assert!(after <= 0.05, "hidden `{}`: no gap before, {after:.3} N m after", c.hidden);
            }
        }
    }
}
