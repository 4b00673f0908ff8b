//! Property test: every contraction model, driven with random MTC lengths,
//! speeds and activations (including 0 and 1, very short and very long MTCs),
//! returns a finite state, finite derivatives and finite forces, and never
//! panics — from its equilibrium, from arbitrary states, and over a few
//! integration steps.

use brachium::model::ContractionModel;
use brachium::model::{HillParameters, Hof1981Params, Mtc};
use brachium::muscle::build_contraction;
use brachium::muscle::contraction::{MtcInput, integrate};
use proptest::prelude::*;

fn mtc_with(hill: HillParameters) -> Mtc {
    let model = brachium::model::Model::load(std::path::Path::new(concat!(env!("CARGO_MANIFEST_DIR"), "/models/arm26"))).unwrap();
    let mut m = model.mtcs[0].clone();
    m.hill = hill;
    // Hof's joint-level model needs its own block: the Fig 11 set with a 50 N m gain,
    // mapped through a 4 cm moment arm with the reference at the MTC's slack length.
    let mut hof = Hof1981Params::fig11(50.0);
    hof.moment_arm = 0.04;
    hof.reference_length = hill.optimal_fiber_length + hill.tendon_slack_length;
    hof.reference_angle = 100f64.to_radians();
    hof.pec_m0 = 2.0;
    hof.pec_phi0 = 0.3;
    m.contraction_params.hof1981 = Some(hof);
    m
}

fn arb_case() -> impl Strategy<Value = (usize, f64, f64, f64, f64, f64)> {
    (
        0..ContractionModel::ALL.len(),
        // MTC length relative to l_opt + l_ts: from very short to very long.
        prop_oneof![Just(0.2), Just(2.5), 0.3f64..2.0],
        // Speed in v_max·l_opt units.
        prop_oneof![Just(0.0), -1.5f64..1.5],
        prop_oneof![Just(0.0), Just(1.0), 0.0f64..1.0],
        // Which arm26 MTC scales to use.
        0.0f64..1.0,
        // A perturbation of the state away from equilibrium.
        -0.5f64..0.5,
    )
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 600, failure_persistence: None, .. ProptestConfig::default() })]
    #[test]
    fn every_model_stays_finite((k, rel_len, rel_speed, act, which, dx) in arb_case()) {
        let scales = [(798.52, 0.134, 0.143, 0.2094), (624.3, 0.1157, 0.2723, 0.0), (987.26, 0.0858, 0.0535, 0.0), (276.0, 0.1726, 0.133, 0.0)];
        let s = scales[((which * 4.0) as usize).min(3)];
        let hill = HillParameters { max_isometric_force: s.0, optimal_fiber_length: s.1, tendon_slack_length: s.2, pennation_angle_at_optimal: s.3, max_contraction_velocity: 10.0 };
        let mtc = mtc_with(hill);
        let name = ContractionModel::ALL[k];
        let model = build_contraction(&mtc, name, "test").unwrap();
        let length = rel_len * (s.1 + s.2);
        let speed = rel_speed * 10.0 * s.1;
        let input = MtcInput { length, speed, activation: act };
        let x0 = model.equilibrium(&input).unwrap_or_else(|e| panic!("{name}: equilibrium failed at L {length} v {speed} a {act}: {e}"));
        prop_assert!(x0.is_finite(), "{} equilibrium state {}", name, x0);
        for x in [x0, model.clamp(x0 * (1.0 + dx)), model.clamp(x0 + dx * model.state_scale())] {
            let (dxdt, out) = model.evaluate(&input, x);
            prop_assert!(dxdt.is_finite(), "{} derivative {} at x {} (L {}, v {}, a {})", name, dxdt, x, length, speed, act);
            for (what, v) in [("force", out.force), ("ce", out.ce_force), ("pee", out.pee_force), ("see", out.see_force), ("fiber length", out.fiber_length), ("fiber velocity", out.fiber_velocity), ("power", out.ce_power)] {
                prop_assert!(v.is_finite(), "{} {} = {} at x {} (L {}, v {}, a {})", name, what, v, x, length, speed, act);
            }
        }
        // A few steps of 0.5 ms with the model's own integrator, the MTC moving at `speed`.
        let mut x = x0;
        for i in 0..20 {
            let a = MtcInput { length: length + speed * 5e-4 * i as f64, speed, activation: act };
            let b = MtcInput { length: length + speed * 5e-4 * (i + 1) as f64, speed, activation: act };
            let out = integrate(model.as_ref(), &a, &b, 5e-4, &mut x);
            prop_assert!(x.is_finite() && out.force.is_finite(), "{} diverged at step {}: x {}, F {}", name, i, x, out.force);
        }
    }
}
