//! Net MTC torque of the closed loop against OpenSim 4.6 (fixtures from
//! `tools/opensim/closed_loop_fixtures.py`): arm26's six Thelen 2003 MTCs
//! (brachioradialis excluded), shoulder at 0, OpenSim's activation dynamics;
//! and free forearm movements from `tools/opensim/free_movement_fixtures.py`.

mod common;
use common::root;

use brachium::control::Constant;
use brachium::model::Model;
use brachium::protocol::{DynamometerSettings, Mode};
use brachium::session;
use brachium::sim::SimOptions;

fn opts() -> SimOptions {
    SimOptions { muscle_model: Some(brachium::model::ContractionModel::Thelen2003), exclude: vec!["BRD".into()], ..Default::default() }
}

#[test]
fn isometric_torque_within_two_percent_of_opensim() {
    let m = Model::load(root("models/arm26")).unwrap();
    let text = std::fs::read_to_string(root("tests/fixtures/opensim/isometric_torque.csv")).unwrap();
    let mut worst: f64 = 0.0;
    for line in text.lines().filter(|l| !l.starts_with('#')).skip(1) {
        let c: Vec<&str> = line.split(',').collect();
        let (group, deg, reference): (&str, f64, f64) = (c[0], c[1].parse().unwrap(), c[2].parse().unwrap());
        let values = session::levels(&m, &format!("{group}=1"), 0.0).unwrap();
        let rows = session::isometric(&m, &[deg.to_radians()], &values, false, 0.05, &opts(), DynamometerSettings::default()).unwrap();
        let rel = (rows[0].mtc_torque - reference).abs() / reference.abs();
        println!("{group:9} {deg:5.0}°: {:9.4} N m vs OpenSim {reference:9.4} ({:.3} %)", rows[0].mtc_torque, 100.0 * rel);
        worst = worst.max(rel);
        assert!(rel <= 0.02, "{group} at {deg}°: {rel}");
    }
    println!("isometric: worst {:.3} %", 100.0 * worst);
}

#[test]
fn isokinetic_torque_traces_within_three_percent_rms_of_opensim() {
    let m = Model::load(root("models/arm26")).unwrap();
    let text = std::fs::read_to_string(root("tests/fixtures/opensim/isokinetic_torque.csv")).unwrap();
    let rows: Vec<Vec<String>> = text.lines().filter(|l| !l.starts_with('#')).skip(1).map(|l| l.split(',').map(String::from).collect()).collect();
    for v in [60.0, 120.0, 180.0] {
        for (dir, group, from, to) in [("flexion", "flexors", 10.0_f64, 130.0_f64), ("extension", "extensors", 130.0, 10.0)] {
            let reference: Vec<(f64, f64)> = rows.iter().filter(|r| r[0].parse::<f64>().unwrap() == v && r[1] == dir).map(|r| (r[3].parse().unwrap(), r[5].parse().unwrap())).collect();
            let duration: f64 = (to - from).abs() / v;
            let mut o = opts();
            o.initial_speed = (to - from).signum() * v.to_radians();
            let mut ctl = Constant { values: session::levels(&m, &format!("{group}=1"), 0.0).unwrap(), as_activation: false };
            let mode = Mode::Isokinetic { from_deg: from, to_deg: to, velocity_dps: v, ramp_s: 0.0, preactivate_s: 0.0, free_when_slower: false };
            let res = session::trial(&m, "isokinetic", mode, DynamometerSettings::default(), duration, &o, &mut ctl).unwrap();
            let (mut se, mut sr) = (0.0, 0.0);
            for (t, tr) in &reference {
                let k = res.time.iter().position(|x| (x - t).abs() < 1e-9).unwrap_or_else(|| panic!("no sample at {t}"));
                se += (res.mtc_torque[k] - tr).powi(2);
                sr += tr * tr;
            }
            let rms = (se / sr).sqrt();
            println!("isokinetic {v:3.0}°/s {dir:9}: RMS difference {:.3} % of OpenSim's RMS torque ({} samples)", 100.0 * rms, reference.len());
            assert!(rms <= 0.03, "{v} {dir}: {rms}");
        }
    }
}

#[test]
fn free_movements_follow_opensim_with_both_couplings() {
    // OpenSim 4.6's forward simulations of the released forearm under
    // constant excitations (tools/opensim/free_movement_fixtures.py, RK-Merson
    // 1e-8), against the trapezoidal coupling at its 0.5 ms default and the
    // leapfrog at 5 ms (`SimOptions::fast`).
    use brachium::sim::{Coupling, Simulation, TrialResult};
    let m = Model::load(root("models/arm26")).unwrap();
    let text = std::fs::read_to_string(root("tests/fixtures/opensim/free_movement.csv")).unwrap();
    let rows: Vec<Vec<String>> = text.lines().filter(|l| !l.starts_with('#')).skip(1).map(|l| l.split(',').map(String::from).collect()).collect();
    for movement in ["sweep", "co-contraction"] {
        let ours: Vec<&Vec<String>> = rows.iter().filter(|r| r[0] == movement).collect();
        let (flex, ext): (f64, f64) = (ours[0][1].parse().unwrap(), ours[0][2].parse().unwrap());
        let reference: Vec<f64> = ours.iter().map(|r| r[4].parse().unwrap()).collect();
        let excursion = reference.iter().fold(f64::NEG_INFINITY, |a, b| a.max(*b)) - reference.iter().fold(f64::INFINITY, |a, b| a.min(*b));
        for (coupling, dt) in [(Coupling::Trapezoidal, 0.5e-3), (Coupling::Leapfrog, 5e-3)] {
            let values: Vec<f64> = m.mtcs.iter().map(|x| if x.groups.iter().any(|g| g == "flexors") { flex } else { ext }).collect();
            let mut ctl = Constant { values, as_activation: false };
            let o = SimOptions { dt, coupling, record_every: (0.01 / dt).round() as usize, ..opts() };
            let mut sim = Simulation::new(&m, o, None, reference[0], &mut ctl).unwrap();
            let mut res = TrialResult::new(movement, m.mtcs.iter().map(|x| x.name.clone()).collect());
            sim.run(1.0, &mut ctl, &mut res);
            let worst = res.elbow.iter().zip(&reference).map(|(a, b)| (a - b).abs().to_degrees()).fold(0.0, f64::max);
            println!("{movement:15} {coupling:?} at {} ms: max |Δ elbow| {worst:.4}° over a {:.1}° movement", dt * 1e3, excursion.to_degrees());
            assert!(worst < 0.1, "{movement}, {coupling:?}: {worst}°");
        }
    }
}
