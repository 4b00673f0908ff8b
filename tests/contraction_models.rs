//! Contraction models against published values and independent
//! implementations: DeGroote–Fregly 2016 curve values (REFERENCE §2.2 from
//! OpenSim's `DeGrooteFregly2016Muscle` tests) and OpenSim 4.6 states
//! (`tools/opensim/degroote_fixtures.py`); Haeufle 2014 derived constants of
//! the `mus01` set (the ESM) and its closed-form CE velocity; CEINMS spline
//! tables; van Soest & Bobbert Table 1 (seed 000).

mod common;
use common::root;

use brachium::model::{DeGroote2016Params, Haeufle2014Params, HillParameters, Lloyd2003Params, Thelen2003Curves};
use brachium::muscle::contraction::degroote2016::DeGroote2016;
use brachium::muscle::contraction::haeufle2014::Haeufle2014;
use brachium::muscle::contraction::lloyd2003::{Lloyd2003, TendonVariant};
use brachium::muscle::contraction::{Contraction, MtcInput, integrate};

fn hill(fmax: f64, lopt: f64, lts: f64, penn: f64) -> HillParameters {
    HillParameters { max_isometric_force: fmax, optimal_fiber_length: lopt, tendon_slack_length: lts, pennation_angle_at_optimal: penn, max_contraction_velocity: 10.0 }
}

#[test]
fn degroote_curves_match_published_values() {
    // REFERENCE.md §2.2 (OpenSim testDeGrooteFregly2016Muscle / the paper's supplement).
    let m = DeGroote2016::new(hill(1.0, 0.1, 0.1, 0.0), DeGroote2016Params::default(), 0.01);
    let r4 = |x: f64| (x * 1e4).round() / 1e4;
    assert_eq!(r4(m.active_force_length(1.0)), 1.0);
    assert_eq!(r4(m.active_force_length(0.5)), 0.0541);
    assert_eq!(r4(m.active_force_length(1.5)), 0.2261);
    assert_eq!(r4(DeGroote2016::force_velocity(-1.0)), 0.0);
    assert_eq!(r4(DeGroote2016::force_velocity(0.0)), 1.0);
    assert_eq!(r4(DeGroote2016::force_velocity(1.0)), 1.7943);
    assert_eq!(r4(DeGroote2016::force_velocity(-0.5)), 0.2340);
    assert_eq!(r4(m.passive_force_length(1.0)), 0.0182);
    assert!((m.passive_force_length(1.6) - 1.0).abs() < 1e-12);
    // k_T = ln 6 / 0.049 (REFERENCE §2.2).
    assert!((m.tendon_stiffness_constant() - 6f64.ln() / 0.049).abs() < 1e-12);
    for v in [-0.9, -0.3, 0.0, 0.4, 0.95] {
        let fv = DeGroote2016::force_velocity(v);
        assert!((DeGroote2016::force_velocity_inverse(fv) - v).abs() < 1e-12);
    }
}

#[test]
fn degroote_matches_opensim_states() {
    let text = std::fs::read_to_string(root("tests/fixtures/opensim/degroote2016_states.csv")).unwrap();
    let (mut n, mut worst_f, mut worst_v) = (0, 0.0f64, 0.0f64);
    for line in text.lines().filter(|l| !l.starts_with('#')).skip(1) {
        let c: Vec<&str> = line.split(',').collect();
        let v: Vec<f64> = c[1..].iter().map(|s| s.parse().unwrap()).collect();
        let (damping, length, speed, act, ftn, ft, lm, vm) = (v[0], v[1], v[2], v[3], v[4], v[5], v[6], v[7]);
        let h = match c[0] {
            "TRIlong" => hill(798.52, 0.134, 0.143, 0.20943951),
            "BIClong" => hill(624.3, 0.1157, 0.2723, 0.0),
            _ => hill(987.26, 0.0858, 0.0535, 0.0),
        };
        let m = DeGroote2016::new(h, DeGroote2016Params { fiber_damping: damping, ..Default::default() }, 0.0);
        let input = MtcInput { length, speed, activation: act };
        // Equilibrium: the same normalised tendon force as OpenSim (0.1 % of F, floor 1e-4 F_max).
        let x = m.equilibrium(&input).unwrap();
        let err = (x - ftn).abs() / ftn.abs().max(0.1);
        worst_f = worst_f.max(err);
        assert!(err < 1e-3, "{line}: f̃_T {x} vs OpenSim {ftn}");
        // At OpenSim's state, the fibre length and velocity. OpenSim's explicit mode
        // leaves the fibre damping out of the velocity solve (DeGrooteFregly2016Muscle.cpp,
        // calcFiberVelocityInfoHelper: f_V = (f̃_T/cos α − f_P)/(a f_L)) while brachium
        // balances it; OpenSim's explicit velocity is therefore compared with β = 0.
        let m = if damping > 0.0 { DeGroote2016::new(h, DeGroote2016Params::default(), 0.0) } else { m };
        let (_, out) = m.evaluate(&input, ftn);
        assert!((out.force - ft).abs() < 1e-6 * h.max_isometric_force);
        assert!((out.fiber_length - lm).abs() < 1e-9, "{line}: l_M {} vs {lm}", out.fiber_length);
        worst_v = worst_v.max((out.fiber_velocity - vm).abs());
        assert!((out.fiber_velocity - vm).abs() < 1e-6, "{line}: v_M {} vs {vm}", out.fiber_velocity);
        n += 1;
    }
    println!("{n} OpenSim states: max rel. tendon-force error {worst_f:.2e}, max fibre-velocity error {worst_v:.2e} m/s");
    assert!(n >= 100);
}

#[test]
fn haeufle_mus01_derived_constants() {
    // Haeufle et al. 2014 ESM `muscle_param_mus01.m` (REFERENCE §3): F_max 1420 N, l_opt 0.092 m, l_SEE,0 0.172 m.
    let m = Haeufle2014::new(hill(1420.0, 0.092, 0.172, 0.0), Haeufle2014Params::mus01(), 0.005);
    let d = m.derived;
    let rel = |a: f64, b: f64| (a - b).abs() / b;
    assert!(rel(d.k_pee, 8.144e6) < 5e-4, "K_PEE {}", d.k_pee);
    assert!(rel(d.k_see_nl, 1.243e8) < 5e-4, "K_SEE,nl {}", d.k_see_nl);
    assert!(rel(d.k_see_l, 1.943e5) < 5e-4, "K_SEE,l {}", d.k_see_l);
    assert!(rel(d.d_se_max, 514.5) < 5e-4, "d_SE,max {}", d.d_se_max);
    assert!((d.nu_see - 2.5).abs() < 1e-12);
    assert!(rel(d.l_see_nll, 0.17931) < 1e-4);
    // Maximum shortening velocity at q = 1 is B_rel0/A_rel0 l_opt = 9 l_opt/s (REFERENCE §3).
    let fce = m.ce_force(0.092, -9.0 * 0.092, 1.0);
    assert!(fce.abs() < 1e-9 * 1420.0, "F_CE at v_max {fce}");
}

/// Haeufle et al. 2014, Appendix (REFERENCE §3): the closed-form CE velocity, written out independently.
fn haeufle_closed_form(m: &Haeufle2014, l_mtc: f64, dl_mtc: f64, lce: f64, q: f64) -> f64 {
    let p = &m.params;
    let d = &m.derived;
    let (fmax, lopt) = (m.hill.max_isometric_force, m.hill.optimal_fiber_length);
    let fisom = m.f_isom(lce);
    let fpee = m.f_pee(lce);
    let fsee = m.f_see(l_mtc - lce);
    let la = if lce < lopt { 1.0 } else { fisom };
    let mut a_rel = p.a_rel0 * la * (1.0 + 3.0 * q) / 4.0;
    let mut b_rel = p.b_rel0 * (3.0 + 4.0 * q) / 7.0;
    let v = |a_rel: f64, b_rel: f64, plus: bool| {
        let d0 = lopt * b_rel * d.d_se_max * (p.r_se + (1.0 - p.r_se) * (q * fisom + fpee / fmax));
        let c2 = d.d_se_max * (p.r_se - (a_rel - fpee / fmax) * (1.0 - p.r_se));
        let c1 = -c2 * dl_mtc - d0 - fsee + fpee - fmax * a_rel;
        let c0 = d0 * dl_mtc + lopt * b_rel * (fsee - fpee - fmax * q * fisom);
        let disc = c1 * c1 - 4.0 * c2 * c0;
        if disc < 0.0 {
            return 0.0;
        }
        if plus { (-c1 + disc.sqrt()) / (2.0 * c2) } else { (-c1 - disc.sqrt()) / (2.0 * c2) }
    };
    let mut dl = v(a_rel, b_rel, false);
    if dl > 0.0 {
        let a_e = -p.f_ecc * q * fisom;
        let b_e = q * fisom * (1.0 - p.f_ecc) / (q * fisom + a_rel) * b_rel / p.s_ecc;
        a_rel = a_e;
        b_rel = b_e;
        dl = v(a_rel, b_rel, true);
    }
    dl
}

#[test]
fn haeufle_ce_velocity_equals_the_papers_closed_form() {
    let m = Haeufle2014::new(hill(1420.0, 0.092, 0.172, 0.0), Haeufle2014Params::mus01(), 0.005);
    let mut worst: f64 = 0.0;
    let mut n = 0;
    for &lce_rel in &[0.7, 0.9, 1.0, 1.1, 1.25] {
        for &stretch in &[0.001, 0.004, 0.008, 0.012] {
            for &speed in &[-0.5, -0.1, 0.0, 0.1, 0.5] {
                for &q in &[0.05, 0.3, 1.0] {
                    let lce = lce_rel * 0.092;
                    let l = lce + 0.172 + stretch;
                    let (v, _) = m.ce_velocity(l, speed, lce, q);
                    let vref = haeufle_closed_form(&m, l, speed, lce, q);
                    worst = worst.max((v - vref).abs());
                    assert!((v - vref).abs() < 1e-9 * (1.0 + vref.abs()), "l_CE {lce} L {l} v {speed} q {q}: {v} vs closed form {vref}");
                    n += 1;
                }
            }
        }
    }
    println!("{n} states, max |Δ l̇_CE| {worst:.2e} m/s");
}

#[test]
fn ceinms_splines_pass_through_their_knots_and_eet_agrees_with_iet() {
    let p = Lloyd2003Params::default();
    let h = hill(624.3, 0.1157, 0.2723, 0.0);
    let eet = Lloyd2003::new(h, p.clone(), TendonVariant::Equilibrium, "test", "BIClong").unwrap();
    for (x, y) in p.active_force_length.x.iter().zip(&p.active_force_length.y) {
        assert!((eet.active_force_length(*x) - y).abs() < 1e-12);
    }
    for (x, y) in p.tendon_force_strain.x.iter().zip(&p.tendon_force_strain.y) {
        assert!((eet.tendon_force_strain(*x) - y).abs() < 1e-9);
    }
    // l_opt(a) = l_opt (0.15 (1 − a) + 1).
    assert!((eet.optimal_fiber_length_at(0.0) - 1.15 * 0.1157).abs() < 1e-15);
    // The equilibrium (backward Euler) and integrated (SDIRK2) tendons converge to one
    // solution as Δt → 0: a 20 cm/s shortening ramp at full activation.
    let iet = Lloyd2003::new(h, p, TendonVariant::Integrated, "test", "BIClong").unwrap();
    let run = |m: &dyn Contraction, dt: f64| {
        let l0 = 0.1157 + 0.2723 + 0.01;
        let mut x = m.equilibrium(&MtcInput { length: l0, speed: 0.0, activation: 1.0 }).unwrap();
        let n = (0.1 / dt).round() as usize;
        let mut f = 0.0;
        for k in 0..n {
            let a = MtcInput { length: l0 - 0.2 * k as f64 * dt, speed: -0.2, activation: 1.0 };
            let b = MtcInput { length: l0 - 0.2 * (k + 1) as f64 * dt, speed: -0.2, activation: 1.0 };
            f = integrate(m, &a, &b, dt, &mut x).force;
        }
        f
    };
    let f_iet = run(&iet, 1e-4);
    let e1 = (run(&eet, 1e-3) - f_iet).abs();
    let e2 = (run(&eet, 5e-4) - f_iet).abs();
    let e3 = (run(&eet, 2.5e-4) - f_iet).abs();
    println!("EET − IET after 0.1 s: {e1:.3} N (1 ms), {e2:.3} N (0.5 ms), {e3:.3} N (0.25 ms)");
    // Backward Euler is first order: halving Δt roughly halves the gap.
    assert!(e2 < 0.7 * e1 && e3 < 0.7 * e2, "EET gap does not shrink at first order: {e1} {e2} {e3}");
}

#[test]
fn thelen_mapped_models_share_the_mtc_scales() {
    // The Hill/Thelen mappings keep F_max and l_opt: each model's isometric force at
    // l_opt with a slack-free tendon and full activation is F_max within its curve shape.
    let h = hill(987.26, 0.0858, 0.0535, 0.0);
    let c = Thelen2003Curves::arm26();
    let vs = brachium::model::VanSoest1993Params::from_hill(&h, &c);
    assert!((vs.a_rel - 0.3).abs() < 1e-15 && (vs.b_rel - 3.0).abs() < 1e-12);
    // Same half-maximum width as Thelen's Gaussian: 1 − (x/w)² = 0.5 where exp(−x²/γ) = 0.5.
    let x = (0.5f64 * 2f64.ln()).sqrt();
    assert!((1.0 - (x / vs.width).powi(2) - 0.5).abs() < 1e-12);
}

/// Audit defect D6. De Groote et al. 2016's force–velocity curve (eq 6) is
/// fitted on normalised velocities [−1, 1] and f_V(−1) ≈ 0; beyond −1 it turns
/// negative (f_V(−1.5) ≈ −0.13), so a velocity bound of −1.5 let the
/// contractile element push at fast shortening. Expected: at a shortening far
/// beyond v_max the active force is ≈ 0 (≥ −0.2 % F_max), never a push.
#[test]
fn degroote_contractile_element_never_pushes_at_fast_shortening() {
    let h = hill(1000.0, 0.1, 0.2, 0.0);
    let m = DeGroote2016::new(h, DeGroote2016Params::default(), 0.01);
    assert!(DeGroote2016::force_velocity(-1.0).abs() < 2e-3, "the curve ends at 0");
    for ft in [0.0, 0.05, 0.2] {
        let input = MtcInput { length: 0.3, speed: -5.0, activation: 1.0 };
        let (_, out) = m.evaluate(&input, ft);
        println!("f̃_T {ft}: fibre velocity {:.3} m/s, CE force {:.2} N", out.fiber_velocity, out.ce_force);
        assert!(out.ce_force >= -2e-3 * h.max_isometric_force, "CE force {} N", out.ce_force);
        assert!(out.fiber_velocity >= -h.max_contraction_velocity * h.optimal_fiber_length - 1e-12);
    }
}

/// A stiff tendon coming off slack under a low activation: the stage
/// equation's kink at slack length is far sharper than a 2 ms step. The
/// case is the brachioradialis of a curve recalibration on a De Groote
/// session (tendon strain 0.5×, f_L width 0.23×, a = 0.05, a 180 °/s
/// extension lengthening the MTC at 0.56 m/s from a slack tendon), where
/// Newton's stage solve leapt the fibre 0.10 → 0.67 m (longer than the MTC)
/// in one step; here at a = 0.04 and 0.8 m/s, where it failed in the fifth
/// step. Reference: the same integrator at a 200× finer step.
#[test]
fn thelen_stiff_tendon_off_slack_at_low_activation_stays_on_the_fine_step_solution() {
    use brachium::muscle::contraction::thelen2003::Thelen2003;
    let h = HillParameters { max_isometric_force: 296.6, optimal_fiber_length: 0.17199, tendon_slack_length: 0.132119, pennation_angle_at_optimal: 0.0, max_contraction_velocity: 10.0 };
    let curves = Thelen2003Curves { fmax_tendon_strain: 0.0165, kshape_active: 0.11577, af: 0.50311, eccentric_slope_ratio: 0.4, vmax_activation_dependence: 0.011573, ..Thelen2003Curves::arm26() };
    let m = Thelen2003::new(h, curves, 0.01);
    let (l0, speed, a, dt) = (0.224104, 0.8, 0.04, 2e-3);
    let run = |step: f64| -> Vec<(f64, f64)> {
        // From a slack tendon: the recorded fibre length at the start of the ramp.
        let mut x = 0.11535;
        let per = (dt / step).round() as usize;
        (0..40)
            .map(|k| {
                let mut out = None;
                for j in 0..per {
                    let s = (k * per + j) as f64 * step;
                    let p = MtcInput { length: l0 + speed * s, speed, activation: a };
                    let q = MtcInput { length: l0 + speed * (s + step), speed, activation: a };
                    out = Some(integrate(&m, &p, &q, step, &mut x));
                }
                let o = out.unwrap();
                (o.fiber_length, o.force)
            })
            .collect()
    };
    let (coarse, fine) = (run(dt), run(dt / 200.0));
    let mut worst: f64 = 0.0;
    for (k, ((lc, fc), (_, ff))) in coarse.iter().zip(&fine).enumerate() {
        let l = l0 + speed * (k + 1) as f64 * dt;
        assert!(*lc > 0.0 && *lc < l, "step {k}: fibre {lc} m outside (0, MTC length {l} m)");
        worst = worst.max((fc - ff).abs());
    }
    // Measured: 0.048 N (Newton alone: the fibre at 0.76 m in the fifth step).
    println!("largest force gap to the 200× finer step: {worst:.3} N; final forces {:.3} / {:.3} N", coarse[39].1, fine[39].1);
    assert!(worst < 0.5, "2 ms steps leave the fine-step solution by {worst} N");
}

/// Thelen's closed-form slope ∂l̇_CE/∂l_CE (what the implicit stages'
/// Newton uses) against central differences of the derivative itself,
/// over fibre lengths, MTC lengths and activations, pennate and not.
/// Points where the forward and backward differences disagree (a branch
/// of eqs 6–7, a slack tendon's kink) are skipped: there the slope is one
/// side's.
#[test]
fn thelen_closed_form_slope_matches_differences_of_the_derivative() {
    use brachium::muscle::contraction::thelen2003::Thelen2003;
    let mut checked = 0;
    for penn in [0.0, 0.3] {
        let h = hill(624.3, 0.1157, 0.2723, penn);
        let m = Thelen2003::new(h, Thelen2003Curves::arm26(), 0.01);
        for a in [0.02, 0.3, 1.0] {
            for dl in [-0.02, 0.0, 0.01, 0.02] {
                for speed in [-0.5, 0.0, 0.4] {
                    let input = MtcInput { length: 0.1157 + 0.2723 + dl, speed, activation: a };
                    for k in 0..40 {
                        let x = 0.07 + 0.002 * k as f64;
                        let (f, slope) = m.derivative_with_slope(&input, x).unwrap();
                        assert_eq!(f, m.derivative(&input, x), "the derivative itself at x {x}");
                        let e = 1e-7;
                        let (fp, fmn) = (m.derivative(&input, x + e), m.derivative(&input, x - e));
                        let (fwd, bwd) = ((fp - f) / e, (f - fmn) / e);
                        if (fwd - bwd).abs() > 1e-3 * fwd.abs().max(bwd.abs()).max(1.0) {
                            continue;
                        }
                        let central = (fp - fmn) / (2.0 * e);
                        assert!((slope - central).abs() <= 1e-4 * central.abs().max(1.0), "a {a} L {} v {speed} x {x}: slope {slope}, differences {central}", input.length);
                        checked += 1;
                    }
                }
            }
        }
    }
    println!("{checked} points checked");
    assert!(checked > 1000, "only {checked} smooth points");
}

#[test]
fn mujoco_muscle_matches_mujoco() {
    // Expected values: MuJoCo 4.2's own mju_muscleGain / mju_muscleBias on a
    // grid of lengths (0.3–2.1 L₀) and speeds (−1.2 to 0.8 vmax), two sets of
    // curve parameters (tools/mujoco/muscle_curves.py → tests/fixtures/mujoco_muscle_curves.csv),
    // lengthrange = l_ts + range · l_opt so that MuJoCo's L₀ is l_opt.
    use brachium::model::MujocoMuscleParams;
    use brachium::muscle::contraction::mujoco::Mujoco;
    let model = |case: &str| match case {
        "defaults" => Mujoco::new(hill(624.3, 0.1157, 0.2723, 0.0), MujocoMuscleParams::default()),
        "custom" => Mujoco::new(hill(1000.0, 0.09, 0.15, 0.0), MujocoMuscleParams { lmin: 0.4, lmax: 1.8, vmax: Some(1.5), fpmax: 0.8, fvmax: 1.5 }),
        c => panic!("unknown case {c}"),
    };
    let text = std::fs::read_to_string(root("tests/fixtures/mujoco_muscle_curves.csv")).unwrap();
    let mut rows = 0;
    let mut active_rows = 0;
    for line in text.lines().filter(|l| !l.starts_with('#')).skip(1) {
        let f: Vec<&str> = line.split(',').collect();
        let m = model(f[0]);
        let num = |i: usize| f[i].parse::<f64>().unwrap();
        let (length, speed, gain, bias) = (num(1), num(2), num(3), num(4));
        let passive = m.evaluate(&MtcInput { length, speed, activation: 0.0 }, 0.0).1.force;
        let full = m.evaluate(&MtcInput { length, speed, activation: 1.0 }, 0.0).1.force;
        let half = m.evaluate(&MtcInput { length, speed, activation: 0.5 }, 0.0).1.force;
        // MuJoCo's force is gain · act + bias, negative when pulling.
        assert!((passive + bias).abs() <= 1e-9 * m.hill.max_isometric_force, "{line}: passive {passive}");
        assert!((full - passive + gain).abs() <= 1e-9 * m.hill.max_isometric_force, "{line}: active {}", full - passive);
        assert!((half - passive + 0.5 * gain).abs() <= 1e-9 * m.hill.max_isometric_force, "{line}");
        rows += 1;
        active_rows += usize::from(gain != 0.0);
    }
    assert_eq!(rows, 2 * 37 * 8);
    assert!(active_rows > 250, "the grid must cover the active curve ({active_rows} rows)");
}
