//! Excitation → activation models: Buchanan's filter (unity gain, stability,
//! rate mapping, shape factor; seed 003 eqs 8.9–8.11, REFERENCE §1), Hatze's
//! q(γ, l) check values (REFERENCE §3), Hof's active state (seed 002 eq 1:
//! plateau τ₂ then decay τ₃), and the Hatze calcium model's steady state.

use brachium::model::{BuchananParams, HatzeCalciumParams, HatzeGammaParams, HofActiveStateParams};
use brachium::muscle::activation::hatze::{calcium_steady, calcium_to_active_state, gamma_to_active_state, rho};
use brachium::muscle::activation::{ActivationDynamics, BuchananFilter};

#[test]
fn buchanan_filter_has_unity_gain_and_rejects_unstable_poles() {
    let p = BuchananParams { sample_rate_hz: 1000.0, ..BuchananParams::default() };
    let f = BuchananFilter::new(&BuchananParams { shape_factor: 0.0, delay_s: 0.0, ..p }, 1e-3, "t", "b").unwrap();
    // α = 1 + β₁ + β₂ (CEINMS): a step of 0.6 settles at 0.6.
    let u = f.run(&vec![0.6; 400]);
    assert!((u[399] - 0.6).abs() < 1e-12, "{}", u[399]);
    // Poles at −γ = 0.5: the step response of the double pole.
    let e: Vec<f64> = (0..200).map(|i| if i == 0 { 0.0 } else { 1.0 }).collect();
    let r = f.run(&e);
    // The recursion by hand (γ₁ = γ₂ = −0.5: β₁ = −1, β₂ = 0.25, α = 0.25):
    // u₁ = α = 0.25, u₂ = α − β₁u₁ = 0.5, u₃ = α − β₁u₂ − β₂u₁ = 0.6875.
    assert!((r[1] - 0.25).abs() < 1e-15 && (r[2] - 0.5).abs() < 1e-15 && (r[3] - 0.6875).abs() < 1e-15, "{:?}", &r[..4]);
    // Unstable γ is refused with the field named.
    let e = BuchananFilter::new(&BuchananParams { gamma1: -1.2, ..p }, 1e-3, "calib.toml", "mtcs[BRA].activation_dynamics").unwrap_err().to_string();
    assert!(e.contains("gamma1") && e.contains("calib.toml"), "{e}");
    // At another rate the poles keep their time constants: the 2 kHz step response
    // sampled every other step matches the 1 kHz one closely.
    let f1 = BuchananFilter::new(&BuchananParams { shape_factor: 0.0, delay_s: 0.0, ..p }, 1e-3, "t", "b").unwrap();
    let f2 = BuchananFilter::new(&BuchananParams { shape_factor: 0.0, delay_s: 0.0, ..p }, 5e-4, "t", "b").unwrap();
    let s1 = f1.run(&vec![1.0; 100].iter().enumerate().map(|(i, _)| if i == 0 { 0.0 } else { 1.0 }).collect::<Vec<_>>());
    let s2 = f2.run(&(0..200).map(|i| if i == 0 { 0.0 } else { 1.0 }).collect::<Vec<_>>());
    let worst = (10..100).map(|n| (s1[n] - s2[2 * n]).abs()).fold(0.0, f64::max);
    println!("1 kHz vs mapped 2 kHz step responses: max difference {worst:.3} (after 10 ms)");
    assert!(worst < 0.01);
    // Shape factor A = −1: a(0.5) = (e^{−0.5} − 1)/(e^{−1} − 1) = 0.6225.
    let g = BuchananFilter::new(&BuchananParams { shape_factor: -1.0, ..p }, 1e-3, "t", "b").unwrap();
    assert!((g.muscle(0.5) - ((-0.5f64).exp() - 1.0) / ((-1f64).exp() - 1.0)).abs() < 1e-15);
    // The delay: 40 ms at 1 kHz is 40 samples (seed 003 preset d = 40 ms).
    assert_eq!(BuchananFilter::new(&p, 1e-3, "t", "b").unwrap().delay_steps, 40);
}

#[test]
fn hatze_gamma_check_values() {
    // REFERENCE §3: at l_opt, ρ = 7.2199 and q(γ = 1) = 0.99736.
    let p = HatzeGammaParams::default();
    assert!((rho(p.c * p.eta, p.k, 1.0) - 7.2199).abs() < 1e-4);
    assert!((gamma_to_active_state(&p, 1.0, 1.0) - 0.99736).abs() < 1e-5);
    assert!((gamma_to_active_state(&p, 0.0, 1.0) - p.q0).abs() < 1e-15);
    // Length dependence: low γ rises with length.
    assert!(gamma_to_active_state(&p, 0.1, 1.2) > gamma_to_active_state(&p, 0.1, 0.8));
}

#[test]
fn hatze_calcium_relations_are_bounded_and_length_dependent() {
    for p in [HatzeCalciumParams::van_zandwijk1996_standard(), HatzeCalciumParams::van_zandwijk1996_modified()] {
        let c80 = calcium_steady(&p, 80.0 * 1e-3 * 2.0 / std::f64::consts::PI)[2];
        let q = calcium_to_active_state(&p, c80, 1.0);
        assert!(q > 0.0 && q <= 1.0);
        assert!(calcium_to_active_state(&p, 0.0, 1.0) < 0.01);
        // Longer CE, higher active state at submaximal calcium (Table A1's length dependence).
        assert!(calcium_to_active_state(&p, 0.3 * c80, 1.1) > calcium_to_active_state(&p, 0.3 * c80, 0.9));
    }
}

#[test]
fn hof_active_state_holds_then_decays() {
    // Seed 002 Fig 5/6: after a short burst the active state holds its maximum for τ₂ = 30 ms, then decays with τ₃ = 60 ms.
    let p = HofActiveStateParams::default();
    let dyn_ = ActivationDynamics::Hof(p);
    let dt = 1e-4;
    let mut st = dyn_.start(0.0, 1.0, dt);
    let mut out = Vec::new();
    for k in 0..3000 {
        let t = k as f64 * dt;
        let u = if t < 0.01 { 0.8 } else { 0.0 };
        out.push(dyn_.advance(&mut st, u, u, dt, 1.0));
    }
    let at = |t: f64| out[(t / dt).round() as usize];
    assert!((at(0.005) - 0.8).abs() < 1e-12, "follows the input while it rises");
    assert!((at(0.035) - 0.8).abs() < 1e-12, "holds for τ₂ after the last maximum (at 10 ms)");
    let expect = 0.8 * (-(0.1 - 0.01 - 0.03) / 0.06f64).exp();
    assert!((at(0.1) - expect).abs() < 2e-3 * 0.8, "decays with τ₃: {} vs {expect}", at(0.1));
}

/// Audit defect D9 (Hatze): the standard relation's ρ*(m) = (m̂^s − 1)/((m̂/m)^s − 1)
/// (seed 000 eq A4) divides by zero at m = m̂, inside the CE-length range
/// [0.3, 2] it is evaluated on when m̂ ≤ 2. Expected: a clear error naming
/// m_hat, not NaN activations; Table A1's m̂ = 2.90 still builds.
#[test]
fn hatze_standard_relation_refuses_m_hat_inside_the_length_range() {
    use brachium::model::{ActivationModel, CalciumRelation, FirstOrderActivation, HatzeCalciumParams};
    let mut p = HatzeCalciumParams::van_zandwijk1996_standard();
    let fo = FirstOrderActivation::default();
    assert!(brachium::muscle::build_activation(&ActivationModel::HatzeCalcium(p), &fo, 1e-4, "m.toml", "act").is_ok());
    p.relation = CalciumRelation::Standard { q0: 0.005, rho2: 1.05, m_hat: 1.8, s: 1.0 };
    let e = brachium::muscle::build_activation(&ActivationModel::HatzeCalcium(p), &fo, 1e-4, "m.toml", "act").unwrap_err().to_string();
    println!("{e}");
    assert!(e.contains("m.toml") && e.contains("m_hat") && e.contains("2.90"));
}

/// Audit defect D9 (stacking): the `delay` effect on a Buchanan filter that has
/// its own d, or Lloyd & Besier's l_opt(a) as an effect on a lloyd2003
/// contraction that already applies it, would count one physiology twice.
#[test]
fn stacked_delays_and_doubled_length_dependence_are_refused() {
    use brachium::model::{ActivationModel, BuchananParams, ContractionParams, DelayParams, EffectsConfig, LengthDependentActivationParams};
    let fx = EffectsConfig { delay: Some(DelayParams { delay_s: 0.03 }), ..Default::default() };
    let e = brachium::muscle::check_stacking(
        brachium::model::ContractionModel::Thelen2003,
        &ContractionParams::default(),
        &ActivationModel::Buchanan(BuchananParams::default()),
        &fx,
        "model.toml",
        "mtcs[BIClong]",
    )
    .unwrap_err()
    .to_string();
    println!("{e}");
    assert!(e.contains("effects.delay") && e.contains("delay_s = 0"));
    let no_d = BuchananParams { delay_s: 0.0, ..Default::default() };
    assert!(brachium::muscle::check_stacking(brachium::model::ContractionModel::Thelen2003, &ContractionParams::default(), &ActivationModel::Buchanan(no_d), &fx, "model.toml", "m").is_ok());
    let lb = EffectsConfig { length_dependent_activation: Some(LengthDependentActivationParams::lloyd_besier(0.15)), ..Default::default() };
    let e =
        brachium::muscle::check_stacking(brachium::model::ContractionModel::Lloyd2003, &ContractionParams::default(), &ActivationModel::FirstOrder, &lb, "model.toml", "m").unwrap_err().to_string();
    println!("{e}");
    assert!(e.contains("percentage_change"));
    assert!(brachium::muscle::check_stacking(brachium::model::ContractionModel::Thelen2003, &ContractionParams::default(), &ActivationModel::FirstOrder, &lb, "model.toml", "m").is_ok());
}
