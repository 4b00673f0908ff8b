//! Speed of discovery (criterion): `brachium discover` on a 30-trial
//! synthetic session (the benchmark's clean control, seed 1: ~99 s of
//! trials, 1 kHz raw EMG), its EMG re-processed with `sanger2007` as the
//! CLI does. Issue 9's goal is < 60 s on this 2-core machine. Run with
//! `cargo bench --bench discovery` (ten samples: about ten minutes); the
//! figures are reported in the README.

use criterion::{Criterion, criterion_group, criterion_main};

use brachium::fitting::benchmark::hidden_effects;
use brachium::fitting::calibration::CalibrationConfig;
use brachium::fitting::discovery::{DiscoveryOptions, discover};
use brachium::fitting::synthetic::{benchmark_subject, discovery_session, write_session};
use brachium::model::Model;
use brachium::protocol::trial::Trial;

fn discovery(c: &mut Criterion) {
    let m = Model::load(concat!(env!("CARGO_MANIFEST_DIR"), "/models/arm26")).unwrap();
    let dir = std::env::temp_dir().join(format!("brachium_bench_discovery_{}", std::process::id()));
    let none = hidden_effects(&["none"])[0];
    let subject = benchmark_subject(&none, none.default_value, 1).unwrap();
    let paths = write_session(&m, &subject, &discovery_session(&m, 1), &dir, true).unwrap();
    let options = DiscoveryOptions::default();
    // Loaded with discovery's chain, as `brachium discover` loads them: discover has nothing to re-process.
    let trials: Vec<Trial> = paths.iter().map(|p| Trial::load_with_chain(p, &m, options.envelope).unwrap()).collect();
    let config = CalibrationConfig::default_config();
    let mut g = c.benchmark_group("discovery");
    g.sample_size(10);
    g.measurement_time(std::time::Duration::from_secs(400));
    g.bench_function("discover, 30 trials (99 s of data), clean control", |b| b.iter(|| std::hint::black_box(discover(&m, &trials, &config, &options, &|_| {}).unwrap())));
    g.finish();
    let _ = std::fs::remove_dir_all(&dir);
}

criterion_group!(benches, discovery);
criterion_main!(benches);
