//! Seed 000 (van Zandwijk et al. 1996): the paper's fitting method on the van
//! Soest & Bobbert MTC with Table 1 animal 1's contraction parameters and
//! Hatze's calcium dynamics (Table 2 modified model, Table A1 relation). The
//! tetani of Fig 9 (20–80 Hz trains of 1 ms half-sine pulses, eq A3) are
//! checks of `brachium verify` (`src/verify/seed000.rs`), run by `tests/verify.rs`.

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

mod twitch_fit {
    //! Seed 000's fitting method (§2.3.2, Appendix B) on a twitch whose
    //! parameters are known: the modified model's Table 2 values (animal 1's
    //! contraction, Table 1) generate the "measured" twitch at 2 kHz, the
    //! paper's sampling rate; SUMT + Levenberg–Marquardt with sensitivity
    //! equations must bring a perturbed start back inside Table 2's 95 %
    //! confidence limits. (The measured twitch itself is only in Fig 8, so
    //! the paper's fitted numbers cannot be reproduced from its data.)

    use brachium::fitting::twitch_fit::{Twitch, TwitchFitOptions, fit_twitch};
    use brachium::model::{HatzeCalciumParams, VanSoest1993Params};
    use brachium::muscle::contraction::vansoest1993::VanSoest1993;

    fn twitch() -> Twitch {
        let (hill, p) = VanSoest1993Params::van_zandwijk1996_rat(1).unwrap();
        let length_m = p.l_see0 + hill.optimal_fiber_length + (hill.max_isometric_force / p.k_see).sqrt();
        Twitch { model: VanSoest1993::new(hill, p, 0.005), length_m, pulse_s: 0.01, time: (0..=300).map(|i| i as f64 * 5e-4).collect(), dt_s: 2e-5 }
    }

    #[test]
    fn sensitivity_equations_match_finite_differences() {
        // B3/B5 against central differences of the simulated force in ln h (step 1e-4;
        // converged: 1e-3 … 1e-6 give the same). Measured: within 6.4e-4 of the largest
        // sensitivity (h₄), 1e-7 for h₁, h₃, h₅.
        let tw = twitch();
        let p = HatzeCalciumParams::van_zandwijk1996_modified();
        let sim = tw.simulate(&p).unwrap();
        let h = [p.h1, p.h2, p.h3, p.h4, p.h5];
        for j in 0..5 {
            let shift = |f: f64| {
                let mut hh = h;
                hh[j] *= f64::exp(f);
                tw.simulate(&HatzeCalciumParams { h1: hh[0], h2: hh[1], h3: hh[2], h4: hh[3], h5: hh[4], relation: p.relation }).unwrap().force
            };
            let e = 1e-4;
            let (up, down) = (shift(e), shift(-e));
            let fd: Vec<f64> = up.iter().zip(&down).map(|(u, d)| (u - d) / (2.0 * e)).collect();
            let scale = fd.iter().map(|v| v.abs()).fold(0.0, f64::max);
            let worst = sim.sensitivity.iter().zip(&fd).map(|(s, f)| (s[j] - f).abs()).fold(0.0, f64::max);

            println!("h{}: max |∂F/∂ln h| {scale:.4} N, sensitivity-equation error {:.2e} of it", j + 1, worst / scale);
            assert!(worst < 1e-3 * scale, "h{}: {worst} vs {scale}", j + 1);
        }
    }

    #[test]
    fn sumt_and_levenberg_marquardt_recover_table2_from_a_perturbed_start() {
        let tw = twitch();
        let truth = HatzeCalciumParams::van_zandwijk1996_modified();
        let measured = tw.simulate(&truth).unwrap().force;
        let peak = measured.iter().cloned().fold(0.0, f64::max);
        // The fit's own integrator (RK4 on the five ODEs) against the ergometer pipeline's (SDIRK2 with the calcium substeps).
        let (_, f) = super::run(&super::protocol(80.0, 0.0005, 0.3), &truth);
        let pipeline = f.iter().cloned().fold(0.0, f64::max);
        println!("twitch peak: fit's integrator {peak:.4} N, ergometer pipeline {pipeline:.4} N");
        assert!((peak / pipeline - 1.0).abs() < 2e-3);
        let h = [truth.h1, truth.h2, truth.h3, truth.h4, truth.h5];
        let start = HatzeCalciumParams { h1: 1.3 * h[0], h2: 0.75 * h[1], h3: 1.3 * h[2], h4: 0.75 * h[3], h5: 1.5 * h[4], relation: truth.relation };
        let o = TwitchFitOptions { bounds: std::array::from_fn(|j| (h[j] / 20.0, h[j] * 20.0)), sumt_runs: 3, initial_weight: 1e-4 * peak * peak, weight_factor: 0.01, max_iterations: 40 };
        let fit = fit_twitch(&tw, &measured, &start, &o).unwrap();
        let got = [fit.params.h1, fit.params.h2, fit.params.h3, fit.params.h4, fit.params.h5];
        // Seed 000 Table 2, modified model: the 95 % confidence limits of each h.
        let limits = [(3.2e4, 3.8e4), (5.7e6, 6.7e6), (1.0e4, 2.4e4), (3.8e5, 9.9e5), (1.7e8, 4.4e8)];
        println!("twitch peak {peak:.3} N; U = {:.3e} N² after {} LM iterations", fit.objective, fit.iterations);
        for j in 0..5 {
            println!("h{}: start {:.3e}, fitted {:.4e}, Table 2 {:.2e} ({:.1e}–{:.1e})", j + 1, [start.h1, start.h2, start.h3, start.h4, start.h5][j], got[j], h[j], limits[j].0, limits[j].1);
            assert!(got[j] >= limits[j].0 && got[j] <= limits[j].1, "h{} = {} outside Table 2's limits", j + 1, got[j]);
        }
        assert!(fit.objective < 1e-6 * peak * peak * measured.len() as f64);
    }
}
