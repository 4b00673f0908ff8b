//! Thelen 2003 against OpenSim 4.6 `Thelen2003Muscle` (fixture from
//! `tools/opensim/thelen_fixtures.py`): equilibrium tendon force at 180
//! (length, speed, activation) states, and fibre velocity at OpenSim's state.

mod common;
use common::root;

use brachium::model::{HillParameters, Thelen2003Curves};
use brachium::muscle::contraction::thelen2003::Thelen2003;
use brachium::muscle::{Contraction, MtcInput};

fn arm26_thelen(name: &str) -> Thelen2003 {
    let (fmax, lopt, lts, penn) = match name {
        "TRIlong" => (798.52, 0.134, 0.143, 0.20943951),
        "TRIlat" => (624.3, 0.1138, 0.098, 0.15707963),
        "BIClong" => (624.3, 0.1157, 0.2723, 0.0),
        "BRA" => (987.26, 0.0858, 0.0535, 0.0),
        _ => unreachable!(),
    };
    let hill = HillParameters { max_isometric_force: fmax, optimal_fiber_length: lopt, tendon_slack_length: lts, pennation_angle_at_optimal: penn, max_contraction_velocity: 10.0 };
    let curves = Thelen2003Curves::arm26();
    Thelen2003::new(hill, curves, 0.01)
}

#[test]
fn tendon_force_at_equilibrium_matches_opensim() {
    let text = std::fs::read_to_string(root("tests/fixtures/opensim/thelen2003_states.csv")).unwrap();
    let mut n = 0;
    let (mut worst_f, mut worst_v): (f64, f64) = (0.0, 0.0);
    for line in text.lines().filter(|l| !l.starts_with('#')).skip(1) {
        let c: Vec<&str> = line.split(',').collect();
        let v: Vec<f64> = c[1..].iter().map(|s| s.parse().unwrap()).collect();
        let (length, speed, act, ft, lce, vce) = (v[0], v[1], v[2], v[3], v[4], v[5]);
        let m = arm26_thelen(c[0]);
        let input = MtcInput { length, speed, activation: act };
        let x = m.equilibrium(&input).unwrap_or_else(|e| panic!("{line}: {e}"));
        let (_, out) = m.evaluate(&input, x);
        // 0.1 % of the force, with a floor of 0.1 % of 1 % F_max for near-slack states.
        let tol = 1e-3 * ft.abs().max(0.01 * m.hill.max_isometric_force);
        let rel = (out.force - ft).abs() / ft.abs().max(0.01 * m.hill.max_isometric_force);
        worst_f = worst_f.max(rel);
        assert!((out.force - ft).abs() <= tol, "{}: L {length} v {speed} a {act}: F_T {} vs OpenSim {ft}", c[0], out.force);
        // At OpenSim's own fibre length the fibre velocity is Thelen's inverse force–velocity.
        let (dlce, _) = m.evaluate(&input, lce);
        worst_v = worst_v.max((dlce - vce).abs());
        assert!((dlce - vce).abs() < 1e-6, "{}: fibre velocity {dlce} vs {vce}", c[0]);
        n += 1;
    }
    println!("{n} states: max relative tendon-force error {worst_f:.2e}, max fibre-velocity error {worst_v:.2e} m/s");
    assert!(n >= 20);
}

#[test]
fn force_velocity_inverse_is_exact_on_every_branch() {
    // Analytic: afalfv_for is the closed-form inverse of Thelen eqs 6–7 with
    // OpenSim's extrapolations (`calcdlceN`), so dlcen(afalfv_for(v)) = v to
    // rounding, on each branch: below zero force, shortening, lengthening,
    // and beyond 0.95 f_len.
    let m = arm26_thelen("BRA");
    let mut worst: f64 = 0.0;
    let mut branches = [0usize; 4];
    for a in [0.01, 0.3, 1.0] {
        for fal in [0.05, 0.6, 1.0] {
            let afl = a * fal;
            for k in 0..=400 {
                // f_M from −0.5 a f_L to 2.2 a f_L: every branch.
                let fm = afl * (-0.5 + 2.7 * k as f64 / 400.0);
                let v = m.dlcen(a, fal, fm);
                let back = m.afalfv_for(a, fal, v);
                worst = worst.max((back - fm).abs() / afl);
                let b = if fm <= 0.0 {
                    0
                } else if fm <= afl {
                    1
                } else if fm < 0.95 * 1.8 * afl {
                    2
                } else {
                    3
                };
                branches[b] += 1;
            }
        }
    }
    assert!(branches.iter().all(|n| *n > 0), "every branch sampled: {branches:?}");
    assert!(worst < 1e-12, "worst relative round-trip error {worst:e}");
}
