//! A controller holding the forearm at 90° against gravity with
//! co-contraction: excitations from state through the `Controller` trait, the
//! loop closed through the rapier arm (no dynamometer, shoulder locked at 0).
//! A PD law on the elbow angle drives flexors and extensors around a common
//! co-contraction level, and a gravity feed-forward from the hinge model sets
//! the flexor bias; an integral term removes what the feed-forward misses.
//! Run: `cargo run --release --example hold_against_gravity`.

use brachium::control::{Controller, Observation};
use brachium::model::Model;
use brachium::sim::{SimOptions, Simulation, TrialResult};

struct Hold {
    target: f64,
    kp: f64,
    kd: f64,
    ki: f64,
    integral: f64,
    last_t: f64,
    co_contraction: f64,
    flexor: Vec<bool>,
    /// Excitation per N m of flexion demand (rough inverse of the flexors' strength).
    gain: f64,
    gravity: Box<dyn Fn(f64) -> f64>,
}

impl Controller for Hold {
    fn excitations(&mut self, obs: &Observation, out: &mut [f64]) {
        let (q, w) = (obs.q[obs.elbow], obs.qdot[obs.elbow]);
        self.integral += (self.target - q) * (obs.t - self.last_t);
        self.last_t = obs.t;
        // Demand (N m of flexion): PID plus the torque that holds the forearm's weight.
        let demand = self.kp * (self.target - q) + self.ki * self.integral - self.kd * w - (self.gravity)(q);
        for (k, u) in out.iter_mut().enumerate() {
            let share = if self.flexor[k] { demand.max(0.0) } else { (-demand).max(0.0) };
            *u = (self.co_contraction + self.gain * share).clamp(0.0, 1.0);
        }
    }
}

fn main() -> brachium::Result<()> {
    let m = Model::load("models/arm26")?;
    let flexor: Vec<bool> = m.mtcs.iter().map(|x| x.groups.iter().any(|g| g == "flexors")).collect();
    // Hinge dynamics of the forearm for the feed-forward.
    let mut probe = brachium::control::Constant { values: vec![0.0; m.mtcs.len()], as_activation: true };
    let hinge = Simulation::new(&m, SimOptions::default(), None, 1.0, &mut probe)?.hinge().cloned().expect("elbow hinge");
    let mut ctl = Hold {
        target: 90f64.to_radians(),
        kp: 60.0,
        kd: 6.0,
        ki: 300.0,
        integral: 0.0,
        last_t: 0.0,
        co_contraction: 0.1,
        flexor,
        gain: 1.0 / 60.0,
        gravity: Box::new(move |q| hinge.gravity_torque(q)),
    };
    let mut sim = Simulation::new(&m, SimOptions::default(), None, 60f64.to_radians(), &mut ctl)?;
    let mut res = TrialResult::new("hold", m.mtcs.iter().map(|x| x.name.clone()).collect());
    sim.run(3.0, &mut ctl, &mut res);
    let n = res.len();
    let last: Vec<f64> = res.elbow[n * 2 / 3..].iter().map(|q| q.to_degrees()).collect();
    let mean = last.iter().sum::<f64>() / last.len() as f64;
    let spread = last.iter().cloned().fold(f64::MIN, f64::max) - last.iter().cloned().fold(f64::MAX, f64::min);
    println!("held at {mean:.2}° (target 90°), spread {spread:.3}° over the last second");
    for (k, name) in res.mtc_names.iter().enumerate() {
        let a = res.mtc_column(&res.activation, k);
        println!("  {name:<9} activation {:.3}", a[n - 1]);
    }
    Ok(())
}
