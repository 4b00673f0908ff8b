//! Seed 001: Kosterina, Wang, Eriksson & Arndt 2012 (Biomech Model
//! Mechanobiol), the Günther et al. 2007 / Haeufle et al. 2014 MTC with the
//! paper's Table 1 mouse-soleus parameters, and its state-space method.

use super::{Check, Reference, Tolerance, hill};
use crate::analysis::{StateSpaceOptions, state_space};
use crate::error::Result;
use crate::model::{Haeufle2014Params, HatzeGammaParams};
use crate::muscle::ActivationDynamics;
use crate::muscle::activation::hatze::gamma_step;
use crate::muscle::contraction::haeufle2014::Haeufle2014;
use crate::protocol::ergometer::{ERGOMETER_FORMAT, ErgometerProtocol, LengthProgram, Stimulus, StimulusMeaning};
use crate::sim::ergometer::run;

const R: Reference = Reference::Seed001;

/// Table 2, SOL: τ₀ = 0.076 ± 0.018 s, τ₁ = 0.100 ± 0.025 s (mean ± SD, n = 5–6).
const TAU0: (f64, f64) = (0.076, 0.018);
const TAU1: (f64, f64) = (0.100, 0.025);
/// §3: t_Δ = 0.037 ± 0.012 s for SOL isometric contractions.
const T_DELTA: (f64, f64) = (0.037, 0.012);

/// Table 1 and the Günther/Haeufle MTC constants.
fn model_constants(out: &mut Vec<Check>) -> Result<()> {
    // The Günther/Haeufle MTC's derived constants, against Haeufle et al. 2014's ESM (muscle_param_mus01.m).
    let mus01 = Haeufle2014::new(hill(1420.0, 0.092, 0.172, 0.0), Haeufle2014Params::mus01(), 0.005);
    let src = "Haeufle 2014 ESM muscle_param_mus01.m (the MTC of Kosterina 2012 eq 7)";
    let d = mus01.derived;
    out.push(Check::new(R, "mus01: PEE stiffness K_PEE", src, 8.144e6, d.k_pee, "N/m^ν", Tolerance::Relative(5e-4)));
    out.push(Check::new(R, "mus01: nonlinear SEE stiffness K_SEE,nl", src, 1.243e8, d.k_see_nl, "N/m^ν", Tolerance::Relative(5e-4)));
    out.push(Check::new(R, "mus01: linear SEE stiffness K_SEE,l", src, 1.943e5, d.k_see_l, "N/m", Tolerance::Relative(5e-4)));
    out.push(Check::new(R, "mus01: maximal serial damping d_SE,max", src, 514.5, d.d_se_max, "N s/m", Tolerance::Relative(5e-4)));
    // Table 1 SOL: A_rel,0 0.1, B_rel,0 1/s → zero force at v = −B_rel,0/A_rel,0 l_opt = −10 l_opt/s (q = 1).
    let lm = 0.010;
    let sol = Haeufle2014::new(hill(1.0, 0.6 * lm, 0.4 * lm, 0.0), Haeufle2014Params::kosterina2012_soleus(), 0.005);
    let lopt = 0.6 * lm;
    let v0 = crate::numerics::brent_root(&|v: f64| sol.ce_force(lopt, v, 1.0), -20.0 * lopt, -lopt, 1e-14, "seed 001 v_max")?;
    out.push(Check::new(
        R,
        "SOL: zero-force CE shortening speed at q = 1 / l_opt",
        "Kosterina 2012 Table 1 (A_rel,0 0.1, B_rel,0 1 s⁻¹), Günther 2007 Hill relation",
        10.0,
        -v0 / lopt,
        "1/s",
        Tolerance::Relative(1e-9),
    ));
    // Table 1 SOL SEE: its nonlinear part ends at (1 + ΔU_SEE,nll) l_SEE,0 with force ΔF_SEE,0 = 2 F₀.
    let p = sol.params;
    out.push(Check::new(
        R,
        "SOL: SEE force at the end of its nonlinear region / F₀",
        "Kosterina 2012 Table 1 (ΔU_SEE,nll 0.1825, ΔF_SEE,0 = 2 F₀)",
        2.0,
        sol.f_see((1.0 + p.du_see_nll) * 0.4 * lm),
        "",
        Tolerance::Relative(1e-9),
    ));
    out.push(Check::new(R, "SOL: PEE force at l_CE = (1 + ΔW_des) l_opt / F₀", "Kosterina 2012 Table 1 (ΔW_des 0.3, F_PEE 1)", 1.0, sol.f_pee((1.0 + p.dw_des) * lopt), "", Tolerance::Relative(1e-9)));

    Ok(())
}

/// The state-space method on analytic first-order histories.
fn state_space_method(out: &mut Vec<Check>) -> Result<()> {
    // The state-space method (§2.3) on first-order force histories: slope −1/τ.
    let dt = 0.002;
    let t: Vec<f64> = (0..600).map(|i| i as f64 * dt).collect();
    let f: Vec<f64> = t
        .iter()
        .map(|&t| {
            if t < 0.1 {
                0.0
            } else if t < 0.7 {
                5.0 * (1.0 - (-(t - 0.1) / 0.05f64).exp())
            } else {
                5.0 * (1.0 - (-0.6 / 0.05f64).exp()) * (-(t - 0.7) / 0.08f64).exp()
            }
        })
        .collect();
    let ss = state_space(&t, &f, 0.1, 0.7, &StateSpaceOptions::default())?;
    let note = "analytic: F = 5(1 − e^{−t/0.05}) then decay e^{−t/0.08}, sampled at 500 Hz as the paper, 60 Hz Butterworth";
    out.push(
        Check::new(
            R,
            "state-space rise time constant of an exponential rise (τ = 0.05 s)",
            "Kosterina 2012 §2.3 (F–dF/dt straight line, slope −1/τ₀)",
            0.05,
            ss.rise.tau,
            "s",
            Tolerance::Relative(0.02),
        )
        .with_note(note),
    );
    out.push(
        Check::new(R, "state-space fall time constant of an exponential decay (τ = 0.08 s)", "Kosterina 2012 §2.3 (slope −1/τ₁)", 0.08, ss.fall.tau, "s", Tolerance::Relative(0.02)).with_note(note),
    );

    Ok(())
}

/// The SOL model in an isometric tetanus against Table 2 and §3.
fn soleus_tetanus(out: &mut Vec<Check>) -> Result<()> {
    let lm = 0.010;
    // The SOL model in an isometric tetanus, activation rising with τ₀ and falling with τ₁ (Table 2):
    // the force's time constants and t_Δ against Table 2 / §3's muscles (mean ± 2 SD, n = 5–6).
    let (on, off) = (0.1, 0.7);
    let dt = 5e-4;
    let times: Vec<f64> = (0..=2400).map(|i| i as f64 * dt).collect();
    let q_off = 1.0 - (-(off - on) / TAU0.0).exp();
    let level: Vec<f64> = times
        .iter()
        .map(|&t| {
            if t < on {
                0.0
            } else if t < off {
                1.0 - (-(t - on) / TAU0.0).exp()
            } else {
                q_off * (-(t - off) / TAU1.0).exp()
            }
        })
        .collect();
    let protocol = ErgometerProtocol {
        format: ERGOMETER_FORMAT.into(),
        name: "SOL isometric tetanus".into(),
        duration_s: 1.2,
        dt_s: 1e-4,
        record_every: 20, // 500 Hz, the paper's sampling rate
        stimulus_is: StimulusMeaning::Activation,
        length: LengthProgram::Isometric { length_m: lm },
        stimulus: Stimulus::Table { time_s: times, level },
    };
    protocol.check("seed 001 check")?;
    let sol = Haeufle2014::new(hill(1.0, 0.6 * lm, 0.4 * lm, 0.0), Haeufle2014Params::kosterina2012_soleus(), 0.005);
    let res = run(&sol, &ActivationDynamics::Direct, &protocol)?;
    let ss = state_space(&res.time, &res.force(), on, off, &StateSpaceOptions::default())?;
    let note = "Table 1 SOL MTC (F₀ 1 N, l_m 10 mm: the time constants do not depend on them); activation fed in as first order with Table 2's τ₀, τ₁; passes within 2 SD of the muscles";
    out.push(
        Check::new(R, "SOL model: isometric force rise time constant τ₀", "Kosterina 2012 Table 2 (SOL 0.076 ± 0.018 s)", TAU0.0, ss.rise.tau, "s", Tolerance::Absolute(2.0 * TAU0.1)).with_note(note),
    );
    out.push(Check::new(
        R,
        "SOL model: isometric force rise time constant / the activation's",
        "Kosterina 2012 §3: the SEE (40 % of l_m) slows the isometric force rise, the model's time constant \"approximately 40 % longer\"",
        1.4,
        ss.rise.tau / TAU0.0,
        "",
        Tolerance::Absolute(0.1),
    ));
    out.push(
        Check::new(R, "SOL model: isometric force fall time constant τ₁", "Kosterina 2012 Table 2 (SOL 0.100 ± 0.025 s)", TAU1.0, ss.fall.tau, "s", Tolerance::Absolute(2.0 * TAU1.1)).with_note(note),
    );
    out.push(
        Check::new(R, "SOL model: time of the maximal force rate of rise t_Δ", "Kosterina 2012 §3 (SOL 0.037 ± 0.012 s)", T_DELTA.0, ss.t_delta, "s", Tolerance::Absolute(2.0 * T_DELTA.1))
            .with_note(note),
    );
    Ok(())
}

/// The seed 001 checks.
pub fn checks() -> Result<Vec<Check>> {
    let mut out = Vec::new();
    model_constants(&mut out)?;
    state_space_method(&mut out)?;
    soleus_tetanus(&mut out)?;
    activation_rates(&mut out);
    Ok(out)
}

/// Table 1's β_q = τ₀/τ₁ on Hatze's γ dynamics: γ rises with τ₀ and falls with τ₁ (Table 2, SOL).
fn activation_rates(out: &mut Vec<Check>) {
    let p = HatzeGammaParams::kosterina2012(TAU0.0, TAU1.0);
    let dt = 1e-4;
    let (on, off, end) = (0.0, 0.6, 1.2);
    let n = (end / dt) as usize;
    let (mut gamma, mut series) = (0.0, Vec::with_capacity(n + 1));
    series.push(gamma);
    for k in 0..n {
        let t = k as f64 * dt;
        let sigma = if t >= on && t < off { 1.0 } else { 0.0 };
        gamma = gamma_step(&p, gamma, sigma, sigma, dt);
        series.push(gamma);
    }
    let i_off = (off / dt).round() as usize;
    let rise = series.iter().position(|g| *g >= 1.0 - (-1.0f64).exp()).map(|i| i as f64 * dt).unwrap_or(f64::NAN);
    let target = series[i_off] * (-1.0f64).exp();
    let fall = series[i_off..].iter().position(|g| *g <= target).map(|i| i as f64 * dt).unwrap_or(f64::NAN);
    let src = "Kosterina 2012 Table 1: β_q = τ₀/τ₁ (after Günther 2007 eq 1), Table 2 SOL τ₀ 0.076 s, τ₁ 0.100 s";
    out.push(Check::new(R, "Hatze γ with Kosterina's rates: 63.2 % rise time", src, TAU0.0, rise, "s", Tolerance::Absolute(2.0 * dt)));
    out.push(Check::new(R, "Hatze γ with Kosterina's rates: fall to 1/e", src, TAU1.0, fall, "s", Tolerance::Absolute(2.0 * dt)));
}
