//! Calibration in miniature: a synthetic session (three isometric trials of a
//! subject 20 % stronger in flexion and 15 % weaker in extension than the
//! model) and a calibration of the two strengths only. The full recovery of
//! seed 003's parameter set is `brachium synth-session` + `brachium calibrate`
//! (about 45 s). Run: `cargo run --release --example calibrate_synthetic`.

use brachium::fitting::calibration::{CalibrationConfig, ParameterSpec, calibrate};
use brachium::fitting::synthetic::{SyntheticSubject, calibration_session, write_session};
use brachium::model::{BuchananParams, Model};
use brachium::protocol::trial::Trial;

fn main() -> brachium::Result<()> {
    let m = Model::load("models/arm26")?;
    let subject =
        SyntheticSubject { strength_flexors: 1.2, strength_extensors: 0.85, tendon_slack_flexors: 1.0, tendon_slack_extensors: 1.0, buchanan: BuchananParams::default(), ..Default::default() };
    let dir = std::env::temp_dir().join("brachium_example_session");
    let trials: Vec<_> = calibration_session(&m).into_iter().filter(|t| ["isometric_045", "isometric_070", "isometric_095"].contains(&t.name.as_str())).collect();
    let paths = write_session(&m, &subject, &trials, &dir, true)?;
    let trials: Vec<Trial> = paths.iter().map(|p| Trial::load(p, &m)).collect::<brachium::Result<_>>()?;
    let mut config = CalibrationConfig::default_config();
    config.calibrate = vec!["isometric*".into()];
    config.validate = vec![];
    config.parameters = ["flexors", "extensors"]
        .iter()
        .map(|g| ParameterSpec { name: brachium::fitting::calibration::Parameter::Strength, group: g.to_string(), range: [0.5, 2.5], relative: true, start: None, fixed: false })
        .collect();
    config.annealing.max_evals = 60;
    let r = calibrate(&m, &trials, &config, &|_, _| {})?;
    for e in &r.estimates {
        println!("{}: {:.4} ± {:.4} (true {})", e.label, e.value, e.std_error.unwrap_or(f64::NAN), if e.label.contains("flexors") { 1.2 } else { 0.85 });
    }
    Ok(())
}
