//! The discrepancy workflow on a subject whose muscles show force depression
//! after shortening (the `history` effect, K = −3 m⁻¹ for shortening work, as
//! Kosterina et al. 2012 found for mouse soleus) that the model lacks: the
//! baseline calibration leaves a residual, the residual signature names
//! `history` (not fatigue, not potentiation), and adding it closes the gap to
//! the noise on held-out trials.

mod common;
use common::root;

use brachium::fitting::calibration::CalibrationConfig;
use brachium::fitting::discovery::{discover, markdown};
use brachium::fitting::synthetic::{calibration_session, write_session, SyntheticSubject};
use brachium::model::{EffectsConfig, HistoryParams, Model};
use brachium::protocol::trial::Trial;

#[test]
fn discovery_names_the_missing_history_effect() {
    let model = Model::load(root("models/arm26")).unwrap();
    let history = HistoryParams { k_shortening: -3.0, k_stretch: 0.0, tau_shortening_s: None, tau_stretch_s: None, ignore_stretch_after_shortening: false };
    let subject = SyntheticSubject { effects: EffectsConfig { history: Some(history), ..Default::default() }, seed: 11, ..Default::default() };
    let dir = std::env::temp_dir().join(format!("brachium_discovery_{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    let paths = write_session(&model, &subject, &calibration_session(&model), &dir, false).unwrap();
    let trials: Vec<Trial> = paths.iter().map(|p| Trial::load(p, &model).unwrap()).collect();
    let t0 = std::time::Instant::now();
    let d = discover(&model, &trials, &CalibrationConfig::default_config(), &|s| eprintln!("discovery: {s}")).unwrap();
    println!("{}", markdown(&d));
    println!("discovery took {:.1} s", t0.elapsed().as_secs_f64());
    assert_eq!(d.missing.as_deref(), Some("history"));
    assert_eq!(d.signatures[0].effect, "history");
    let t = d.tests.iter().find(|t| t.effect == "history").unwrap();
    assert!(t.validation_rmse.1 < 1.2 * subject.torque_noise_nm, "validation RMSE with history {}", t.validation_rmse.1);
    assert!(t.validation_rmse.0 > 1.5 * t.validation_rmse.1, "the gap did not shrink: {:?}", t.validation_rmse);
    for (label, v) in &t.parameters {
        if label.starts_with("history.k_shortening") {
            assert!((v + 3.0).abs() < 0.6, "{label} = {v}, true −3");
        }
    }
    let _ = std::fs::remove_dir_all(&dir);
}
