//! `history` on real data: the Herzog & Leonard (1997) cat-soleus experiment
//! (tests/fixtures/herzog_leonard_1997, MIT). A cat-soleus MTC fitted to the
//! figure's passive and isometric forces shows no lasting force change after
//! the length changes with `history` off; with `history` on and its constants
//! fitted (K and τ per direction), every trial's steady depression (4–8 %)
//! and enhancement (5–13 %) is reproduced within 2 percentage points.

mod common;
use common::root;

use brachium::fitting::discovery::DiscoveryOptions;
use brachium::fitting::history_fit::{cross_validate_history, fit_cat_soleus, fit_history};
use brachium::protocol::herzog_leonard::{Direction, load};

#[test]
fn history_effect_reproduces_force_depression_and_enhancement() {
    let data = load(&root("tests/fixtures/herzog_leonard_1997")).unwrap();
    assert_eq!(data.trials.len(), 10);
    // The data README's values: reference 37.45 N, after shortening 34.64…35.84 N, after stretch 42.22…39.37 N.
    assert_eq!(data.reference_force_n, 37.45);
    let steady: Vec<f64> = data.trials.iter().map(|t| t.steady().1).collect();
    for (got, want) in steady.iter().zip([34.64, 35.62, 35.62, 35.84, 35.84, 42.22, 41.39, 40.27, 40.27, 39.37]) {
        assert!((got - want).abs() < 0.006, "{got} vs {want}");
    }
    let cat = fit_cat_soleus(&data).unwrap();
    println!(
        "cat soleus: F_max {:.2} N, l_CE,opt {:.2} mm, final MTC length {:.2} mm, L_PEE0 {:.3}, F_PEE {:.3}",
        cat.hill.max_isometric_force,
        cat.hill.optimal_fiber_length * 1e3,
        cat.final_length_m * 1e3,
        cat.params.l_pee0,
        cat.params.f_pee
    );
    for (what, model, measured) in &cat.residuals {
        println!("  {what}: model {model:.2} N, measured {measured:.2} N");
        assert!((model - measured).abs() < 0.5, "{what}: {model} vs {measured}");
    }
    let fit = fit_history(&data, &cat).unwrap();
    let p = fit.params;
    println!("history: K_shortening {:.2} 1/m, τ_shortening {:.2} s; K_stretch {:.2} 1/m, τ_stretch {:.2} s", p.k_shortening, p.tau_shortening_s.unwrap(), p.k_stretch, p.tau_stretch_s.unwrap());
    for t in &fit.trials {
        println!("  {} {:?}: measured {:+.2} %, history on {:+.2} %, off {:+.2} %", t.name, t.direction, t.measured_pct, t.with_history_pct, t.without_history_pct);
        assert!((t.with_history_pct - t.measured_pct).abs() < 2.0, "{}: {} vs {}", t.name, t.with_history_pct, t.measured_pct);
        assert!(t.without_history_pct.abs() < 0.5, "{} without history: {} %", t.name, t.without_history_pct);
        match t.direction {
            Direction::Shortening => assert!(t.measured_pct < -4.0 && t.measured_pct > -8.0),
            Direction::Stretch => assert!(t.measured_pct > 5.0 && t.measured_pct < 13.0),
        }
    }
}

/// Issue 9 item 7: the recording through discovery's decision, out of
/// sample. Each trial's steady force is predicted from history constants
/// fitted to the other nine; the reference is the MTC without history. The
/// expected answer is the paper's finding (Herzog & Leonard 1997: lasting
/// depression after shortening, enhancement after stretch), so history must
/// be named by discovery's own rule (held-out gain ≥ 15 %, paired z ≥ 2),
/// every held-out prediction must have the measured sign, and the held-out
/// squared error must shrink by at least half (issue 9's gap criterion;
/// measured: 553 → 138 %², z 5.0, all ten trials better). (Leaving out
/// the largest stretch, c06, asks the four others to extrapolate: that fold
/// overshoots, and the test says so rather than hiding it.)
#[test]
fn history_is_named_on_trials_it_was_not_fitted_to() {
    let data = load(&root("tests/fixtures/herzog_leonard_1997")).unwrap();
    let cat = fit_cat_soleus(&data).unwrap();
    let o = DiscoveryOptions::default();
    let cv = cross_validate_history(&data, &cat, o.min_gain, o.z_threshold).unwrap();
    for ((name, m, off, on), p) in cv.trials.iter().zip(&cv.folds) {
        println!("  {name}: measured {m:+.2} %, held out: without history {off:+.2} %, with {on:+.2} % (K± {:.1}/{:.1} 1/m)", p.k_shortening, p.k_stretch);
        assert!(on * m > 0.0, "{name}: held-out {on} vs {m}");
    }
    let c = cv.comparison;
    println!("held-out error {:.2} → {:.2} %², gain {:.1} %, z {:.2}, {}/{} trials better", c.reference, c.other, 100.0 * c.gain, c.z, c.better_trials, c.trials);
    assert!(cv.names_history);
    assert!(c.gain >= 0.5 && c.better_trials == c.trials, "held-out RMS {} vs {} %", (c.other / 10.0).sqrt(), (c.reference / 10.0).sqrt());
}
