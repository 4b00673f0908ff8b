//! The two couplings of the muscles to rapier's step (`brachium::sim::Coupling`):
//! their convergence order on a free movement (the expected orders are the
//! schemes' own: 1 for the explicit partitioned step, 2 for Störmer–Verlet,
//! Hairer, Lubich & Wanner 2003), the leapfrog's error at the 5 ms step it
//! is offered at, and dynamometer trials run with it against the trapezoidal
//! coupling at the 0.5 ms default.

mod common;
use common::root;

use brachium::control::{Constant, Schedule};
use brachium::model::Model;
use brachium::protocol::{Dynamometer, DynamometerSettings, Mode};
use brachium::sim::{Coupling, SimOptions, Simulation, TrialResult};

fn arm26() -> Model {
    Model::load(root("models/arm26")).unwrap()
}

/// Flexors excited at `flex`, the others at `ext`.
fn levels(m: &Model, flex: f64, ext: f64) -> Vec<f64> {
    m.mtcs.iter().map(|x| if x.groups.iter().any(|g| g == "flexors") { flex } else { ext }).collect()
}

/// The elbow angle (rad) every 10 ms over 1 s of a free movement from 30° at
/// rest, flexors at 0.2 and extensors at 0.12 (it sweeps 30° → 111° without
/// touching the range stops, whose switch would cap any scheme at order 1).
fn free_movement(m: &Model, dt: f64, coupling: Coupling) -> Vec<f64> {
    free_movement_on(m, dt, coupling, None)
}

/// The same movement, on a dynamometer in `mode` if given (the machine's
/// lever and stops instead of the plant's).
fn free_movement_on(m: &Model, dt: f64, coupling: Coupling, mode: Option<Mode>) -> Vec<f64> {
    let mut ctl = Constant { values: levels(m, 0.2, 0.12), as_activation: false };
    let opts = SimOptions { dt, coupling, record_every: (0.01 / dt).round() as usize, ..Default::default() };
    let dyno = mode.map(|mode| Dynamometer::new(mode, DynamometerSettings::default(), m.coordinates[1].range));
    let mut sim = Simulation::new(m, opts, dyno, 30f64.to_radians(), &mut ctl).unwrap();
    let mut res = TrialResult::new("free", m.mtcs.iter().map(|x| x.name.clone()).collect());
    sim.run(1.0, &mut ctl, &mut res);
    assert_eq!(res.len(), 101);
    res.elbow
}

fn max_error_deg(a: &[f64], b: &[f64]) -> f64 {
    a.iter().zip(b).map(|(x, y)| (x - y).abs().to_degrees()).fold(0.0, f64::max)
}

#[test]
fn leapfrog_is_second_order_and_trapezoidal_first() {
    let m = arm26();
    let reference = free_movement(&m, 0.0625e-3, Coupling::Leapfrog);
    let steps = [0.5e-3, 1e-3, 2e-3];
    for (coupling, order) in [(Coupling::Trapezoidal, 1.0), (Coupling::Leapfrog, 2.0)] {
        let errors: Vec<f64> = steps.iter().map(|dt| max_error_deg(&free_movement(&m, *dt, coupling), &reference)).collect();
        let slopes: Vec<f64> = errors.windows(2).map(|e| (e[1] / e[0]).log2()).collect();
        println!("{coupling:?}: max error {errors:.5?}° at {steps:?} s, observed orders {slopes:.3?}");
        for s in slopes {
            assert!((s - order).abs() < 0.15, "{coupling:?}: observed order {s:.3}, expected {order}");
        }
    }
    // The step the leapfrog is offered at (`SimOptions::fast`) keeps 0.1°.
    let fast = max_error_deg(&free_movement(&m, SimOptions::fast().dt, Coupling::Leapfrog), &reference);
    println!("leapfrog at {} ms: {fast:.4}°", SimOptions::fast().dt * 1e3);
    assert!(fast < 0.1, "{fast}");
    // On a dynamometer in free mode (as the Python `Simulation` runs a free
    // arm) the first step's half kick includes the machine's torque: still second order.
    let on_machine = |dt: f64| free_movement_on(&m, dt, Coupling::Leapfrog, Some(Mode::Free));
    let machine_reference = on_machine(0.0625e-3);
    let (e1, e2) = (max_error_deg(&on_machine(1e-3), &machine_reference), max_error_deg(&on_machine(2e-3), &machine_reference));
    println!("on the machine in free mode: {e1:.5}° at 1 ms, {e2:.5}° at 2 ms, order {:.3}", (e2 / e1).log2());
    assert!(((e2 / e1).log2() - 2.0).abs() < 0.15);
    // The same inputs give the same bytes.
    let again = free_movement(&m, 5e-3, Coupling::Leapfrog);
    assert_eq!(again.iter().map(|x| x.to_bits()).collect::<Vec<_>>(), free_movement(&m, 5e-3, Coupling::Leapfrog).iter().map(|x| x.to_bits()).collect::<Vec<_>>());
}

/// The elbow angle every 10 ms over 1 s from 30°, excitations switching at
/// 0.2 and 0.5 s (step boundaries of every step size used).
fn switching_movement(m: &Model, dt: f64, coupling: Coupling) -> Vec<f64> {
    let mut ctl = Schedule { times: vec![0.0, 0.2, 0.5], values: vec![levels(m, 0.25, 0.12), levels(m, 0.08, 0.12), levels(m, 0.2, 0.05)], as_activation: false };
    let opts = SimOptions { dt, coupling, record_every: (0.01 / dt).round() as usize, ..Default::default() };
    let mut sim = Simulation::new(m, opts, None, 30f64.to_radians(), &mut ctl).unwrap();
    let mut res = TrialResult::new("switching", m.mtcs.iter().map(|x| x.name.clone()).collect());
    sim.run(1.0, &mut ctl, &mut res);
    res.elbow
}

#[test]
fn excitations_switching_at_step_boundaries_keep_the_leapfrog_second_order() {
    // The leapfrog holds each step's excitation over it (a zero-order hold);
    // the trapezoidal coupling ramps it in from the last step's value over one
    // step, which is first order whatever the coupling.
    let m = arm26();
    let reference = switching_movement(&m, 0.0625e-3, Coupling::Leapfrog);
    let span = reference.iter().fold(f64::NEG_INFINITY, |a, b| a.max(*b)) - reference.iter().fold(f64::INFINITY, |a, b| a.min(*b));
    assert!(span.to_degrees() > 30.0, "the movement spans {:.1}°", span.to_degrees());
    for (coupling, order) in [(Coupling::Trapezoidal, 1.0), (Coupling::Leapfrog, 2.0)] {
        let errors: Vec<f64> = [0.5e-3, 1e-3, 2e-3].iter().map(|dt| max_error_deg(&switching_movement(&m, *dt, coupling), &reference)).collect();
        let slopes: Vec<f64> = errors.windows(2).map(|e| (e[1] / e[0]).log2()).collect();
        println!("{coupling:?}, switching excitations: max error {errors:.5?}°, observed orders {slopes:.3?}");
        for s in slopes {
            assert!((s - order).abs() < 0.2, "{coupling:?}: observed order {s:.3}, expected {order}");
        }
    }
    let fast = max_error_deg(&switching_movement(&m, 5e-3, Coupling::Leapfrog), &reference);
    println!("leapfrog at 5 ms, switching excitations: {fast:.4}°");
    assert!(fast < 0.1, "{fast}");
}

/// The dynamometer torque (N m) every 10 ms and the elbow angles of a trial.
fn dynamometer_trial(m: &Model, mode: Mode, start_deg: f64, duration: f64, dt: f64, coupling: Coupling) -> (Vec<f64>, Vec<f64>, Vec<f64>) {
    let mut ctl = Constant { values: levels(m, 1.0, 0.02), as_activation: false };
    let dyno = Dynamometer::new(mode, DynamometerSettings::default(), m.coordinates[1].range);
    let opts = SimOptions { dt, coupling, record_every: (0.01 / dt).round() as usize, ..Default::default() };
    let mut sim = Simulation::new(m, opts, Some(dyno), start_deg.to_radians(), &mut ctl).unwrap();
    let mut res = TrialResult::new("dyno", m.mtcs.iter().map(|x| x.name.clone()).collect());
    sim.run(duration, &mut ctl, &mut res);
    (res.torque, res.elbow, res.elbow_velocity)
}

#[test]
fn leapfrog_dynamometer_trials_agree_with_the_trapezoidal_default() {
    let m = arm26();
    // Isometric at 70°, full excitation: the held angle exactly, the torque
    // recorded with the forces it balances (computed at the step's end).
    let iso = Mode::Isometric { angle_deg: 70.0 };
    let (t_ref, _, _) = dynamometer_trial(&m, iso, 70.0, 0.6, 0.5e-3, Coupling::Trapezoidal);
    let (t_lf, q_lf, w_lf) = dynamometer_trial(&m, iso, 70.0, 0.6, 5e-3, Coupling::Leapfrog);
    assert!(q_lf.iter().all(|q| (q.to_degrees() - 70.0).abs() < 1e-9) && w_lf.iter().all(|w| w.abs() < 1e-9));
    let end = |t: &[f64]| t[t.len() - 1];
    let rel = (end(&t_lf) - end(&t_ref)).abs() / end(&t_ref).abs();
    println!("isometric 70°: {:.4} N m (leapfrog, 5 ms) vs {:.4} N m (trapezoidal, 0.5 ms), {:.2e} relative", end(&t_lf), end(&t_ref), rel);
    assert!(rel < 1e-3, "{rel}");
    // Driven isokinetic 120 °/s: the set speed exactly, the torque curve close.
    let isok = Mode::Isokinetic { from_deg: 20.0, to_deg: 120.0, velocity_dps: 120.0, ramp_s: 0.0, preactivate_s: 0.2, free_when_slower: false };
    let (t_ref, _, _) = dynamometer_trial(&m, isok, 20.0, 1.2, 0.5e-3, Coupling::Trapezoidal);
    let (t_lf, _, w_lf) = dynamometer_trial(&m, isok, 20.0, 1.2, 5e-3, Coupling::Leapfrog);
    assert!(w_lf[30..90].iter().all(|w| (w.to_degrees() - 120.0).abs() < 1e-9), "speed off the set value");
    let peak = t_ref.iter().fold(0.0f64, |a, b| a.max(b.abs()));
    let rms = (t_ref[25..95].iter().zip(&t_lf[25..95]).map(|(a, b)| (a - b).powi(2)).sum::<f64>() / 70.0).sqrt();
    println!("isokinetic 120 °/s: RMS difference {rms:.4} N m over the sweep ({:.3} % of the {peak:.2} N m peak)", 100.0 * rms / peak);
    assert!(rms / peak < 0.01, "{rms}");
}

#[test]
fn a_protocol_file_chooses_the_coupling_and_a_wrong_name_is_refused() {
    use brachium::protocol::files::ProtocolFile;
    let text = std::fs::read_to_string(root("models/protocols/biodex_modes.toml")).unwrap().replace("model = \"../arm26\"", &format!("model = {:?}", root("models/arm26").display().to_string()));
    let dir = std::env::temp_dir().join(format!("brachium_coupling_{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let (default, leapfrog, wrong) = (dir.join("default.toml"), dir.join("leapfrog.toml"), dir.join("wrong.toml"));
    std::fs::write(&default, &text).unwrap();
    std::fs::write(&leapfrog, text.replace("# coupling = \"leapfrog\"", "coupling = \"leapfrog\"")).unwrap();
    std::fs::write(&wrong, text.replace("# coupling = \"leapfrog\"", "coupling = \"verlet\"")).unwrap();
    let p = ProtocolFile::load(&default).unwrap();
    assert_eq!(brachium::session::sim_options(&p.sim, 0.0).coupling, Coupling::Trapezoidal);
    let p = ProtocolFile::load(&leapfrog).unwrap();
    assert_eq!(brachium::session::sim_options(&p.sim, 0.0).coupling, Coupling::Leapfrog);
    let e = ProtocolFile::load(&wrong).unwrap_err().to_string();
    println!("{e}");
    assert!(e.contains("wrong.toml") && e.contains("coupling") && e.contains("leapfrog"), "{e}");
    std::fs::remove_dir_all(&dir).unwrap();
}
