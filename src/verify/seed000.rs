//! Seed 000: van Zandwijk, Bobbert, Baan & Huijing 1996 (Biol Cybern 75:409),
//! the van Soest & Bobbert MTC with Table 1's rat GM parameters and Hatze's
//! excitation dynamics with Table 2's modified-model values (Table A1).

use super::{Check, Reference, Tolerance};
use crate::error::Result;
use crate::fitting::elastic_constants::{QuickRelease, effective_passive_stiffness, pee_stiffness, see_stiffness};
use crate::model::{ActivationModel, HatzeCalciumParams, VanSoest1993Params};
use crate::muscle::contraction::vansoest1993::VanSoest1993;
use crate::muscle::effects::Effects;
use crate::muscle::unit::UnitRef;
use crate::muscle::{Contraction, MtcInput, build_activation};
use crate::numerics::brent_root;
use crate::protocol::ergometer::{ERGOMETER_FORMAT, ErgometerProtocol, LengthProgram, Stimulus, StimulusMeaning};
use crate::sim::ergometer::run_unit;

const R: Reference = Reference::Seed000;

/// Table 1's F_max (N) and l_CE,opt (m) of animals 1–3, as printed.
const TABLE1: [(f64, f64); 3] = [(13.39, 1.32e-2), (13.81, 1.23e-2), (12.28, 1.12e-2)];

/// The MTC optimum length of eq 2: l_MTC,opt = l_SEE,0 + l_CE,opt + √(F_max/k_SEE).
fn mtc_optimum(animal: usize) -> Result<(VanSoest1993, f64)> {
    let (hill, p) = VanSoest1993Params::van_zandwijk1996_rat(animal).ok_or_else(|| crate::Error::invalid("seed 000", "animal", format!("{animal}"), "use animal 1, 2 or 3"))?;
    let l = p.l_see0 + hill.optimal_fiber_length + (hill.max_isometric_force / p.k_see).sqrt();
    Ok((VanSoest1993::new(hill, p, 0.005), l))
}

/// Plateau mean, ripple (peak-to-peak / mean) over the train's last 100 ms, and the peak (N).
fn tetanus(model: &VanSoest1993, excitation: HatzeCalciumParams, l_mtc: f64, rate_hz: f64, train_s: f64, duration_s: f64) -> Result<(f64, f64, f64)> {
    let protocol = ErgometerProtocol {
        format: ERGOMETER_FORMAT.into(),
        name: format!("{rate_hz} Hz"),
        duration_s,
        dt_s: 2e-5,
        record_every: 5,
        stimulus_is: StimulusMeaning::Excitation,
        length: LengthProgram::Isometric { length_m: l_mtc },
        // Eq A3: 1 ms half-sine pulses.
        stimulus: Stimulus::PulseTrain { rate_hz, on_s: 0.05, off_s: 0.05 + train_s, pulse_s: 1e-3, amplitude: 1.0 },
    };
    protocol.check("seed 000 check")?;
    let act = build_activation(&ActivationModel::HatzeCalcium(excitation), &Default::default(), protocol.dt_s, "seed 000", "hatze")?;
    let fx = Effects::default();
    let r = run_unit(UnitRef { contraction: model, activation: &act, effects: &fx }, &protocol)?;
    let f = r.force();
    let peak = f.iter().cloned().fold(0.0, f64::max);
    let w: Vec<f64> = r.time.iter().zip(&f).filter(|(t, _)| **t >= 0.45 && **t < 0.55).map(|(_, f)| *f).collect();
    if w.is_empty() {
        return Ok((0.0, f64::NAN, peak));
    }
    let (lo, hi) = (w.iter().cloned().fold(f64::MAX, f64::min), w.iter().cloned().fold(0.0, f64::max));
    let mean = w.iter().sum::<f64>() / w.len() as f64;
    Ok((mean, (hi - lo) / mean, peak))
}

/// §2.3.1's experiments run on animal 1's MTC: quick releases from an 80 Hz-like
/// tetanus (full activation, MTC optimum + 2 mm as the paper's releases) give k_SEE
/// by eq 1; passive forces give k_eff and, with that k_SEE, k_PEE by eq 3.
fn elastic_constants_from_experiments(out: &mut Vec<Check>) -> Result<()> {
    let (m, l_opt_mtc) = mtc_optimum(1)?;
    let l0 = l_opt_mtc + 2e-3;
    let (t0, ramp) = (2e-3, 1e-5);
    let mut releases = Vec::new();
    for dl in [0.2e-3, 0.4e-3, 0.6e-3, 0.8e-3] {
        let protocol = ErgometerProtocol {
            format: ERGOMETER_FORMAT.into(),
            name: "quick release".into(),
            duration_s: t0 + ramp,
            dt_s: 1e-6,
            record_every: 1,
            stimulus_is: StimulusMeaning::Activation,
            length: LengthProgram::Ramp { from_m: l0, to_m: l0 - dl, start_s: t0, duration_s: ramp },
            stimulus: Stimulus::Constant { level: 1.0 },
        };
        protocol.check("seed 000 quick release")?;
        let r = crate::sim::ergometer::run(&m, &crate::muscle::ActivationDynamics::Direct, &protocol)?;
        let f = r.force();
        let before = r.time.iter().position(|t| *t >= t0 - 1e-9).map(|i| f[i]).unwrap_or(f64::NAN);
        let after = *f.last().unwrap_or(&f64::NAN);
        releases.push(QuickRelease { force_n: before, length_change_m: dl, force_drop_n: before - after });
    }
    let k_see = see_stiffness(&releases)?;
    let p = m.params;
    let note = "releases of 0.2–0.8 mm in 10 µs from full activation at MTC optimum + 2 mm, ΔF at the end of the release (the CE shortens meanwhile, as in the experiment)";
    out.push(
        Check::new(R, "animal 1: k_SEE fitted by eq 1 to simulated quick releases", "van Zandwijk 1996 §2.3.1, eq 1; Table 1 k_SEE", p.k_see, k_see, "N/m²", Tolerance::Relative(0.02)).with_note(note),
    );
    // Passive forces (unstimulated: q_min 1e-9) 2–5 mm beyond the series slack length.
    let (hill, vs) = (m.hill, m.params);
    let passive = VanSoest1993::new(hill, vs, 1e-9);
    let mut samples = Vec::new();
    for mm in [2.0, 3.0, 4.0, 5.0] {
        let length = vs.l_see0 + vs.l_pee0 + mm * 1e-3;
        let input = MtcInput { length, speed: 0.0, activation: 0.0 };
        let x = passive.equilibrium(&input)?;
        samples.push((length, passive.evaluate(&input, x).1.force));
    }
    let (k_eff, _) = effective_passive_stiffness(&samples)?;
    out.push(
        Check::new(
            R,
            "animal 1: k_PEE from the passive MTC's k_eff by eq 3, with the fitted k_SEE",
            "van Zandwijk 1996 §2.3.1, eq 3; Table 1 k_PEE",
            p.k_pee,
            pee_stiffness(k_eff, k_see)?,
            "N/m²",
            Tolerance::Relative(0.02),
        )
        .with_note("passive MTC forces 2–5 mm beyond l_SEE,0 + l_PEE,0, F = k_eff (L − L₀)² fitted"),
    );
    Ok(())
}

/// The seed 000 checks.
pub fn checks() -> Result<Vec<Check>> {
    let mut out = Vec::new();
    elastic_constants_from_experiments(&mut out)?;
    for (k, (fmax, lopt)) in TABLE1.iter().enumerate() {
        let animal = k + 1;
        let (m, l) = mtc_optimum(animal)?;
        let input = MtcInput { length: l, speed: 0.0, activation: 1.0 };
        let x = m.equilibrium(&input)?;
        let (_, o) = m.evaluate(&input, x);
        out.push(Check::new(
            R,
            format!("animal {animal}: isometric force at the MTC optimum, full activation"),
            "van Zandwijk 1996 Table 1 (F_max) with eq 2",
            *fmax,
            o.force,
            "N",
            Tolerance::Relative(1e-6),
        ));
        out.push(Check::new(R, format!("animal {animal}: CE length there"), "van Zandwijk 1996 Table 1 (l_CE,opt) with eq 2", *lopt, x, "m", Tolerance::Relative(1e-6)));
    }
    let (m, l_opt_mtc) = mtc_optimum(1)?;
    let (hill, p) = (m.hill, m.params);
    let (f0, lopt) = (hill.max_isometric_force, hill.optimal_fiber_length);
    // van Soest & Bobbert 1993's Hill constants (audit D4): a = q a_rel F_max, b(q) = b_rel l_opt/(1 + e^{−22(q − q₀,b)}),
    // so the zero-force speed b F₀/a is b(q)/a_rel: b_rel l_opt/a_rel at q = 1 (to 3e-9), not halved at q = 0.5.
    let q0b = ((1.0f64 / 0.1 - 1.0).ln() + 22.0 * 0.005) / 22.0;
    let b_of = |q: f64| p.b_rel * lopt / (1.0 + (-22.0 * (q - q0b)).exp());
    let vsb = "van Soest & Bobbert 1993 (seed 000's MTC): a = q a_rel F_max, b(q) = b_rel l_opt/(1 + e^{−22(q − q₀,b)}); Table 1 a_rel 0.20, b_rel 3.15 Hz";
    for q in [1.0, 0.5] {
        let v = -m.ce_velocity(q * f0, m.hill_constants(q, lopt), 0.0);
        out.push(Check::new(R, format!("animal 1: zero-force CE shortening speed at q = {q}"), vsb, b_of(q) / p.a_rel, v, "m/s", Tolerance::Relative(1e-9)));
    }
    let ab = m.hill_constants(1.0, lopt);
    out.push(Check::new(
        R,
        "animal 1: CE force at fast lengthening (v = 1 m/s) / F₀",
        "van Zandwijk 1996 §2.1.1: force approaches 1.5 F₀ in lengthening",
        1.5,
        m.ce_force(f0, ab, 1.0) / f0,
        "",
        Tolerance::Absolute(0.02),
    ));
    // Eq 1 (quick release): ΔF = −k_SEE Δl² + 2 √(F k_SEE) Δl, at F = F_max, Δl = 0.3 mm.
    let dl = 0.3e-3;
    let l_see = p.l_see0 + (f0 / p.k_see).sqrt();
    let df = f0 - m.f_see(l_see - dl);
    out.push(Check::new(
        R,
        "animal 1: force drop of a 0.3 mm quick release from F_max",
        "van Zandwijk 1996 eq 1 with Table 1 k_SEE",
        -p.k_see * dl * dl + 2.0 * (f0 * p.k_see).sqrt() * dl,
        df,
        "N",
        Tolerance::Relative(1e-9),
    ));
    // Eq 3: the passive MTC is SEE and PEE in series; k_eff = k_SEE k_PEE / (k_SEE + k_PEE + 2 √(k_SEE k_PEE)).
    let k_eff = p.k_see * p.k_pee / (p.k_see + p.k_pee + 2.0 * (p.k_see * p.k_pee).sqrt());
    let l_passive = p.l_see0 + p.l_pee0 + 3e-3;
    let balance = |lce: f64| m.f_see(l_passive - lce) - m.f_pee(lce);
    let lce = brent_root(&balance, p.l_pee0, l_passive - p.l_see0, 1e-15, "seed 000 passive balance")?;
    let measured_k = m.f_pee(lce) / (l_passive - p.l_see0 - p.l_pee0).powi(2);
    out.push(Check::new(
        R,
        "animal 1: effective spring constant of the passive MTC, 3 mm beyond slack",
        "van Zandwijk 1996 eq 3 with Table 1 k_SEE, k_PEE",
        k_eff,
        measured_k,
        "N/m²",
        Tolerance::Relative(1e-9),
    ));
    // Fig 9: 80 Hz is (virtually) maximal and fused; 20 Hz is unfused; the plateau rises with the rate.
    let mut plateaus = Vec::new();
    for rate in [20.0, 40.0, 60.0, 80.0] {
        plateaus.push(tetanus(&m, HatzeCalciumParams::van_zandwijk1996_modified(), l_opt_mtc, rate, 0.5, 0.6)?);
    }
    let note = "Table 2 modified-model excitation parameters (fitted to animal 1's twitch), 1 ms half-sine pulses (eq A3), plateau = the train's last 100 ms";
    out.push(
        Check::new(R, "80 Hz tetanus plateau / F_max", "van Zandwijk 1996 §2.2.2 and Fig 9: 80 Hz gives a virtually maximal tetanus", 0.85, plateaus[3].0 / f0, "", Tolerance::AtLeast).with_note(note),
    );
    out.push(Check::new(R, "80 Hz tetanus ripple (peak-to-peak / plateau)", "van Zandwijk 1996 Fig 9: 80 Hz is fused (ripple bound 5 %)", 0.05, plateaus[3].1, "", Tolerance::AtMost).with_note(note));
    out.push(
        Check::new(R, "20 Hz tetanus ripple (peak-to-peak / plateau)", "van Zandwijk 1996 Fig 9: 20 Hz is unfused (ripple above 5 %)", 0.05, plateaus[0].1, "", Tolerance::AtLeast).with_note(note),
    );
    let rises = plateaus.windows(2).filter(|w| w[1].0 > w[0].0).count();
    out.push(
        Check::new(R, "rate steps 20→40→60→80 Hz at which the plateau rises", "van Zandwijk 1996 Fig 9: force rises with stimulation rate", 3.0, rises as f64, "", Tolerance::Absolute(0.0))
            .with_note(note),
    );
    // §3.2 / Figs 9–10: the standard model (Hatze's relation A4, Table 2 standard values) run the same
    // way predicts the high-rate tetanus less well than the modified one, and both stay below F_max at 80 Hz.
    let standard = tetanus(&m, HatzeCalciumParams::van_zandwijk1996_standard(), l_opt_mtc, 80.0, 0.5, 0.6)?;
    let note = "Table 2 standard-model excitation parameters with Table A1's relation (A4), run dynamically like the modified model";
    out.push(
        Check::new(R, "standard model: 80 Hz plateau / F_max", "van Zandwijk 1996 §3.2: both models underestimate tetanic force at 80 Hz", 1.0, standard.0 / f0, "", Tolerance::AtMost).with_note(note),
    );
    out.push(
        Check::new(
            R,
            "80 Hz plateau, modified − standard model / F_max",
            "van Zandwijk 1996 §3.2, Fig 9: the modified model predicts high-rate forces better",
            0.0,
            (plateaus[3].0 - standard.0) / f0,
            "",
            Tolerance::AtLeast,
        )
        .with_note(note),
    );
    Ok(out)
}
