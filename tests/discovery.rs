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
        let (case, d) = run_case(&model, &h, 1, &dir, &options, None, &|_| {}).unwrap();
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

/// Discover blind the seed-1 session hiding `hidden` whose true muscles
/// follow `truth` (in a scratch directory named by `tag`, removed after).
fn run_session_from(truth: brachium::model::ContractionModel, hidden: &str, tag: &str, options: &DiscoveryOptions) -> (Case, brachium::fitting::discovery::Discovery) {
    let model = Model::load(root("models/arm26")).unwrap();
    let h = hidden_effects(&[hidden]).remove(0);
    let dir = std::env::temp_dir().join(format!("brachium_discovery_{}_{tag}", std::process::id()));
    let result = run_case(&model, &h, 1, &dir, options, Some(truth), &|_| {}).unwrap();
    let _ = std::fs::remove_dir_all(&dir);
    result
}

/// A session from another muscle model: the true subject has De Groote
/// 2016's muscles (a narrower active force–length curve, another
/// force–velocity curve, a more compliant tendon), the workflow fits Thelen
/// 2003's and may not change the muscle model (`compare_muscle_models`
/// off: the case of muscles no shipped model matches). On the clean control
/// the answer must still be "no missing effect" (the control's expected
/// answer, issue 9), with the misfit taken up by the fitted muscle curves —
/// the structural candidate — and not by a dynamometer-side effect (before
/// it, seed 1 named `torque_offset`, held-out gain 35 %). About 85 s.
#[test]
fn a_session_from_other_muscles_gets_its_curves_recalibrated_not_an_effect() {
    use brachium::fitting::discovery::Effect;
    use brachium::model::ContractionModel;
    let options = DiscoveryOptions { compare_muscle_models: false, ..Default::default() };
    let (case, d) = run_session_from(ContractionModel::DeGroote2016, "none", "degroote_none", &options);
    println!("De Groote control: {} ({:.1} s); validation RMSE {:.3} → {:.3} N m", case.answer, case.seconds, case.validation_rmse.0, case.validation_rmse.1);
    assert_eq!(d.answer, Answer::NoMissingEffect, "De Groote control answered {}", case.answer);
    assert_eq!(d.structure, vec![Effect::MuscleCurves]);
    assert_eq!(d.muscle_model, None);
    // The recalibrated curves close most of the structural misfit on the
    // never-fitted validation trials (measured 4.616 → 1.579 N m with the
    // eccentric slope and V_max's activation dependence among them, 1.979
    // without; 1.806 with the passive fibre strain too, which sessions from
    // Lloyd & Besier's muscles need, see the README).
    assert!(case.validation_rmse.1 < 0.45 * case.validation_rmse.0, "validation RMSE {:.3} → {:.3} N m", case.validation_rmse.0, case.validation_rmse.1);
}

/// Length-dependent activation (Lloyd & Besier's l_opt(a), λ 0.15) hidden
/// in a session from Haeufle et al. 2014's muscles: the curves are taken
/// first, then l_opt(a) on the recalibrated curves is named against its own
/// bar after them (30 %) with λ within the benchmark's 15 % (the hidden
/// value). Measured on seed 1: held-out gain 38 %, z 5.5, λ 0.161; before
/// l_opt(a) shifted each MTC's own curve it was not tested after the curves
/// and the answer was "none". About 110 s.
#[test]
fn length_dependent_activation_in_a_session_from_haeufle_muscles_is_named_after_the_curves() {
    use brachium::fitting::discovery::Effect;
    use brachium::model::ContractionModel;
    let (case, d) = run_session_from(ContractionModel::Haeufle2014, "length_dependent_activation", "haeufle_lda", &DiscoveryOptions::default());
    println!("Haeufle λ session: {} {:?} ({:.1} s); validation RMSE {:.3} → {:.3} N m", case.answer, case.parameter, case.seconds, case.validation_rmse.0, case.validation_rmse.1);
    assert_eq!(d.structure, vec![Effect::MuscleCurves]);
    assert_eq!(case.answer, "length_dependent_activation");
    assert_eq!(case.parameter_ok, Some(true), "parameter {:?}", case.parameter);
}

/// A clean session from a third muscle model, one neither shipped family
/// can follow: Haeufle et al. 2014's MTC (the model of the demoa simulator:
/// a bell-shaped f_L with its own exponents, a PEE that sets in at 0.95 l_opt
/// and is far stiffer than Thelen's, a nonlinear-then-linear SEE, a serial
/// damper). Step 1b keeps Thelen (De Groote fits it worse), the recalibrated
/// curves take up the misfit, and nothing dynamometer-side is named: before
/// the passive curve was freed per group with its onset, a
/// gravity-correction error (held-out gain 23 %) or a torque offset (21 %)
/// took up the net passive torque, answered "X or Y". About 80 s.
#[test]
fn a_clean_session_from_haeufle_muscles_needs_no_effect() {
    use brachium::fitting::discovery::Effect;
    use brachium::model::ContractionModel;
    let (case, d) = run_session_from(ContractionModel::Haeufle2014, "none", "haeufle_none", &DiscoveryOptions::default());
    println!("Haeufle control: {} ({:.1} s); validation RMSE {:.3} → {:.3} N m", case.answer, case.seconds, case.validation_rmse.0, case.validation_rmse.1);
    assert_eq!(d.answer, Answer::NoMissingEffect, "Haeufle control answered {}", case.answer);
    assert_eq!(d.structure, vec![Effect::MuscleCurves]);
    // Measured 4.350 → 1.526 N m; the true subject on its own EMG predicts
    // the validation trials to 1.119 N m (the oracle floor).
    assert!(case.validation_rmse.1 < 0.4 * case.validation_rmse.0, "validation RMSE {:.3} → {:.3} N m", case.validation_rmse.0, case.validation_rmse.1);
}

/// History hidden in a session from De Groote muscles, discovered with the
/// default options: step 1b finds that the data's muscles follow De Groote
/// 2016 better than the model's Thelen 2003 and switches the model (measured:
/// held-out gain 92 %, z 10), then history is named on De Groote's curves
/// with its shortening constant within issue 9's 15 % of the hidden −3 m⁻¹
/// (on Thelen's recalibrated curves it traded with them, and the answer
/// needed a 15 % bar). About 125 s.
#[test]
fn history_in_a_session_from_other_muscles_is_named_in_the_muscle_model_the_data_follow() {
    use brachium::model::ContractionModel;
    let (case, d) = run_session_from(ContractionModel::DeGroote2016, "history", "degroote_history", &DiscoveryOptions::default());
    println!("De Groote history: {} ({:.1} s); validation RMSE {:.3} → {:.3} N m; parameter {:?}", case.answer, case.seconds, case.validation_rmse.0, case.validation_rmse.1, case.parameter);
    assert_eq!(d.muscle_model, Some(ContractionModel::DeGroote2016));
    assert!(d.structure.is_empty(), "structure {:?}", d.structure);
    assert_eq!(case.answer, "history", "De Groote history session answered {}", case.answer);
    assert_eq!(case.parameter_ok, Some(true), "parameter {:?}", case.parameter);
    // Measured 5.914 → 0.958 N m (the model as given, refitted under the
    // chosen model's error weights → De Groote's muscles with history);
    // k_shortening[flexors] −3.03.
    assert!(case.validation_rmse.1 < 0.4 * case.validation_rmse.0, "validation RMSE {:.3} → {:.3} N m", case.validation_rmse.0, case.validation_rmse.1);
}
