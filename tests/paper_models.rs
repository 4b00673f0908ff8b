//! Checks of the van Soest & Bobbert (seed 000) and Hof & van den Berg
//! (seed 002) models against the papers' own relations.

use brachium::model::{Hof1981Params, VanSoest1993Params};
use brachium::muscle::contraction::hof1981::Hof1981;
use brachium::muscle::contraction::vansoest1993::VanSoest1993;
use brachium::muscle::{Contraction, MtcInput};

#[test]
fn van_zandwijk_table1_animals_are_optimal_at_their_mtc_optimum() {
    // Seed 000 eq 2: l_SEE,0 = l_MTC,opt − l_CE,opt − √(F_max/k_SEE), so at the MTC
    // optimum length and full activation the CE sits at l_CE,opt carrying F_max.
    for n in 1..=3 {
        let (hill, p) = VanSoest1993Params::van_zandwijk1996_rat(n).unwrap();
        let m = VanSoest1993::new(hill, p, 0.005);
        let l_opt_mtc = p.l_see0 + hill.optimal_fiber_length + (hill.max_isometric_force / p.k_see).sqrt();
        let input = MtcInput { length: l_opt_mtc, speed: 0.0, activation: 1.0 };
        let x = m.equilibrium(&input).unwrap();
        let (_, out) = m.evaluate(&input, x);
        println!("animal {n}: l_MTC,opt {:.3} mm, l_CE {:.4} mm (opt {:.4}), F {:.3} N (F_max {})", l_opt_mtc * 1e3, x * 1e3, hill.optimal_fiber_length * 1e3, out.force, hill.max_isometric_force);
        assert!((x - hill.optimal_fiber_length).abs() < 1e-9);
        // PEE slack (Table 1) lies beyond l_CE,opt for all three animals, so F = F_max.
        assert!((out.force - hill.max_isometric_force).abs() < 1e-6);
    }
    assert!(VanSoest1993Params::van_zandwijk1996_rat(4).is_none());
}

#[test]
fn van_soest_hill_relation_limits() {
    let (hill, p) = VanSoest1993Params::van_zandwijk1996_rat(1).unwrap();
    let m = VanSoest1993::new(hill, p, 0.005);
    let f0 = hill.max_isometric_force;
    let ab = m.hill_constants(1.0, hill.optimal_fiber_length);
    // At full activation and l_opt: a = a_rel F_max, b = b_rel l_opt (to 3e-9).
    assert!((ab.0 - p.a_rel * f0).abs() < 1e-12 * f0 && (ab.1 / (p.b_rel * hill.optimal_fiber_length) - 1.0).abs() < 1e-8);
    let (a, b) = ab;
    // (F + a)(v + b) = (F₀ + a) b: zero force at v_max = b F₀/a.
    let vmax = b * f0 / a;
    assert!(m.ce_force(f0, ab, -vmax).abs() < 1e-9);
    assert!((m.ce_velocity(f0, ab, 0.0) + vmax).abs() < 1e-12);
    // Eccentric: tends to 1.5 F₀ with twice the concentric slope at v = 0 (van Soest & Bobbert 1993).
    assert!((m.ce_force(f0, ab, 1e3) - 1.5 * f0).abs() < 1e-3 * f0);
    let h = 1e-7;
    let conc = (m.ce_force(f0, ab, 0.0) - m.ce_force(f0, ab, -h)) / h;
    let ecc = (m.ce_force(f0, ab, h) - m.ce_force(f0, ab, 0.0)) / h;
    assert!((ecc / conc - 2.0).abs() < 1e-4, "slope ratio {}", ecc / conc);
    // The inverse is the inverse.
    for f in [0.1 * f0, 0.7 * f0, 1.2 * f0, 1.4 * f0] {
        let v = m.ce_velocity(f0, ab, f);
        assert!((m.ce_force(f0, ab, v) - f).abs() < 1e-9 * f0, "F {f}: v {v}");
    }
}

/// Audit defect D4. van Soest & Bobbert 1993 (REFERENCE §4): a = q a_rel
/// F_max (× F_isom above l_opt) and b = b_rel l_opt/(1 + e^{−22(q − q₀,b)}),
/// so the zero-force speed b F₀/a does not scale with q, as it did with
/// a = a_rel F_max (half the speed at q = 0.5). Expected values from those
/// equations: at q = 0.5, l_opt, v_max = b(0.5)/a_rel; b(q_min) = b_rel l_opt/10;
/// above l_opt v_max no longer falls with F_isom.
#[test]
fn van_soest_maximal_speed_does_not_scale_with_activation() {
    let (hill, p) = VanSoest1993Params::van_zandwijk1996_rat(1).unwrap();
    let m = VanSoest1993::new(hill, p, 0.005);
    let (fmax, lopt) = (hill.max_isometric_force, hill.optimal_fiber_length);
    let q0b = ((1.0f64 / 0.1 - 1.0).ln() + 22.0 * 0.005) / 22.0;
    let b_of = |q: f64| p.b_rel * lopt / (1.0 + (-22.0 * (q - q0b)).exp());
    let vmax = |q: f64, lce: f64| -m.ce_velocity(q * m.f_isom(lce) * fmax, m.hill_constants(q, lce), 0.0);
    let expected = b_of(0.5) / p.a_rel;
    println!("v_max at q 0.5: {:.4} m/s (expected {expected:.4}); at q 1: {:.4} m/s", vmax(0.5, lopt), vmax(1.0, lopt));
    assert!((vmax(0.5, lopt) - expected).abs() < 1e-9 * expected);
    assert!((m.hill_constants(0.005, lopt).1 - 0.1 * p.b_rel * lopt).abs() < 1e-12);
    let long = 1.1 * lopt;
    assert!((vmax(1.0, long) - vmax(1.0, lopt)).abs() < 1e-6 * vmax(1.0, lopt), "above l_opt");
}

#[test]
fn hof_relations_of_the_paper() {
    let p = Hof1981Params::fig11(100.0);
    let m = Hof1981::new(
        brachium::model::HillParameters { max_isometric_force: 100.0, optimal_fiber_length: 0.05, tendon_slack_length: 0.2, pennation_angle_at_optimal: 0.0, max_contraction_velocity: 10.0 },
        p,
    );
    // Eq 3 (Fig 7: φ₁ = 159°, φ₁ − φ₂ = 31°).
    assert_eq!(m.torque_angle(120f64.to_radians()), 1.0);
    assert!((m.torque_angle(143.5f64.to_radians()) - 0.5).abs() < 1e-12);
    assert_eq!(m.torque_angle(160f64.to_radians()), 0.0);
    // Eq 5: M₀ f at rest, zero at φ̇₀ = (b/n) f.
    let (m0, f) = (100.0, 0.8);
    assert!((m.cc_torque(m0, f, 0.0) - m0 * f).abs() < 1e-12);
    assert!(m.cc_torque(m0, f, p.b / p.n * f).abs() < 1e-9);
    // Eq 6: capped at (1 + c) M₀ f in lengthening.
    assert!((m.cc_torque(m0, f, -50.0) - (1.0 + p.c) * m0 * f).abs() < 1e-9);
    // Eq 8 is the integral of eq 7.
    for ms in [0.0, 5.0, 50.0, 150.0] {
        let h = 1e-6;
        let d = (m.sec_stretch(ms + h) - m.sec_stretch((ms - h).max(0.0))) / (ms + h - (ms - h).max(0.0));
        assert!((d - m.sec_compliance(ms)).abs() < 1e-6 * m.sec_compliance(ms));
    }
    // Inverse torque–velocity below the cap.
    for mc in [10.0, 50.0, 79.0, 90.0] {
        let w = m.cc_velocity(m0, f, mc);
        assert!((m.cc_torque(m0, f, w) - mc).abs() < 1e-9, "M_c {mc}");
    }
    // Isometric steady state: SEC torque = M₀ f(φ_c) with φ_c = φ + φ_s.
    let input = MtcInput { length: 0.0, speed: 0.0, activation: 1.0 };
    let x = m.equilibrium(&input).unwrap();
    let (dx, _) = m.evaluate(&input, x);
    assert!(dx.abs() < 1e-6 && (x - 100.0).abs() < 1e-9, "M_s {x}, dM_s/dt {dx}");
}

/// Audit defect D9 (pennation): van Soest & Bobbert's MTC on a pennated MTC
/// (α₀ = 12°, as arm26's TRIlong) uses the constant-thickness model, so at
/// the length where the CE sits at l_opt under full activation the tendon
/// carries F_max cos α₀ (analytic: L = l_SEE,0 + l_opt cos α₀ + √(F_max cos α₀ / k_SEE)).
/// The in-line model gave F_max, 2.2 % more.
#[test]
fn van_soest_pennated_mtc_carries_f_max_cos_alpha() {
    let (mut hill, p) = VanSoest1993Params::van_zandwijk1996_rat(1).unwrap();
    hill.pennation_angle_at_optimal = 12f64.to_radians();
    let m = VanSoest1993::new(hill, p, 0.005);
    let (f0, lopt, c) = (hill.max_isometric_force, hill.optimal_fiber_length, hill.pennation_angle_at_optimal.cos());
    let length = p.l_see0 + lopt * c + (f0 * c / p.k_see).sqrt();
    let input = MtcInput { length, speed: 0.0, activation: 1.0 };
    let x = m.equilibrium(&input).unwrap();
    let (v, out) = m.evaluate(&input, x);
    println!("l_CE {:.6} mm (l_opt {:.6}), F {:.5} N (F_max cos α₀ {:.5}), α {:.3}°", x * 1e3, lopt * 1e3, out.force, f0 * c, out.pennation.to_degrees());
    assert!((x - lopt).abs() < 1e-9 && (out.force - f0 * c).abs() < 1e-6 * f0 && v.abs() < 1e-9);
    assert!((out.pennation - hill.pennation_angle_at_optimal).abs() < 1e-9);
}
