//! Trajectory error of the closed loop against its step size, for both
//! couplings of the muscles to rapier's step (`brachium::sim::Coupling`).
//! Each movement runs freely for 1 s under constant excitations from rest;
//! each step size's elbow angle is compared every 10 ms with a 0.05 ms
//! leapfrog reference (every step size divides 10 ms).
//!
//! - `sweep`: flexors 0.2, extensors 0.12 from 30°: the arm sweeps to 111°
//!   without touching the range stops. The trapezoidal coupling is first
//!   order (the error halves with the step), the leapfrog second order (it
//!   quarters) at the same cost per step.
//! - `to the stop`: flexors 0.25, extensors 0.05 from 60°: the arm runs into
//!   the 130° range stop at 0.37 s. The stop's switch caps both at order 1.
//! - `co-contraction`: flexors and extensors 0.15 from 40° at 4 rad/s: a fast
//!   start braked by the muscles.
//! - `changing every 10 ms`: from 0.8 rad, flexors at 0.1 + 0.1 sin 2πt and
//!   extensors at 0.05 + 0.05 cos 1.4πt, held for 10 ms at a time (as the
//!   Gymnasium env's actions are; `python/benchmarks/env_speed.py`).
//!
//! Run: `cargo run --release --example step_convergence`.

use brachium::control::Schedule;
use brachium::model::Model;
use brachium::sim::{Coupling, SimOptions, Simulation, TrialResult};

fn main() -> brachium::Result<()> {
    let m = Model::load("models/arm26")?;
    let flexor: Vec<bool> = m.mtcs.iter().map(|x| x.groups.iter().any(|g| g == "flexors")).collect();
    let levels = |flex: f64, ext: f64| -> Vec<f64> { flexor.iter().map(|f| if *f { flex } else { ext }).collect() };
    let constant = |flex: f64, ext: f64| Schedule { times: vec![0.0], values: vec![levels(flex, ext)], as_activation: false };
    let t = |i: usize| i as f64 * 0.01;
    let changing = Schedule {
        times: (0..100).map(t).collect(),
        values: (0..100).map(|i| levels(0.1 + 0.1 * (2.0 * std::f64::consts::PI * t(i)).sin(), 0.05 + 0.05 * (1.4 * std::f64::consts::PI * t(i)).cos())).collect(),
        as_activation: false,
    };
    let movements = [
        ("sweep", constant(0.2, 0.12), 30.0, 0.0),
        ("to the stop", constant(0.25, 0.05), 60.0, 0.0),
        ("co-contraction", constant(0.15, 0.15), 40.0, 4.0),
        ("changing every 10 ms", changing, 0.8f64.to_degrees(), 0.0),
    ];
    println!("movement,coupling,step_ms,max_angle_error_deg,wall_ms_per_simulated_s");
    for (name, schedule, start_deg, speed) in movements {
        let run = |dt: f64, coupling: Coupling| -> brachium::Result<(TrialResult, f64)> {
            let mut ctl = schedule.clone();
            let opts = SimOptions { dt, coupling, initial_speed: speed, record_every: (0.01 / dt).round() as usize, ..Default::default() };
            let mut sim = Simulation::new(&m, opts, None, f64::to_radians(start_deg), &mut ctl)?;
            let mut res = TrialResult::new("free", m.mtcs.iter().map(|x| x.name.clone()).collect());
            let t0 = std::time::Instant::now();
            sim.run(1.0, &mut ctl, &mut res);
            Ok((res, t0.elapsed().as_secs_f64()))
        };
        let (reference, _) = run(0.05e-3, Coupling::Leapfrog)?;
        for coupling in [Coupling::Trapezoidal, Coupling::Leapfrog] {
            for dt in [0.25e-3, 0.5e-3, 1e-3, 2e-3, 2.5e-3, 5e-3, 10e-3] {
                let (r, wall) = run(dt, coupling)?;
                let worst = r.elbow.iter().zip(&reference.elbow).map(|(a, b)| (a - b).abs().to_degrees()).fold(0.0, f64::max);
                println!("{name},{coupling:?},{:.2},{worst:.4},{:.2}", dt * 1e3, wall * 1e3);
            }
        }
    }
    Ok(())
}
