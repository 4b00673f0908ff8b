//! Seed 000 (van Zandwijk et al. 1996): the van Soest & Bobbert MTC with
//! Table 1 animal 1 contraction parameters and Hatze's calcium dynamics with
//! the Table 2 modified-model excitation parameters (Table A1 relation), at
//! MTC optimum length, stimulated by an isometric twitch and by 500 ms trains
//! of 1 ms half-sine pulses at 20, 40, 60 and 80 Hz (eq A3). Fig 9's
//! behaviour: the plateau rises with frequency, 80 Hz is fused and close to
//! F_max, 20 Hz is unfused.

use brachium::model::{ActivationModel, HatzeCalciumParams, VanSoest1993Params};
use brachium::muscle::contraction::vansoest1993::VanSoest1993;
use brachium::muscle::effects::Effects;
use brachium::muscle::unit::UnitRef;
use brachium::muscle::{ActivationDynamics, build_activation};
use brachium::protocol::ergometer::{ERGOMETER_FORMAT, ErgometerProtocol, LengthProgram, Stimulus, StimulusMeaning};
use brachium::sim::ergometer::run_unit;

fn protocol(rate_hz: f64, train_s: f64, duration_s: f64) -> ErgometerProtocol {
    let (hill, p) = VanSoest1993Params::van_zandwijk1996_rat(1).unwrap();
    let l_opt_mtc = p.l_see0 + hill.optimal_fiber_length + (hill.max_isometric_force / p.k_see).sqrt();
    ErgometerProtocol {
        format: ERGOMETER_FORMAT.into(),
        name: format!("{rate_hz} Hz"),
        duration_s,
        dt_s: 2e-5,
        record_every: 5,
        stimulus_is: StimulusMeaning::Excitation,
        length: LengthProgram::Isometric { length_m: l_opt_mtc },
        stimulus: Stimulus::PulseTrain { rate_hz, on_s: 0.05, off_s: 0.05 + train_s, pulse_s: 1e-3, amplitude: 1.0 },
    }
}

fn run(p: &ErgometerProtocol, excitation: &HatzeCalciumParams) -> (Vec<f64>, Vec<f64>) {
    let (hill, vs) = VanSoest1993Params::van_zandwijk1996_rat(1).unwrap();
    let m = VanSoest1993::new(hill, vs, 0.0);
    let act: ActivationDynamics = build_activation(&ActivationModel::HatzeCalcium(*excitation), &Default::default(), p.dt_s, "test", "hatze").unwrap();
    let fx = Effects::default();
    p.check("test").unwrap();
    let r = run_unit(UnitRef { contraction: &m, activation: &act, effects: &fx }, p).unwrap();
    (r.time.clone(), r.force())
}

#[test]
fn twitch_to_tetanus_with_the_modified_model() {
    let ex = HatzeCalciumParams::van_zandwijk1996_modified();
    let fmax = 13.39;
    let (t, f) = run(&protocol(80.0, 0.0005, 0.3), &ex);
    let twitch = f.iter().cloned().fold(0.0, f64::max);
    let t_peak = t[f.iter().position(|x| *x == twitch).unwrap()] - 0.05;
    println!("twitch: peak {twitch:.3} N ({:.1} % F_max) at {:.1} ms after the pulse", 100.0 * twitch / fmax, t_peak * 1e3);
    let mut plateaus = Vec::new();
    for rate in [20.0, 40.0, 60.0, 80.0] {
        let (t, f) = run(&protocol(rate, 0.5, 0.6), &ex);
        // Plateau: the last 100 ms of the train.
        let w: Vec<f64> = t.iter().zip(&f).filter(|(t, _)| **t >= 0.45 && **t < 0.55).map(|(_, f)| *f).collect();
        let (lo, hi) = (w.iter().cloned().fold(f64::MAX, f64::min), w.iter().cloned().fold(0.0, f64::max));
        let mean = w.iter().sum::<f64>() / w.len() as f64;
        let ripple = (hi - lo) / mean;
        println!("{rate:>4} Hz: plateau {mean:.3} N ({:.1} % F_max), ripple {:.1} % of plateau, peak {hi:.3} N", 100.0 * mean / fmax, 100.0 * ripple);
        plateaus.push((rate, mean, ripple, hi));
    }
    // Summation: every train peaks above the single twitch.
    assert!(twitch > 0.0 && plateaus.iter().all(|p| p.3 > twitch));
    for w in plateaus.windows(2) {
        assert!(w[1].1 > w[0].1, "plateau does not rise from {} to {} Hz", w[0].0, w[1].0);
    }
    let (_, p80, r80, _) = plateaus[3];
    let (_, _, r20, _) = plateaus[0];
    assert!(r80 < 0.05, "80 Hz not fused: ripple {r80}");
    assert!(p80 > 0.85 * fmax && p80 <= 1.01 * fmax, "80 Hz plateau {p80} not close to F_max");
    assert!(r20 > 0.05, "20 Hz fused: ripple {r20}");
}
