//! The discovery benchmark, in full: every hidden effect and control ×
//! seeds, each session written as trial files and discovered blind; prints
//! each case, the confusion matrix, parameter errors, the held-out gap closed
//! and timings. `cargo run --release --example discovery_benchmark -- [SEEDS] [EFFECT …]`
//! (SEEDS: N for seeds 1–N, or FIRST:LAST; default: seeds 1–3, every effect and control). `BRACHIUM_ENVELOPE=trial`
//! (or a chain preset) sets discovery's EMG amplitude estimate (default `sanger2007`);
//! `BRACHIUM_UNWEIGHTED=1` fits without the torque error model (`discover --unweighted`);
//! `BRACHIUM_REFINE_TOLERANCE` sets [`DiscoveryOptions::refine_tolerance`];
//! `BRACHIUM_TRUTH_MUSCLE=degroote2016` (any contraction model) generates the
//! sessions with other true muscles than the fitted model's (a session from
//! "another simulator"); `BRACHIUM_PROGRESS=1` prints discovery's progress,
//! each line with the seconds since the session's discovery began.

use brachium::fitting::benchmark::{Case, confusion_matrix, gap_closed, hidden_effects, oracle_rmse, run_case};
use brachium::fitting::discovery::{DiscoveryOptions, mean_rmse};
use brachium::model::Model;

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let args: Vec<String> = std::env::args().skip(1).collect();
    // SEEDS: N (seeds 1..=N) or FIRST:LAST.
    let seeds: std::ops::RangeInclusive<u64> = match args.first().map(|s| s.split_once(':')) {
        Some(Some((a, b))) => a.parse().unwrap_or(1)..=b.parse().unwrap_or(3),
        _ => 1..=args.first().and_then(|s| s.parse().ok()).unwrap_or(3),
    };
    let names: Vec<&str> = args.iter().skip(1).map(|s| s.as_str()).collect();
    let model = Model::load("models/arm26")?;
    let effects = hidden_effects(&names);
    let mut cases: Vec<Case> = Vec::new();
    let mut options = DiscoveryOptions::default();
    if let Ok(e) = std::env::var("BRACHIUM_ENVELOPE") {
        options.envelope = if e == "trial" { None } else { Some(e.parse()?) };
    }
    options.error_model = !std::env::var("BRACHIUM_UNWEIGHTED").is_ok_and(|v| v == "1");
    if let Ok(t) = std::env::var("BRACHIUM_REFINE_TOLERANCE") {
        options.refine_tolerance = t.parse().map_err(|e| format!("BRACHIUM_REFINE_TOLERANCE: {e}"))?;
    }
    let truth: Option<brachium::model::ContractionModel> = match std::env::var("BRACHIUM_TRUTH_MUSCLE") {
        Ok(name) => Some(name.parse().map_err(|e: String| format!("BRACHIUM_TRUTH_MUSCLE: {e}"))?),
        Err(_) => None,
    };
    println!("true muscles: {}", truth.map(|c| c.name()).unwrap_or("the model file's"));
    println!("EMG amplitude for discovery: {}; error model: {}", options.envelope.map(|c| c.name()).unwrap_or("each trial file's chain"), if options.error_model { "combined" } else { "none" });
    for seed in seeds.clone() {
        for h in &effects {
            let dir = std::env::temp_dir().join(format!("brachium_bench_{}_{}_{}", std::process::id(), h.name, seed));
            let started = std::time::Instant::now();
            let show_progress = std::env::var("BRACHIUM_PROGRESS").is_ok_and(|v| v == "1");
            let progress = |s: &str| {
                if show_progress {
                    println!("      [{:7.1} s] {s}", started.elapsed().as_secs_f64());
                }
            };
            let (case, d) = run_case(&model, h, seed, &dir, &options, truth, &progress)?;
            if h.name == "none" {
                let (cal, val) = oracle_rmse(&model, h, seed, &dir, &options, truth)?;
                println!(
                    "floor, seed {seed}: the true subject on its own EMG {cal:.3} / {val:.3} N m (calibration / validation); calibrated baseline {:.3} / {:.3} N m",
                    mean_rmse(&d.baseline, true),
                    mean_rmse(&d.baseline, false)
                );
            }
            let _ = std::fs::remove_dir_all(&dir);
            println!(
                "{:>28} seed {seed}: answer {:<40} {} param {:?}{} val RMSE {:.3} → {:.3} N m, {:.1} s",
                h.name,
                case.answer,
                if case.right { "right" } else { "WRONG" },
                case.parameter,
                case.intrinsic.as_ref().map(|(n, v, t)| format!(" (the true muscles' own {n}: {v:.3} → {t})")).unwrap_or_default(),
                case.validation_rmse.0,
                case.validation_rmse.1,
                case.seconds
            );
            // The muscle-model comparison (step 1b), then every recalibrated
            // candidate's evidence (all of them when the answer is wrong).
            for t in &d.muscle_model_tests {
                println!(
                    "      muscle model {} → {}: held-out gain {:+.3} z {:.2} validation RMSE {:.3} → {:.3} switched {}",
                    t.from, t.to, t.held_out.gain, t.held_out.z, t.validation_rmse.0, t.validation_rmse.1, t.passes
                );
            }
            for t in d.tests.iter().filter(|t| !case.right || t.held_out.is_some()) {
                println!(
                    "      {:<28} round {} screen {:+.3} held-out {} validation RMSE {:.3} → {:.3} passes {}",
                    t.effect,
                    t.round + 1,
                    t.screening.gain,
                    t.held_out.map(|h| format!("gain {:+.3} z {:.2}", h.gain, h.z)).unwrap_or_else(|| "—".into()),
                    t.validation_rmse.0,
                    t.validation_rmse.1,
                    t.passes
                );
            }
            cases.push(case);
        }
    }
    println!("\n{}", confusion_matrix(&cases));
    let right = cases.iter().filter(|c| c.right).count();
    println!("right: {right}/{} ({:.0} %)", cases.len(), 100.0 * right as f64 / cases.len() as f64);
    let ok: Vec<&Case> = cases.iter().filter(|c| c.parameter_ok.is_some()).collect();
    println!("parameter within tolerance: {}/{}", ok.iter().filter(|c| c.parameter_ok == Some(true)).count(), ok.len());
    let own: Vec<&Case> = cases.iter().filter(|c| c.intrinsic_ok.is_some()).collect();
    if !own.is_empty() {
        println!("the true muscles' own effect named: {} sessions, its parameter within tolerance in {}", own.len(), own.iter().filter(|c| c.intrinsic_ok == Some(true)).count());
    }
    for c in cases.iter().filter(|c| !["none", "strength", "tendon_slack", "optimal_fiber"].contains(&c.hidden.as_str())) {
        if let Some((b, a, f)) = gap_closed(&cases, c) {
            println!("gap {:>28} seed {}: {:.3} → {:.3} N m ({:.0} % closed)", c.hidden, c.seed, b, a, 100.0 * f);
        }
    }
    let t: Vec<f64> = cases.iter().map(|c| c.seconds).collect();
    println!("discovery time: mean {:.1} s, max {:.1} s", t.iter().sum::<f64>() / t.len() as f64, t.iter().cloned().fold(0.0, f64::max));
    Ok(())
}
