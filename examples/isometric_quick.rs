use brachium::control::Constant;
use brachium::model::Model;
use brachium::protocol::{Dynamometer, DynamometerSettings, Mode};
use brachium::sim::{SimOptions, Simulation, TrialResult};
fn main() {
    let m = Model::load("models/arm26").unwrap();
    let values: Vec<f64> = m.mtcs.iter().map(|x| if x.groups.iter().any(|g| g == "flexors") { 1.0 } else { 0.0 }).collect();
    let mut ctl = Constant { values, as_activation: true };
    let dyno = Dynamometer::new(Mode::Isometric { angle_deg: 90.0 }, DynamometerSettings::default(), m.coordinates[1].range);
    let t0 = std::time::Instant::now();
    let mut sim = Simulation::new(&m, SimOptions::default(), Some(dyno), 90f64.to_radians(), &mut ctl).unwrap();
    let t1 = std::time::Instant::now();
    let mut res = TrialResult::new("iso", m.mtcs.iter().map(|x| x.name.clone()).collect());
    sim.run(1.0, &mut ctl, &mut res);
    let t2 = std::time::Instant::now();
    let n = res.len();
    println!("setup {:?}, 1 s simulated in {:?} ({} steps); torque {:.3}", t1 - t0, t2 - t1, sim.steps, res.torque[n - 1]);
}
