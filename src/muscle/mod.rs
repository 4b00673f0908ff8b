//! Muscle stage: excitation → activation → contraction, with named effects.
//! Knows nothing of the rigid-body plant or of protocols.

pub mod activation;
pub mod contraction;
pub mod effects;
pub mod feldman;
pub mod unit;

pub use activation::ActivationDynamics;
pub use contraction::{Contraction, Integrator, MtcInput, MtcOutput, integrate};
pub use unit::{MtcUnit, UnitState};

use crate::error::{Error, Result};
use crate::model::muscle_file::IsolatedMuscle;
use crate::model::params::{Arrangement, PassiveModel, Siebert2008Params, VanSoest1993Params};
use crate::model::{ActivationModel, CalciumRelation, ContractionModel, ContractionParams, EffectsConfig, FirstOrderActivation, HillParameters, Model, Mtc, Thelen2003Curves};

/// Hatze's minimum active state q₀ (Hatze 1977; Haeufle 2014 standard set), used
/// by the models whose activation is Hatze's q.
pub const HATZE_Q0: f64 = 0.005;

/// What a contraction model is built from: an MTC of a model or an isolated muscle.
#[derive(Debug, Clone, Copy)]
pub struct MuscleSpec<'a> {
    /// MTC name (for errors).
    pub name: &'a str,
    /// Shared Hill parameters.
    pub hill: HillParameters,
    /// Thelen curves (the source of the Hill-parameter mappings of other models).
    pub thelen2003: Thelen2003Curves,
    /// Model-specific parameter blocks.
    pub params: &'a ContractionParams,
    /// Minimum activation.
    pub a_min: f64,
}

impl<'a> MuscleSpec<'a> {
    /// The spec of a model's MTC.
    pub fn of_mtc(mtc: &'a Mtc) -> Self {
        Self { name: &mtc.name, hill: mtc.hill, thelen2003: mtc.thelen2003, params: &mtc.contraction_params, a_min: mtc.activation.a_min }
    }

    /// The spec of an isolated muscle.
    pub fn of_isolated(m: &'a IsolatedMuscle) -> Self {
        Self { name: &m.name, hill: m.hill, thelen2003: m.thelen2003, params: &m.contraction_params, a_min: m.activation.a_min }
    }
}

/// Build the contraction model `name` for MTC `mtc`.
pub fn build_contraction(mtc: &Mtc, name: ContractionModel, file: &str) -> Result<Box<dyn Contraction>> {
    build_contraction_from(&MuscleSpec::of_mtc(mtc), name, file)
}

/// Build the contraction model `name` from its parts.
pub fn build_contraction_from(mtc: &MuscleSpec<'_>, name: ContractionModel, file: &str) -> Result<Box<dyn Contraction>> {
    use ContractionModel as M;
    let p = mtc.params;
    let hill = mtc.hill;
    let a_min = mtc.a_min;
    // Audit defect D9: Haeufle 2014's closed-form CE velocity and Siebert 2008's elements are in line;
    // a pennated MTC runs without its pennation there, and the run's report says so.
    if hill.pennation_angle_at_optimal > 0.0 && matches!(name, M::Haeufle2014 | M::Siebert2008 | M::Siebert2008Cese | M::Siebert2008Linear | M::Mujoco) {
        crate::numerics::fallbacks::note("haeufle2014/siebert2008/mujoco have no pennation: pennated MTCs run in line (tendon force up to 1 − cos α₀ high)");
    }
    Ok(match name {
        M::Thelen2003 => Box::new(contraction::thelen2003::Thelen2003::new(hill, mtc.thelen2003, a_min)),
        M::DeGroote2016 => Box::new(contraction::degroote2016::DeGroote2016::new(hill, p.degroote2016.unwrap_or_default(), a_min)),
        M::Lloyd2003 | M::Lloyd2003Integrated | M::Lloyd2003Stiff => {
            use contraction::lloyd2003::{Lloyd2003, TendonVariant};
            let variant = match name {
                M::Lloyd2003 => TendonVariant::Equilibrium,
                M::Lloyd2003Integrated => TendonVariant::Integrated,
                _ => TendonVariant::Stiff,
            };
            Box::new(Lloyd2003::new(hill, p.lloyd2003.clone().unwrap_or_default(), variant, file, mtc.name)?)
        }
        M::Haeufle2014 => Box::new(contraction::haeufle2014::Haeufle2014::new(hill, p.haeufle2014.unwrap_or_default(), HATZE_Q0)),
        M::VanSoest1993 => Box::new(contraction::vansoest1993::VanSoest1993::new(hill, p.vansoest1993.unwrap_or_else(|| VanSoest1993Params::from_hill(&hill, &mtc.thelen2003)), HATZE_Q0)),
        M::Siebert2008 | M::Siebert2008Cese | M::Siebert2008Linear => {
            let (arr, passive) = match name {
                M::Siebert2008 => (Arrangement::CePe, PassiveModel::Nonlinear),
                M::Siebert2008Cese => (Arrangement::CeSe, PassiveModel::Nonlinear),
                _ => (Arrangement::CePe, PassiveModel::Linearised),
            };
            let params = match p.siebert2008 {
                Some(mut s) => {
                    if name != M::Siebert2008 {
                        s.arrangement = arr;
                        s.passive = passive;
                    }
                    s
                }
                None => Siebert2008Params::from_hill(&hill, &mtc.thelen2003, arr, passive),
            };
            Box::new(contraction::siebert2008::Siebert2008::new(hill, params, (0.0, 0.0), a_min))
        }
        M::Hof1981 => {
            let params = p.hof1981.ok_or_else(|| {
                Error::invalid(
                    file,
                    format!("mtcs[{}].hof1981", mtc.name),
                    "hof1981 is a joint-level (torque–angle) model and has no mapping from Hill parameters",
                    "add a [mtcs.hof1981] block (max_active_state, phi1, …; see models/muscles/hof1981_fig11.toml) or choose another model",
                )
            })?;
            let field = |f: &str| format!("mtcs[{}].hof1981.{f}", mtc.name);
            for (f, v) in [
                ("max_active_state", params.max_active_state),
                ("b", params.b),
                ("n", params.n),
                ("beta", params.beta),
                ("k", params.k),
                ("m_m", params.m_m),
                ("moment_arm", params.moment_arm),
                ("phi1_minus_phi2", params.phi1_minus_phi2),
            ] {
                if !(v.is_finite() && v > 0.0) {
                    return Err(Error::invalid(
                        file,
                        field(f),
                        format!("{v} is not a positive finite number"),
                        "Hof's gain max_active_state is subject-specific (N m at full activation): set it; the other constants are in Fig 11",
                    ));
                }
            }
            Box::new(contraction::hof1981::Hof1981::new(hill, params))
        }
        M::Mujoco => Box::new(contraction::mujoco::Mujoco::new(hill, p.mujoco.unwrap_or_default())),
    })
}

/// Build the activation dynamics `model` for step `dt` (`file`, `field` name it in errors).
pub fn build_activation(model: &ActivationModel, first_order: &FirstOrderActivation, dt: f64, file: &str, field: &str) -> Result<ActivationDynamics> {
    Ok(match model {
        ActivationModel::Direct => ActivationDynamics::Direct,
        ActivationModel::FirstOrder => ActivationDynamics::FirstOrder(activation::FirstOrder { params: *first_order }),
        ActivationModel::Buchanan(p) => ActivationDynamics::Buchanan(activation::BuchananFilter::new(p, dt, file, field)?),
        ActivationModel::HatzeCalcium(p) => {
            for (n, v) in [("h1", p.h1), ("h2", p.h2), ("h3", p.h3), ("h4", p.h4), ("h5", p.h5)] {
                if !(v.is_finite() && v > 0.0) {
                    return Err(Error::invalid(file, format!("{field}.{n}"), format!("{v} is not positive"), "Hatze's rate constants are positive (seed 000 Table 2)"));
                }
            }
            match p.relation {
                // ρ*(m) = (m̂^s − 1)/((m̂/m)^s − 1) (seed 000 eq A4) diverges at m = m̂; m is evaluated on [0.3, 2].
                CalciumRelation::Standard { q0, rho2, m_hat, s } => {
                    if !(m_hat.is_finite() && m_hat > 2.0) {
                        return Err(Error::invalid(
                            file,
                            format!("{field}.relation.m_hat"),
                            format!("m̂ = {m_hat}: ρ*(m) divides by zero at m = m̂, inside the CE-length range [0.3, 2] the relation is evaluated on"),
                            "give m̂ > 2 (seed 000 Table A1: 2.90)",
                        ));
                    }
                    if !(s.is_finite() && s > 0.0 && rho2 >= 1.0 && (0.0..1.0).contains(&q0)) {
                        return Err(Error::invalid(
                            file,
                            format!("{field}.relation"),
                            format!("s = {s}, ρ₂ = {rho2}, q₀ = {q0}"),
                            "give s > 0, ρ₂ ≥ 1 and q₀ in [0, 1) (seed 000 Table A1: s 1, ρ₂ 1.05, q₀ 0.005)",
                        ));
                    }
                }
                // c₀ = b₁ (m − b₂) (eq A6) vanishes at m = b₂.
                CalciumRelation::Modified { b1, b2, r } => {
                    if !(b1.is_finite() && b1 != 0.0 && b2.is_finite() && b2 > 2.0 && r.is_finite()) {
                        return Err(Error::invalid(
                            file,
                            format!("{field}.relation"),
                            format!("b₁ = {b1}, b₂ = {b2}, r = {r}: c₀ = b₁(m − b₂) must not vanish on the CE-length range [0.3, 2]"),
                            "give b₁ ≠ 0 and b₂ > 2 (seed 000 Table A1: b₁ −1.07e-6, b₂ 2.34, r −3.04)",
                        ));
                    }
                }
            }
            ActivationDynamics::HatzeCalcium(*p)
        }
        ActivationModel::HatzeGamma(p) => {
            if !(p.m > 0.0 && p.k > 1.0 && p.nu > 0.0 && p.c * p.eta > 0.0) {
                return Err(Error::invalid(file, field, "m, c·η and ν must be positive and k > 1", "use the standard set: m 11.3, c 1.37e-4, η 5.27e4, k 2.9, q0 0.005, ν 3"));
            }
            if !(p.beta_q > 0.0 && p.beta_q.is_finite()) {
                return Err(Error::invalid(
                    file,
                    format!("{field}.beta_q"),
                    format!("{} is not a positive rate ratio", p.beta_q),
                    "give β_q = τ₀/τ₁ > 0 (Kosterina 2012 SOL: 0.076/0.100 = 0.76), or 1 for Hatze's single rate",
                ));
            }
            ActivationDynamics::HatzeGamma(*p)
        }
        ActivationModel::Hof(p) => {
            if !(p.tau2 >= 0.0 && p.tau3 > 0.0) {
                return Err(Error::invalid(file, field, "τ₂ must be ≥ 0 and τ₃ > 0", "seed 002 Fig 11: tau2 = 0.030, tau3 = 0.060"));
            }
            ActivationDynamics::Hof(*p)
        }
    })
}

/// Refuse two components that model the same thing twice (audit defect D9):
/// the `delay` effect on top of Buchanan's own delay d, and
/// `length_dependent_activation` in Lloyd & Besier's form on a `lloyd2003*`
/// contraction that already shifts l_opt(a) by its `percentage_change`.
pub fn check_stacking(contraction: ContractionModel, params: &ContractionParams, activation: &ActivationModel, effects: &EffectsConfig, file: &str, field: &str) -> Result<()> {
    if let (Some(d), ActivationModel::Buchanan(b)) = (&effects.delay, activation)
        && d.delay_s > 0.0
        && b.delay_s > 0.0
    {
        return Err(Error::invalid(
            file,
            format!("{field}.effects.delay"),
            format!("the delay effect ({} s) would add to Buchanan's own delay d = {} s", d.delay_s, b.delay_s),
            "keep one: set the Buchanan block's delay_s = 0, or remove [effects.delay]",
        ));
    }
    if let Some(l) = &effects.length_dependent_activation {
        let shift = params.lloyd2003.as_ref().map(|p| p.percentage_change).unwrap_or_else(|| crate::model::Lloyd2003Params::default().percentage_change);
        if matches!(contraction, ContractionModel::Lloyd2003 | ContractionModel::Lloyd2003Integrated | ContractionModel::Lloyd2003Stiff)
            && l.form == crate::model::params::LengthDependenceForm::LloydBesier
            && shift != 0.0
        {
            return Err(Error::invalid(
                file,
                format!("{field}.effects.length_dependent_activation"),
                format!("Lloyd & Besier's l_opt(a) would apply twice: the lloyd2003 contraction already shifts l_opt by percentage_change = {shift}"),
                "keep one: set lloyd2003.percentage_change = 0, or remove [effects.length_dependent_activation]",
            ));
        }
    }
    Ok(())
}

/// Check an MTC's effect parameters (`file`, `field` name them in errors).
pub fn check_effects(e: &EffectsConfig, file: &str, field: &str) -> Result<()> {
    let bad = |n: &str, msg: String, fix: &str| Err(Error::invalid(file, format!("{field}.{n}"), msg, fix));
    if let Some(h) = &e.history
        && (!(h.k_shortening.is_finite() && h.k_stretch.is_finite()) || [h.tau_shortening_s, h.tau_stretch_s].iter().flatten().any(|t| !(*t > 0.0)))
    {
        return bad("history", "K must be finite and τ positive".into(), "e.g. k_shortening = -3.0, k_stretch = -3.0 (1/m)");
    }
    if let Some(f) = &e.emg_floor
        && !(f.level.is_finite() && (0.0..crate::model::EmgFloorParams::MAX_LEVEL).contains(&f.level))
    {
        return bad("emg_floor.level", format!("{}", f.level), "give the noise amplitude as a fraction of the MVC amplitude, in [0, 0.5), e.g. 0.02");
    }
    if let Some(d) = &e.delay
        && !(d.delay_s.is_finite() && (0.0..=0.5).contains(&d.delay_s))
    {
        return bad("delay.delay_s", format!("{} s", d.delay_s), "give a delay between 0 and 0.5 s");
    }
    if let Some(f) = &e.fatigue
        && !(f.f >= 0.0 && f.r >= 0.0 && f.rest_multiplier >= 0.0)
    {
        return bad("fatigue", "rates must be ≥ 0".into(), "elbow: f = 0.00912, r = 0.00094 (1/s)");
    }
    if let Some(p) = &e.potentiation
        && !(p.gain >= 0.0 && p.tau_on_s > 0.0 && p.tau_off_s > 0.0)
    {
        return bad("potentiation", "gain must be ≥ 0 and time constants > 0".into(), "e.g. gain = 0.716, tau_on_s = 2, tau_off_s = 120");
    }
    if let Some(l) = &e.length_dependent_activation
        && !(l.c_eta > 0.0 && l.k > 1.0 && l.nu > 0.0)
    {
        return bad("length_dependent_activation", "c_eta, ν must be positive and k > 1".into(), "use the defaults (c_eta 7.2199, k 2.9, ν 3, q0 0.005)");
    }
    Ok(())
}

/// Build every MTC's muscle for step `dt`; `override_model` replaces each MTC's contraction model.
pub fn build(model: &Model, override_model: Option<ContractionModel>, dt: f64) -> Result<Vec<MtcUnit>> {
    model
        .mtcs
        .iter()
        .map(|m| {
            let name = override_model.unwrap_or(m.contraction);
            let file = if override_model.is_some() { "<muscle model override>" } else { "model.toml" };
            check_effects(&m.effects, "model.toml", &format!("mtcs[{}].effects", m.name))?;
            check_stacking(name, &m.contraction_params, &m.activation_model, &m.effects, file, &format!("mtcs[{}]", m.name))?;
            let activation = build_activation(&m.activation_model, &m.activation, dt, "model.toml", &format!("mtcs[{}].activation_dynamics", m.name))?;
            let effects = effects::Effects::new(m.effects, activation.steady_state(0.0));
            Ok(MtcUnit { contraction: build_contraction(m, name, file)?, activation, effects })
        })
        .collect()
}

/// Build an isolated muscle's pipeline for step `dt`, optionally with another contraction model.
pub fn build_isolated(m: &IsolatedMuscle, override_model: Option<ContractionModel>, dt: f64, file: &str) -> Result<MtcUnit> {
    let name = override_model.unwrap_or(m.contraction);
    check_effects(&m.effects, file, "effects")?;
    check_stacking(name, &m.contraction_params, &m.activation_model, &m.effects, file, "muscle")?;
    let activation = build_activation(&m.activation_model, &m.activation, dt, file, "activation_dynamics")?;
    let effects = effects::Effects::new(m.effects, activation.steady_state(0.0));
    Ok(MtcUnit { contraction: build_contraction_from(&MuscleSpec::of_isolated(m), name, file)?, activation, effects })
}
