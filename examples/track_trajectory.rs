//! A controller tracking an elbow trajectory, 70° ± 30° at 0.5 Hz, with a PD
//! law plus gravity and inertia feed-forward mapped onto flexor and extensor
//! excitations; closed loop through the rapier arm. Prints the RMS and worst
//! tracking error. Run: `cargo run --release --example track_trajectory`.

use brachium::control::{Controller, Observation};
use brachium::model::Model;
use brachium::sim::{SimOptions, Simulation, TrialResult};

fn reference(t: f64) -> (f64, f64, f64) {
    let w = 2.0 * std::f64::consts::PI * 0.5;
    let (c, a) = (70f64.to_radians(), 30f64.to_radians());
    (c + a * (w * t).sin(), a * w * (w * t).cos(), -a * w * w * (w * t).sin())
}

struct Track {
    flexor: Vec<bool>,
    inertia: f64,
    gravity: Box<dyn Fn(f64) -> f64>,
}

impl Controller for Track {
    fn excitations(&mut self, obs: &Observation, out: &mut [f64]) {
        let (q, w) = (obs.q[obs.elbow], obs.qdot[obs.elbow]);
        // Excitation leads the torque by the activation and contraction lag: aim 40 ms ahead.
        let (r, rd, rdd) = reference(obs.t + 0.04);
        let demand = 80.0 * (r - q) + 8.0 * (rd - w) + self.inertia * rdd - (self.gravity)(q);
        for (k, u) in out.iter_mut().enumerate() {
            let share = if self.flexor[k] { demand.max(0.0) } else { (-demand).max(0.0) };
            *u = (0.05 + share / 60.0).clamp(0.0, 1.0);
        }
    }
}

fn main() -> brachium::Result<()> {
    let m = Model::load("models/arm26")?;
    let flexor = m.mtcs.iter().map(|x| x.groups.iter().any(|g| g == "flexors")).collect();
    let mut probe = brachium::control::Constant { values: vec![0.0; m.mtcs.len()], as_activation: true };
    let hinge = Simulation::new(&m, SimOptions::default(), None, 1.0, &mut probe)?.hinge().cloned().expect("elbow hinge");
    let inertia = hinge.inertia;
    let mut ctl = Track { flexor, inertia, gravity: Box::new(move |q| hinge.gravity_torque(q)) };
    let mut sim = Simulation::new(&m, SimOptions::default(), None, reference(0.0).0, &mut ctl)?;
    let mut res = TrialResult::new("track", m.mtcs.iter().map(|x| x.name.clone()).collect());
    sim.run(4.0, &mut ctl, &mut res);
    let errs: Vec<f64> = res.time.iter().zip(&res.elbow).filter(|(t, _)| **t > 1.0).map(|(t, q)| (q - reference(*t).0).to_degrees()).collect();
    let rms = (errs.iter().map(|e| e * e).sum::<f64>() / errs.len() as f64).sqrt();
    let worst = errs.iter().fold(0.0f64, |m, e| m.max(e.abs()));
    println!("tracking 70° ± 30° at 0.5 Hz: RMS error {rms:.2}°, worst {worst:.2}° (after the first second)");
    Ok(())
}
