//! Speed of the closed loop and of the pieces (criterion). Run with
//! `cargo bench --bench simulation`; figures are reported in the README.
//!
//! - one simulated second of the seven-MTC arm: a free forward run and an
//!   isokinetic trial, with the trapezoidal coupling at 1 ms (first order,
//!   0.07–0.14° against a 0.05 ms reference, see `examples/step_convergence.rs`)
//!   and at the 0.5 ms default, with and without writing a rerun recording;
//!   and with the leapfrog coupling at 5 ms (second order, 0.027–0.11°);
//! - a rerun recording alone, of a 10 s trial moving all the time;
//! - one contraction-model evaluation per call, for every model;
//! - one calibration objective evaluation (seven replayed trials);
//! - start-up: loading the arm26 model, and building its geometry table
//!   (exact paths with the ellipsoid geodesic, every 0.5°).

use criterion::{BatchSize, Criterion, criterion_group, criterion_main};

use brachium::control::Constant;
use brachium::model::ContractionModel;
use brachium::model::Model;
use brachium::muscle::{Contraction, MtcInput, build_contraction};
use brachium::protocol::{Dynamometer, DynamometerSettings, Mode};
use brachium::sim::{SimOptions, Simulation, TrialResult};

fn model() -> Model {
    Model::load(concat!(env!("CARGO_MANIFEST_DIR"), "/models/arm26")).unwrap()
}

fn levels(m: &Model) -> Vec<f64> {
    m.mtcs.iter().map(|x| if x.groups.iter().any(|g| g == "flexors") { 0.6 } else { 0.05 }).collect()
}

/// A fresh trial: the arm at `q0` (rad), in `mode` (free without), the constant excitations of [`levels`].
fn setup<'m>(m: &'m Model, opts: &SimOptions, mode: Option<Mode>, q0: f64) -> (Simulation<'m>, Constant, TrialResult) {
    let mut ctl = Constant { values: levels(m), as_activation: false };
    let dyno = mode.map(|mode| Dynamometer::new(mode, DynamometerSettings::default(), m.coordinates[1].range));
    let sim = Simulation::new(m, opts.clone(), dyno, q0, &mut ctl).unwrap();
    (sim, ctl, TrialResult::new("bench", m.mtcs.iter().map(|x| x.name.clone()).collect()))
}

fn one_second(c: &mut Criterion) {
    let m = model();
    let table = {
        let mut ctl = Constant { values: levels(&m), as_activation: false };
        let sim = Simulation::new(&m, SimOptions::default(), None, 1.0, &mut ctl).unwrap();
        sim.geometry.table.clone()
    };
    let mut g = c.benchmark_group("one simulated second");
    g.sample_size(20);
    for dt in [1e-3, 0.5e-3] {
        let opts = SimOptions { dt, record_every: (0.005 / dt) as usize, table: table.clone(), ..Default::default() };
        g.bench_function(format!("free run, dt {} ms", dt * 1e3), |b| {
            b.iter_batched(|| setup(&m, &opts, None, 1.0), |(mut sim, mut ctl, mut res)| sim.run(1.0, &mut ctl, &mut res), BatchSize::LargeInput)
        });
        let mode = Mode::Isokinetic { from_deg: 20.0, to_deg: 120.0, velocity_dps: 120.0, ramp_s: 0.05, preactivate_s: 0.1, free_when_slower: true };
        g.bench_function(format!("isokinetic 120 °/s, dt {} ms", dt * 1e3), |b| {
            b.iter_batched(|| setup(&m, &opts, Some(mode), 20f64.to_radians()), |(mut sim, mut ctl, mut res)| sim.run(1.0, &mut ctl, &mut res), BatchSize::LargeInput)
        });
        #[cfg(feature = "rerun")]
        g.bench_function(format!("isokinetic 120 °/s with rerun recording, dt {} ms", dt * 1e3), |b| {
            let path = std::env::temp_dir().join("brachium_bench.rrd");
            b.iter_batched(
                || setup(&m, &opts, Some(mode), 20f64.to_radians()),
                |(mut sim, mut ctl, mut res)| {
                    sim.run(1.0, &mut ctl, &mut res);
                    let mut rec = brachium::record::rerun::Recorder::create(&path, true, 100.0).unwrap();
                    rec.log_trial(&m, &res, dt, 0.0).unwrap();
                    rec.finish().unwrap();
                },
                BatchSize::LargeInput,
            )
        });
    }
    // The leapfrog coupling at the 5 ms step that keeps a smooth free
    // movement within 0.1° (`SimOptions::fast`, `examples/step_convergence.rs`).
    let opts = SimOptions { record_every: 1, table: table.clone(), ..SimOptions::fast() };
    g.bench_function("free run, leapfrog, dt 5 ms", |b| b.iter_batched(|| setup(&m, &opts, None, 1.0), |(mut sim, mut ctl, mut res)| sim.run(1.0, &mut ctl, &mut res), BatchSize::LargeInput));
    let mode = Mode::Isokinetic { from_deg: 20.0, to_deg: 120.0, velocity_dps: 120.0, ramp_s: 0.05, preactivate_s: 0.1, free_when_slower: true };
    g.bench_function("isokinetic 120 °/s, leapfrog, dt 5 ms", |b| {
        b.iter_batched(|| setup(&m, &opts, Some(mode), 20f64.to_radians()), |(mut sim, mut ctl, mut res)| sim.run(1.0, &mut ctl, &mut res), BatchSize::LargeInput)
    });
    g.finish();
    // The recording alone (the trial simulated in the setup): a 10 s
    // isokinetic sweep at 10 °/s, the arm moving all the time, so every 3-D
    // frame needs a path update; per simulated second = time / 10, the
    // per-file cost (meshes, blueprint, encoding: about 10 ms) included.
    #[cfg(feature = "rerun")]
    {
        let mut g = c.benchmark_group("rerun recording");
        g.sample_size(20);
        let dt = 1e-3;
        let opts = SimOptions { dt, record_every: (0.005 / dt) as usize, table: table.clone(), ..Default::default() };
        let mode = Mode::Isokinetic { from_deg: 20.0, to_deg: 120.0, velocity_dps: 10.0, ramp_s: 0.05, preactivate_s: 0.1, free_when_slower: true };
        let (mut sim, mut ctl, mut res) = setup(&m, &opts, Some(mode), 20f64.to_radians());
        sim.run(10.0, &mut ctl, &mut res);
        let path = std::env::temp_dir().join("brachium_bench_10s.rrd");
        g.bench_function("10 s isokinetic 10 °/s trial, recording only", |b| {
            b.iter(|| {
                let mut rec = brachium::record::rerun::Recorder::create(&path, true, 100.0).unwrap();
                rec.log_trial(&m, &res, dt, 0.0).unwrap();
                rec.finish().unwrap();
            })
        });
        g.finish();
    }
}

fn mtc_eval(c: &mut Criterion) {
    let m = model();
    let mut mtc = m.mtcs[5].clone(); // BRA
    let mut hof = brachium::model::Hof1981Params::fig11(50.0);
    hof.moment_arm = 0.03;
    hof.reference_length = 0.14;
    hof.reference_angle = 1.5;
    mtc.contraction_params.hof1981 = Some(hof);
    let mut g = c.benchmark_group("MTC evaluation per call");
    for name in ContractionModel::ALL {
        let model: Box<dyn Contraction> = build_contraction(&mtc, name, "bench").unwrap();
        let input = MtcInput { length: 0.14, speed: -0.1, activation: 0.7 };
        let x = model.equilibrium(&input).unwrap();
        g.bench_function(name.name(), |b| b.iter(|| std::hint::black_box(model.evaluate(std::hint::black_box(&input), std::hint::black_box(x)))));
    }
    g.finish();
    // One 4 ms step of each model's own integrator (discovery's replay
    // step), shortening at 0.1 m/s under a rising activation: the implicit
    // stages' Newton iterations included, from the state and slope one
    // step left.
    let mut g = c.benchmark_group("MTC integration step, 4 ms");
    for name in ContractionModel::ALL {
        let model: Box<dyn Contraction> = build_contraction(&mtc, name, "bench").unwrap();
        let (a, b) = (MtcInput { length: 0.14, speed: -0.1, activation: 0.7 }, MtcInput { length: 0.1396, speed: -0.1, activation: 0.72 });
        let x0 = model.equilibrium(&a).unwrap();
        let (mut x1, mut slope) = (x0, None);
        brachium::muscle::contraction::integrate_from(model.as_ref(), &a, &b, 0.004, &mut x1, &mut slope);
        g.bench_function(name.name(), |bench| {
            bench.iter(|| {
                let (mut x, mut s) = (x0, slope);
                std::hint::black_box(brachium::muscle::contraction::integrate_from(model.as_ref(), std::hint::black_box(&a), &b, 0.004, &mut x, &mut s))
            })
        });
    }
    g.finish();
}

fn calibration_objective(c: &mut Criterion) {
    use brachium::fitting::calibration::{CalibrationConfig, Objective, ParameterSet, prepare};
    use brachium::fitting::synthetic::{SyntheticSubject, calibration_session, write_session};
    let m = model();
    let dir = std::env::temp_dir().join("brachium_bench_session");
    let trials: Vec<_> = calibration_session(&m).into_iter().filter(|t| t.name.starts_with("isometric") || t.name.contains("060")).collect();
    let paths = write_session(&m, &SyntheticSubject::default(), &trials, &dir, true).unwrap();
    let trials: Vec<_> = paths.iter().map(|p| brachium::protocol::trial::Trial::load(p, &m).unwrap()).collect();
    let config = CalibrationConfig::default_config();
    let replays = prepare(&m, &trials, config.replay_dt_s).unwrap();
    let params = ParameterSet::new(&m, &config);
    let x = params.start();
    let mut g = c.benchmark_group("calibration");
    g.sample_size(20);
    // A fresh objective per evaluation: the objective keeps each MTC's last
    // replays, and the same point again would be a cache hit.
    g.bench_function("objective over 7 trials (25 s of data, 2 ms replay)", |b| b.iter(|| std::hint::black_box(Objective::new(&m, &params, &replays, true, false).value(&x))));
    // Issue 12's figure: the 30-trial discovery session (the benchmark's clean control, seed 1, ~99 s of trials).
    let none = brachium::fitting::benchmark::hidden_effects(&["none"])[0];
    let subject = brachium::fitting::synthetic::benchmark_subject(&none, none.default_value, 1).unwrap();
    let dir30 = std::env::temp_dir().join(format!("brachium_bench_session30_{}", std::process::id()));
    let paths = write_session(&m, &subject, &brachium::fitting::synthetic::discovery_session(&m, 1), &dir30, true).unwrap();
    let trials: Vec<_> = paths.iter().map(|p| brachium::protocol::trial::Trial::load(p, &m).unwrap()).collect();
    for dt in [0.002, 0.004] {
        let replays = prepare(&m, &trials, dt).unwrap();
        g.bench_function(format!("objective over 30 trials (99 s of data, {} ms replay)", dt * 1e3), |b| b.iter(|| std::hint::black_box(Objective::new(&m, &params, &replays, true, false).value(&x))));
    }
    g.finish();
    let _ = std::fs::remove_dir_all(&dir30);
}

fn start_up(c: &mut Criterion) {
    let m = model();
    let mut g = c.benchmark_group("start-up");
    g.sample_size(10);
    g.bench_function("load models/arm26", |b| b.iter(|| std::hint::black_box(model())));
    let e = m.coordinates.iter().position(|c| c.name.contains("elbow")).unwrap_or(1);
    let q = vec![0.0; m.coordinates.len()];
    g.bench_function("geometry table, elbow range every 0.5°", |b| {
        b.iter(|| std::hint::black_box(brachium::geometry::JointTable::build(&m, &q, e, m.coordinates[e].range, brachium::sim::TABLE_STEP).unwrap()))
    });
    g.finish();
}

criterion_group!(benches, one_second, mtc_eval, calibration_objective, start_up);
criterion_main!(benches);
