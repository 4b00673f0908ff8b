//! Fits to the Herzog & Leonard (1997) cat-soleus experiment: a cat-soleus
//! Haeufle 2014 MTC whose force–length scales are fitted to the recording's
//! passive and isometric forces, and the `history` effect's constants fitted
//! to the steady forces after the ten length changes.
//!
//! The cat-soleus MTC: Haeufle 2014's standard shape parameters (the demoa
//! library) with F_max, l_CE,opt, the final MTC length and the PEE's L_PEE,0
//! and F_PEE fitted to five forces of the figure (passive and isometric at
//! the final length ± 4 mm); l_SEE,0 = l_CE,opt is an assumption (the figure
//! holds no tendon information).
//!
//! The history fit needs no re-simulation per candidate: F_mod is added to
//! the MTC force and does not feed back into the contraction, so the work
//! memory is integrated over the base run's power exactly as the effect does
//! it step by step; the fitted effect is then checked by full simulations.

use super::nelder_mead;
use crate::error::Result;
use crate::model::{Haeufle2014Params, HillParameters, HistoryParams};
use crate::muscle::contraction::haeufle2014::Haeufle2014;
use crate::muscle::effects::Effects;
use crate::muscle::effects::history::REST_ACTIVATION;
use crate::muscle::unit::UnitRef;
use crate::muscle::{ActivationDynamics, Contraction, HATZE_Q0, MtcInput};
use crate::protocol::herzog_leonard::{Direction, HlData, HlTrial, protocol};
use crate::sim::ergometer::{ErgometerRun, run_unit};

/// Step of the fitting simulations (s).
pub const FIT_DT: f64 = 2e-4;

/// The fitted cat-soleus MTC.
#[derive(Debug, Clone, PartialEq)]
pub struct CatSoleus {
    /// Hill scales.
    pub hill: HillParameters,
    /// Haeufle parameters (standard set with fitted PEE).
    pub params: Haeufle2014Params,
    /// MTC length at the end of the length changes (m).
    pub final_length_m: f64,
    /// (what, model N, measured N) of the five fitted forces.
    pub residuals: Vec<(String, f64, f64)>,
}

impl CatSoleus {
    /// The contraction model.
    pub fn model(&self) -> Haeufle2014 {
        Haeufle2014::new(self.hill, self.params, HATZE_Q0)
    }

    /// Static force at MTC length `l` and activation `a`.
    pub fn static_force(&self, l: f64, a: f64) -> f64 {
        let m = self.model();
        let input = MtcInput { length: l, speed: 0.0, activation: a };
        m.equilibrium(&input).map(|x| m.evaluate(&input, x).1.force).unwrap_or(f64::NAN)
    }
}

fn mean(v: impl Iterator<Item = f64>) -> f64 {
    let v: Vec<f64> = v.collect();
    v.iter().sum::<f64>() / v.len() as f64
}

/// Fit the cat-soleus MTC's scales to the figure's passive and isometric forces.
pub fn fit_cat_soleus(data: &HlData) -> Result<CatSoleus> {
    let short: Vec<&HlTrial> = data.trials.iter().filter(|t| t.direction == Direction::Shortening).collect();
    let stretch: Vec<&HlTrial> = data.trials.iter().filter(|t| t.direction == Direction::Stretch).collect();
    let targets = [
        ("passive, final + 4 mm", 0.004, 0.0, mean(short.iter().map(|t| t.passive_before()))),
        ("passive, final − 4 mm", -0.004, 0.0, mean(stretch.iter().map(|t| t.passive_before()))),
        ("isometric, final + 4 mm", 0.004, 1.0, mean(short.iter().map(|t| t.force_at(t.ramp_start_s)))),
        ("isometric, final", 0.0, 1.0, data.reference_force_n),
        ("isometric, final − 4 mm", -0.004, 1.0, mean(stretch.iter().map(|t| t.force_at(t.ramp_start_s)))),
    ];
    let build = |x: &[f64]| {
        let (fmax, lopt) = (x[0].exp(), x[1].exp());
        let hill = HillParameters { max_isometric_force: fmax, optimal_fiber_length: lopt, tendon_slack_length: lopt, pennation_angle_at_optimal: 0.0, max_contraction_velocity: 10.0 };
        let params = Haeufle2014Params { l_pee0: x[3], f_pee: x[4].exp(), ..Haeufle2014Params::standard() };
        CatSoleus { hill, params, final_length_m: x[2], residuals: Vec::new() }
    };
    let cost = |x: &[f64]| {
        if !(0.5..1.3).contains(&x[3]) {
            return f64::MAX;
        }
        let c = build(x);
        targets.iter().map(|(_, dl, a, f)| (c.static_force(c.final_length_m + dl, *a) - f).powi(2)).sum::<f64>()
    };
    // Start: F_max a little above the largest force, l_opt 40 mm, on the ascending limb.
    let x0 = [50f64.ln(), 0.04f64.ln(), 0.04 + 0.036, 0.95, 0.0];
    let (mut x, _) = nelder_mead(&cost, &x0, &[0.2, 0.2, 0.004, 0.05, 0.5], 1e-10, 4000)?;
    for _ in 0..3 {
        x = nelder_mead(&cost, &x, &[0.05, 0.05, 0.001, 0.02, 0.2], 1e-12, 4000)?.0;
    }
    let mut c = build(&x);
    c.residuals = targets.iter().map(|(n, dl, a, f)| (n.to_string(), c.static_force(c.final_length_m + dl, *a), *f)).collect();
    Ok(c)
}

/// One trial's steady force change (% of the isometric reference).
#[derive(Debug, Clone, PartialEq)]
pub struct TrialChange {
    /// Series name.
    pub name: String,
    /// Direction.
    pub direction: Direction,
    /// Measured (F_end − F_ref)/F_ref, % (negative: depression).
    pub measured_pct: f64,
    /// Model with `history` on.
    pub with_history_pct: f64,
    /// Model with `history` off.
    pub without_history_pct: f64,
}

/// The fitted history constants and the per-trial comparison.
#[derive(Debug, Clone, PartialEq)]
pub struct HistoryFit {
    /// Fitted constants.
    pub params: HistoryParams,
    /// Per trial.
    pub trials: Vec<TrialChange>,
    /// The model's own isometric force at the final length (N).
    pub model_reference_n: f64,
}

fn simulate(cat: &CatSoleus, trial: &HlTrial, history: Option<HistoryParams>) -> Result<ErgometerRun> {
    let m = cat.model();
    let act = ActivationDynamics::Direct;
    let fx = Effects::new(crate::model::EffectsConfig { history, ..Default::default() }, act.steady_state(0.0));
    run_unit(UnitRef { contraction: &m, activation: &act, effects: &fx }, &protocol(trial, cat.final_length_m, FIT_DT))
}

/// F_mod at the end of `run` (history off) for history constants `p`, replaying the effect's own rule.
fn replay(run: &ErgometerRun, p: &HistoryParams) -> f64 {
    let mut st = crate::muscle::effects::history::HistoryState::default();
    for i in 1..run.time.len() {
        let dt = run.time[i] - run.time[i - 1];
        let power = run.output[i].force * -run.speed[i];
        crate::muscle::effects::history::advance(p, &mut st, power, run.activation[i], dt, REST_ACTIVATION);
    }
    let a = *run.activation.last().unwrap_or(&0.0);
    if a < REST_ACTIVATION { 0.0 } else { crate::muscle::effects::history::force(p, &st, a) }
}

/// The steady force change (%) of each base run (history off) and the measured ones.
struct SteadyChanges {
    runs: Vec<ErgometerRun>,
    measured_pct: Vec<f64>,
    f_ref: f64,
}

impl SteadyChanges {
    fn new(data: &HlData, cat: &CatSoleus) -> Result<Self> {
        let f_ref = cat.static_force(cat.final_length_m, 1.0);
        let runs: Vec<ErgometerRun> = data.trials.iter().map(|t| simulate(cat, t, None)).collect::<Result<_>>()?;
        let measured_pct = data.trials.iter().map(|t| 100.0 * (t.steady().1 - data.reference_force_n) / data.reference_force_n).collect();
        Ok(Self { runs, measured_pct, f_ref })
    }

    fn pct(&self, f: f64) -> f64 {
        100.0 * (f - self.f_ref) / self.f_ref
    }

    /// Predicted steady change of trial `k` with history constants `p` (none: off).
    fn predicted(&self, k: usize, p: Option<&HistoryParams>) -> f64 {
        let r = &self.runs[k];
        self.pct(r.output.last().map(|o| o.force).unwrap_or(f64::NAN) + p.map(|p| replay(r, p)).unwrap_or(0.0))
    }

    /// K± and ln τ± fitted to the trials `fit[k]` (Nelder–Mead from `x0`, restarted `restarts` times).
    fn fit(&self, fit: &[bool], x0: &[f64], restarts: usize) -> Result<Vec<f64>> {
        let cost = |x: &[f64]| {
            let p = params_of(x);
            (0..self.runs.len()).filter(|&k| fit[k]).map(|k| (self.predicted(k, Some(&p)) - self.measured_pct[k]).powi(2)).sum::<f64>()
        };
        let (mut x, _) = nelder_mead(&cost, x0, &[10.0, 10.0, 1.0, 1.0], 1e-10, 4000)?;
        for _ in 0..restarts {
            x = nelder_mead(&cost, &x, &[2.0, 2.0, 0.3, 0.3], 1e-12, 4000)?.0;
        }
        Ok(x)
    }
}

/// Start of the history fit: K± −20 1/m, τ± 2 s.
fn history_start() -> Vec<f64> {
    vec![-20.0, -20.0, 2f64.ln(), 2f64.ln()]
}

fn params_of(x: &[f64]) -> HistoryParams {
    HistoryParams { k_shortening: x[0], k_stretch: x[1], tau_shortening_s: Some(x[2].exp()), tau_stretch_s: Some(x[3].exp()), ignore_stretch_before_shortening: false }
}

/// Fit K⁺, τ⁺ (shortening) and K⁻, τ⁻ (stretch) to the ten steady forces, then
/// check the result with full simulations with `history` on and off.
pub fn fit_history(data: &HlData, cat: &CatSoleus) -> Result<HistoryFit> {
    let changes = SteadyChanges::new(data, cat)?;
    let params = params_of(&changes.fit(&vec![true; data.trials.len()], &history_start(), 3)?);
    let mut trials = Vec::new();
    for (t, m) in data.trials.iter().zip(&changes.measured_pct) {
        let on = simulate(cat, t, Some(params))?;
        let off = simulate(cat, t, None)?;
        trials.push(TrialChange {
            name: t.name.clone(),
            direction: t.direction,
            measured_pct: *m,
            with_history_pct: changes.pct(on.output.last().unwrap().force),
            without_history_pct: changes.pct(off.output.last().unwrap().force),
        });
    }
    Ok(HistoryFit { params, trials, model_reference_n: changes.f_ref })
}

/// The Herzog & Leonard recording through the discovery decision in its
/// isolated-muscle form: is `history` missing from the cat-soleus MTC?
#[derive(Debug, Clone, PartialEq)]
pub struct HistoryCrossValidation {
    /// Per trial: its name, measured change (%), the prediction without
    /// history and with history fitted on the *other* nine trials (%).
    pub trials: Vec<(String, f64, f64, f64)>,
    /// Per fold: the constants fitted without that trial.
    pub folds: Vec<HistoryParams>,
    /// Held-out squared errors (%²), no history vs history, compared trial by trial.
    pub comparison: crate::fitting::discovery::cross_validation::Paired,
    /// Whether the discovery rule names history (held-out gain ≥ `min_gain`, paired z ≥ `z`).
    pub names_history: bool,
}

/// Leave-one-trial-out cross-validation of the history effect on the
/// recording: each trial's steady force is predicted by constants fitted to
/// the other nine, and the model without history (no constant to fit) is
/// the reference. The decision is discovery's: held-out gain ≥ `min_gain`
/// with paired z ≥ `z` over the trials.
pub fn cross_validate_history(data: &HlData, cat: &CatSoleus, min_gain: f64, z: f64) -> Result<HistoryCrossValidation> {
    let changes = SteadyChanges::new(data, cat)?;
    let n = data.trials.len();
    let mut trials = Vec::with_capacity(n);
    let mut folds = Vec::with_capacity(n);
    let (mut e_off, mut e_on) = (Vec::with_capacity(n), Vec::with_capacity(n));
    // Each fold starts where the fit on all trials ended (one restart): the
    // held-out trial's own data never enter its fold's fit.
    let all = changes.fit(&vec![true; n], &history_start(), 3)?;
    for k in 0..n {
        let fit: Vec<bool> = (0..n).map(|j| j != k).collect();
        let p = params_of(&changes.fit(&fit, &all, 1)?);
        let (off, on) = (changes.predicted(k, None), changes.predicted(k, Some(&p)));
        let m = changes.measured_pct[k];
        e_off.push((off - m).powi(2));
        e_on.push((on - m).powi(2));
        trials.push((data.trials[k].name.clone(), m, off, on));
        folds.push(p);
    }
    let comparison = crate::fitting::discovery::cross_validation::paired(&e_off, &e_on);
    Ok(HistoryCrossValidation { trials, folds, names_history: comparison.gain >= min_gain && comparison.z >= z, comparison })
}
