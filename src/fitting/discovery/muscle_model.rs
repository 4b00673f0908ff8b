//! Step 1b of discovery: which published muscle model the data's muscles
//! follow. Not an effect but the model's structure: a session recorded
//! from muscles (or another simulator's) whose curves differ from the
//! model's own leaves a misfit that no effect can remove and that every
//! effect then competes to absorb (DISCOVERY.md §4).
//!
//! The model is refitted with each other muscle model of [`FAMILIES`], the
//! Hill parameters kept and the curves the family's own published ones (as
//! OpenSim's `DeGrooteFregly2016Muscle::replaceMuscles` carries F_max, l_opt,
//! l_ts, the pennation and V_max over), unweighted and from the same start
//! as the baseline; a family is taken when its held-out error passes the
//! same test as an effect's (gain ≥ `min_gain`, paired z ≥ `z_threshold`,
//! the validation trials no worse). The comparison runs before the torque
//! error model is fitted, so that model is fitted to the residuals of the
//! muscles the data follow.

use serde::Serialize;

use super::DiscoveryOptions;
use super::cross_validation::{Paired, paired};
use super::mean_rmse;
use super::selection::{Selection, VALIDATION_TOLERANCE};
use crate::error::Result;
use crate::fitting::calibration::{CalibrationConfig, CalibrationResult, ReplayTrial, calibrate_replays};
use crate::model::{ContractionModel, Model};

/// The muscle models compared: OpenSim's two for joint-level work with an
/// elastic tendon (Thelen 2003, J Biomech Eng 125:70; De Groote et al. 2016,
/// Ann Biomed Eng 44:2922). An MTC in any other model is left as it is, and
/// a model with such an MTC is not switched.
pub const FAMILIES: [ContractionModel; 2] = [ContractionModel::Thelen2003, ContractionModel::DeGroote2016];

/// The baseline refitted in another muscle model, against the model as given.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct MuscleModelTest {
    /// The model's own muscle model (its first MTC's).
    pub from: ContractionModel,
    /// The muscle model tried.
    pub to: ContractionModel,
    /// Held-out comparison with the model as given (unweighted fits).
    pub held_out: Paired,
    /// Mean calibration RMSE as given and in `to` (N m).
    pub calibration_rmse: (f64, f64),
    /// Mean validation RMSE as given and in `to` (N m).
    pub validation_rmse: (f64, f64),
    /// Passes the effects' test: the model is switched to `to`.
    pub passes: bool,
}

/// `model` with every MTC switched to `family`: the Hill parameters and
/// the file's parameter blocks kept, the curves the family's own.
pub fn switched(model: &Model, family: ContractionModel) -> Model {
    let mut m = model.clone();
    for mtc in &mut m.mtcs {
        mtc.contraction = family;
    }
    for f in &mut m.file.mtcs {
        f.contraction = Some(family);
    }
    m
}

/// The families of [`FAMILIES`] to try on `model`: none unless every MTC is
/// in one of them; then each that is not every MTC's already.
pub fn alternatives(model: &Model) -> Vec<ContractionModel> {
    if model.mtcs.is_empty() || !model.mtcs.iter().all(|m| FAMILIES.contains(&m.contraction)) {
        return Vec::new();
    }
    FAMILIES.iter().copied().filter(|f| !model.mtcs.iter().all(|m| m.contraction == *f)).collect()
}

/// What [`choose`] returns: the model discovery goes on with, its unweighted
/// baseline, and every family's test.
pub(super) struct Choice {
    /// The model as given, or switched to the family that passed.
    pub model: Model,
    /// Its unweighted baseline fit.
    pub unweighted: CalibrationResult,
    /// The family switched to.
    pub switched_to: Option<ContractionModel>,
    /// Every family tried.
    pub tests: Vec<MuscleModelTest>,
}

/// Compare the unweighted baseline `given` of `model` with the same
/// calibration in every alternative family, on the unweighted `replays`.
pub(super) fn choose(
    model: &Model,
    replays: &[ReplayTrial],
    fitted: &[bool],
    base_cfg: &CalibrationConfig,
    given: CalibrationResult,
    options: &DiscoveryOptions,
    progress: &dyn Fn(&str),
) -> Result<Choice> {
    let families = alternatives(model);
    if families.is_empty() {
        return Ok(Choice { model: model.clone(), unweighted: given, switched_to: None, tests: Vec::new() });
    }
    let held_given = Selection::new(model, replays, fitted, options, base_cfg.buchanan.shape_factor).current(base_cfg.clone(), given.clone())?.held_out;
    let mut tests = Vec::new();
    let mut best: Option<(f64, Model, CalibrationResult)> = None;
    for family in families {
        progress(&format!("muscle model: the baseline in {family}"));
        let m = switched(model, family);
        let r = calibrate_replays(&m, replays, base_cfg, &|_, _| {})?;
        let cur = Selection::new(&m, replays, fitted, options, base_cfg.buchanan.shape_factor).current(base_cfg.clone(), r)?;
        let cmp = paired(&held_given, &cur.held_out);
        let validation_ok = !(mean_rmse(&cur.result, false) > VALIDATION_TOLERANCE * mean_rmse(&given, false));
        let passes = validation_ok && cmp.gain >= options.min_gain && cmp.z >= options.z_threshold;
        tests.push(MuscleModelTest {
            from: model.mtcs[0].contraction,
            to: family,
            held_out: cmp,
            calibration_rmse: (mean_rmse(&given, true), mean_rmse(&cur.result, true)),
            validation_rmse: (mean_rmse(&given, false), mean_rmse(&cur.result, false)),
            passes,
        });
        if passes && best.as_ref().is_none_or(|b| cmp.other < b.0) {
            best = Some((cmp.other, m, cur.result));
        }
    }
    Ok(match best {
        Some((_, m, r)) => {
            let to = m.mtcs[0].contraction;
            progress(&format!("muscle model: switched to {to} (structural, not an effect)"));
            Choice { model: m, unweighted: r, switched_to: Some(to), tests }
        }
        None => Choice { model: model.clone(), unweighted: given, switched_to: None, tests },
    })
}

#[cfg(test)]
mod tests {
    use super::{alternatives, switched};
    use crate::model::{ContractionModel, Model};

    fn arm26() -> Model {
        Model::load(std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("models/arm26")).unwrap()
    }

    /// arm26 is Thelen 2003 throughout (its `.osim`): De Groote is the one
    /// alternative, and switching it carries every Hill parameter over and
    /// marks every MTC of the file, so the written model loads as De Groote.
    #[test]
    fn arm26_switches_to_de_groote_with_its_hill_parameters() {
        let m = arm26();
        assert_eq!(alternatives(&m), vec![ContractionModel::DeGroote2016]);
        let s = switched(&m, ContractionModel::DeGroote2016);
        assert!(s.mtcs.iter().all(|k| k.contraction == ContractionModel::DeGroote2016));
        assert!(s.file.mtcs.iter().all(|k| k.contraction == Some(ContractionModel::DeGroote2016)));
        assert!(m.mtcs.iter().zip(&s.mtcs).all(|(a, b)| a.hill == b.hill));
        assert_eq!(alternatives(&s), vec![ContractionModel::Thelen2003]);
    }

    /// Switched to De Groote, the structural candidate frees that model's
    /// own curve constants, and they act on its curves: a passive-strain
    /// scale of 1.5 for the flexors gives their e₀ 0.9 (OpenSim's 0.6 × 1.5),
    /// leaves the extensors' at 0.6 and the Thelen constants as they were.
    #[test]
    fn de_groote_muscles_get_their_own_curves_as_the_structural_candidate() {
        use crate::fitting::calibration::{CalibrationConfig, Parameter, ParameterSet};
        use crate::fitting::discovery::candidates::{Effect, candidates, muscle_curves_for};
        let m = switched(&arm26(), ContractionModel::DeGroote2016);
        let curves = candidates(-0.1).into_iter().find(|c| c.effect == Effect::MuscleCurves).unwrap();
        let thelen_count = curves.parameters.len();
        let c = muscle_curves_for(curves, &m).unwrap();
        let names: Vec<Parameter> = c.parameters.iter().map(|p| p.name).collect();
        assert_eq!(
            names,
            [
                Parameter::ActiveWidth,
                Parameter::ActiveWidth,
                Parameter::TendonStrain,
                Parameter::MaxContractionVelocity,
                Parameter::PassiveStrain,
                Parameter::PassiveStrain,
                Parameter::PassiveOnset,
                Parameter::PassiveOnset
            ]
        );
        assert_eq!(thelen_count, 11);
        let mut cfg = CalibrationConfig::default_config();
        cfg.parameters = c.parameters.clone();
        let ps = ParameterSet::new(&m, &cfg);
        let x: Vec<f64> = c.parameters.iter().map(|p| if p.name == Parameter::PassiveStrain && p.group == "flexors" { 1.5 } else { 1.0 }).collect();
        let values = ps.mtc_values(&m, &x);
        let groups = m.members("flexors");
        for ((mtc, v), flexor) in m.mtcs.iter().zip(&values).zip(&groups) {
            let e0 = v.degroote2016.unwrap().passive_fiber_strain_at_one_norm_force;
            assert!((e0 - if *flexor { 0.9 } else { 0.6 }).abs() < 1e-12, "{}: e0 {e0}", mtc.name);
            assert_eq!(v.thelen2003, mtc.thelen2003);
        }
        // A Hof 1981 MTC has neither family's curves: no structural candidate.
        let mut hof = switched(&arm26(), ContractionModel::DeGroote2016);
        hof.mtcs[0].contraction = ContractionModel::Hof1981;
        let curves = candidates(-0.1).into_iter().find(|c| c.effect == Effect::MuscleCurves).unwrap();
        assert!(muscle_curves_for(curves, &hof).is_none());
    }

    /// An MTC in a model outside the two (Hof 1981's joint-level model here)
    /// is never switched, nor is the rest of the model.
    #[test]
    fn a_model_with_another_contraction_model_is_not_switched() {
        let mut m = arm26();
        m.mtcs[0].contraction = ContractionModel::Hof1981;
        assert!(alternatives(&m).is_empty());
    }
}
