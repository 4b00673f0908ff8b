//! Trajectory error of the closed loop against its step size: the forearm,
//! flexors excited at 0.25 and extensors at 0.05 from rest at 60°, moves
//! freely for 1 s; each step size's elbow angle is compared every 10 ms with
//! a 0.05 ms reference. The coupling is explicit and partitioned (muscles,
//! then rapier's symplectic Euler), first order: the error halves with the
//! step. rapier substeps do not help: the muscle forces are held over the
//! substeps (a zero-order hold), which costs accuracy (the 2 ms rows).
//! Run: `cargo run --release --example step_convergence`.

use brachium::control::Constant;
use brachium::model::Model;
use brachium::sim::{SimOptions, Simulation, TrialResult};

fn main() -> brachium::Result<()> {
    let m = Model::load("models/arm26")?;
    let run = |dt: f64, substeps: usize| -> brachium::Result<(TrialResult, f64)> {
        let values: Vec<f64> = m.mtcs.iter().map(|x| if x.groups.iter().any(|g| g == "flexors") { 0.25 } else { 0.05 }).collect();
        let mut ctl = Constant { values, as_activation: false };
        let mut sim = Simulation::new(&m, SimOptions { dt, substeps, ..Default::default() }, None, 60f64.to_radians(), &mut ctl)?;
        let mut res = TrialResult::new("free", m.mtcs.iter().map(|x| x.name.clone()).collect());
        let t0 = std::time::Instant::now();
        sim.run(1.0, &mut ctl, &mut res);
        Ok((res, t0.elapsed().as_secs_f64()))
    };
    let (reference, _) = run(0.05e-3, 1)?;
    let at = |r: &TrialResult, t: f64| r.elbow[r.time.iter().position(|x| *x >= t - 1e-12).unwrap_or(r.len() - 1)];
    println!("step_ms,rapier_substeps,max_angle_error_deg,wall_ms_per_simulated_s");
    for (dt, sub) in [(0.25e-3, 1), (0.5e-3, 1), (1e-3, 1), (1.25e-3, 1), (2e-3, 1), (2e-3, 2), (2e-3, 4), (4e-3, 1), (4e-3, 4)] {
        let (r, wall) = run(dt, sub)?;
        let worst = (1..=100).map(|k| (at(&r, k as f64 * 0.01) - at(&reference, k as f64 * 0.01)).abs().to_degrees()).fold(0.0, f64::max);
        println!("{:.2},{sub},{worst:.4},{:.2}", dt * 1e3, wall * 1e3);
    }
    Ok(())
}
