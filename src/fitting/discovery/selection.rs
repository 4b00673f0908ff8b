//! Steps 2–4 of discovery: screening every candidate by one linearisation,
//! recalibrating the most promising, the decision by blocked
//! cross-validation, forward selection over rounds and the backward pass.

use super::baseline::{refit, x_of};
use super::candidates::{AfterCurves, Candidate, Effect};
use super::cross_validation::{Paired, linearise, paired};
use super::{Answer, CandidateTest, DiscoveryOptions, EffectParameter, StructuralConvergence, StructuralRefit, mean_rmse};
use crate::error::{Error, Result};
use crate::fitting::calibration::{CalibrationConfig, CalibrationResult, Objective, Parameter, ParameterSet, ReplayTrial, calibrate_replays};
use crate::model::Model;

/// One model along the forward selection: its configuration and fit, and its
/// held-out error per calibration trial.
pub(super) struct Current {
    pub config: CalibrationConfig,
    pub result: CalibrationResult,
    pub x: Vec<f64>,
    pub held_out: Vec<f64>,
}

/// What forward selection ends with.
pub(super) struct Forward {
    /// The model with the named effects.
    pub current: Current,
    /// Effects named, in the order added.
    pub named: Vec<Effect>,
    /// Structural candidates taken into the model (not effects).
    pub structure: Vec<Effect>,
    /// Every candidate screened or tested.
    pub tests: Vec<CandidateTest>,
    /// "X or Y", when the evidence cannot tell two apart.
    pub ambiguous: Option<Answer>,
    /// The structural fit's convergence (`None` when no structural candidate was taken).
    pub convergence: Option<StructuralConvergence>,
}

/// A screened candidate: its index in the pool, the linearised comparison and
/// the start of its recalibration.
struct Screened {
    index: usize,
    screen: Paired,
    start: Vec<f64>,
}

/// A recalibrated candidate: the report's row, its configuration, fit and held-out errors.
struct RoundTest {
    test: CandidateTest,
    config: CalibrationConfig,
    result: CalibrationResult,
    errors: Vec<f64>,
}

/// The fixed inputs of the selection.
pub(super) struct Selection<'a> {
    pub model: &'a Model,
    pub replays: &'a [ReplayTrial],
    /// Which replays calibrate.
    pub fitted: &'a [bool],
    pub options: &'a DiscoveryOptions,
    /// Every candidate.
    pub all: Vec<Candidate>,
    cal_replays: Vec<ReplayTrial>,
    has_session_time: bool,
}

/// The configuration `current` plus candidate `c`, every current parameter starting at its fitted value.
fn with_candidate(current: &Current, c: &Candidate) -> CalibrationConfig {
    let mut cfg = current.config.clone();
    for (p, v) in cfg.parameters.iter_mut().zip(&current.x) {
        p.start = Some(v.clamp(p.range[0], p.range[1]));
    }
    cfg.parameters.extend(c.parameters.iter().cloned());
    cfg
}

/// 0.1 % of a parameter's range: a value closer than this to a bound (or to
/// its "off" value) counts as at it.
fn margin(range: [f64; 2]) -> f64 {
    1e-3 * (range[1] - range[0])
}

/// Indices of the fitted parameters of `cfg` inside their bounds at `x` (by
/// more than [`margin`]): the fold refits hold the others at their
/// bound, where the linearisation would step out of the feasible range, and
/// the fixed ones where they are.
fn interior(cfg: &CalibrationConfig, x: &[f64]) -> Vec<usize> {
    cfg.parameters.iter().zip(x).enumerate().filter(|(_, (p, v))| !p.fixed && **v > p.range[0] + margin(p.range) && **v < p.range[1] - margin(p.range)).map(|(i, _)| i).collect()
}

/// "Off" values of a candidate's parameters for the screening linearisation.
fn off_values(c: &Candidate) -> Vec<f64> {
    c.parameters
        .iter()
        .map(|p| match p.name {
            Parameter::ShapeFactor => p.start.unwrap_or(-0.1),
            // Relative to the model's own curve: "off" is the scale 1.
            Parameter::ActiveWidth
            | Parameter::TendonStrain
            | Parameter::ForceVelocityShape
            | Parameter::EccentricSlope
            | Parameter::VmaxActivationDependence
            | Parameter::MaxContractionVelocity
            | Parameter::PassiveStrain
            | Parameter::PassiveOnset => 1.0,
            Parameter::TauAct | Parameter::TauDeact => p.range[0],
            _ => 0.0f64.clamp(p.range[0], p.range[1]),
        })
        .collect()
}

/// How much worse (as a ratio of mean RMSE) a named effect may predict the
/// never-fitted validation trials.
pub(super) const VALIDATION_TOLERANCE: f64 = 1.03;

/// Relative gain of the objective under which a refit of the structural
/// fit counts as converged.
const CONVERGED: f64 = 1e-3;

/// Refits at most, of [`DiscoveryOptions::refine_evals`] each, to converge
/// the structural fit. On the seed-1 session from MuJoCo's muscles hiding
/// history, the refits gained 2.1, 0.5, 0.6, 0.5, 0.5 and 0.6 % of the
/// objective (40.66 → 38.75), then the seventh fell into another valley
/// (→ 18.39) and the eighth gained 3.5 % more (17.75), where this cap
/// stopped it: three refits stopped on the slope, and every effect tested
/// after it compared with that fit. Each refit there takes about a minute.
/// Traced step by step (2026-12-24), the slow refits are no crawl along a
/// bound: the same two parameters sat on their lower bounds throughout, no
/// step was clipped, and each step's actual to predicted reduction ρ was
/// 0.6–0.9 at a damping μ ≈ 10⁻², for 0.01–0.05 % of the objective a step.
/// The fall came when a run of steps with ρ ≈ 1 had let μ drop to 7·10⁻⁴:
/// a step of 0.3 ranges (ρ 1.6), then one that released a bound parameter,
/// 37.9 → 22.6 in one step (ρ 1.0). Geodesic acceleration on every refit
/// (Transtrum & Sethna 2012, h 0.1, α 0.75) crawled alike (39.54, 39.35,
/// 39.12, 38.92, 38.72, 38.46) and fell at the same seventh refit (→ 20.41,
/// then 17.02): it was not kept.
const CONVERGE_REFITS: usize = 8;

/// A refit that gains less than this (but more than [`CONVERGED`]) is slow:
/// the structural fit is then refitted once more from the pattern move.
const SLOW_REFIT: f64 = 1e-2;

/// How far past the last refit's step the pattern move starts, in that
/// step's lengths. On the seed-1 MuJoCo history session (2026-12-24) the
/// second refit gained 0.54 % (39.511 → 39.297); refitted from 8 of its
/// steps further it fell to 17.915, and two more refits converged at
/// 17.017 — where eight plain refits had crawled to 38.37 by the sixth and
/// ended at 17.377 on the cap. (One session: the value is not tuned.)
const PATTERN_MOVE: f64 = 8.0;

/// How far (in held-out gain) an effect's screen may lie below what the
/// passing structural candidate gained and still be recalibrated in that
/// round: an effect that far below cannot win the round (the curves are
/// taken, and the effect is screened again on the model with them). Over
/// 381 round-1 recalibrations kept from the week's benchmark logs
/// (2026-12-18 … 24, every truth), recalibration raised a screened gain by
/// 0.276 at most (an angle offset, 0.086 → 0.362); in the 43 sessions whose
/// curves passed in round 1, one effect beat them (l_opt(a) on a De Groote
/// session, screen 0.384, gain 0.619, against the curves' 0.100), and the
/// closest any other came was a screen 0.147 below the curves' gain.
pub(super) const CANNOT_BEAT_CURVES: f64 = 0.35;

fn numerical(message: String) -> Error {
    Error::Numerical { context: "discovery".into(), message }
}

impl<'a> Selection<'a> {
    /// The selection over `replays`, candidates from the baseline's shape factor `a0`.
    pub fn new(model: &'a Model, replays: &'a [ReplayTrial], fitted: &'a [bool], options: &'a DiscoveryOptions, a0: f64) -> Self {
        let cal_replays = replays.iter().zip(fitted).filter(|(_, f)| **f).map(|(t, _)| t.clone()).collect();
        let has_session_time = replays.iter().any(|t| t.session_time_s.is_some());
        let all = super::candidates(a0).into_iter().filter_map(|c| if c.effect == Effect::MuscleCurves { super::candidates::muscle_curves_for(c, model) } else { Some(c) }).collect();
        Selection { model, replays, fitted, options, all, cal_replays, has_session_time }
    }

    /// Held-out error per calibration trial of the fit `x` of `cfg` (linearised folds).
    pub fn held(&self, cfg: &CalibrationConfig, x: &[f64]) -> Result<Vec<f64>> {
        let ps = ParameterSet::new(self.model, cfg);
        let lin = linearise(self.model, &ps, self.replays, x).ok_or_else(|| numerical("a replay failed while linearising".into()))?;
        Ok(lin.held_out(&interior(cfg, x), self.fitted).errors)
    }

    /// A fit as the current model of the selection.
    pub fn current(&self, config: CalibrationConfig, result: CalibrationResult) -> Result<Current> {
        let x = x_of(&result);
        Ok(Current { held_out: self.held(&config, &x)?, config, result, x })
    }

    /// The candidate of an effect name.
    fn candidate(&self, effect: Effect) -> &Candidate {
        self.all.iter().find(|c| c.effect == effect).expect("candidate")
    }

    /// Forward selection from `current`, up to `options.max_effects` effects.
    pub fn forward(&self, mut current: Current, progress: &dyn Fn(&str)) -> Result<Forward> {
        let mut tests: Vec<CandidateTest> = Vec::new();
        let mut named: Vec<Effect> = Vec::new();
        let mut structure: Vec<Effect> = Vec::new();
        let mut ambiguous: Option<Answer> = None;
        let mut convergence: Option<StructuralConvergence> = None;
        // A structural candidate taken is a round that names no effect.
        let structural = self.all.iter().filter(|c| c.structural).count();
        for round in 0..self.options.max_effects + structural {
            if named.len() >= self.options.max_effects {
                break;
            }
            // A candidate whose slot the model already holds cannot be added on top of it.
            let held_slots: Vec<&str> = named.iter().chain(&structure).map(|n| self.candidate(*n).slot()).collect();
            let pool: Vec<&Candidate> = self.all.iter().filter(|c| !held_slots.contains(&c.slot()) && (self.has_session_time || !c.needs_session_time)).collect();
            if pool.is_empty() {
                break;
            }
            progress(&format!("round {}: screening {} candidates", round + 1, pool.len()));
            let screened = self.screen(&current, &pool)?;
            let after_structure = !structure.is_empty();
            let mut round_tests = self.test_round(&current, &pool, &screened, round, after_structure, &mut tests, progress)?;
            // "X or Y" is an answer about the first effect (after the structural candidate, if taken first).
            let (chosen, round_ambiguous) = self.decide(&round_tests, named.is_empty());
            if round_ambiguous.is_some() {
                ambiguous = round_ambiguous;
            }
            tests.extend(round_tests.iter().map(|t| t.test.clone()));
            match chosen {
                Some(i) => {
                    let t = round_tests.swap_remove(i);
                    current = Current { x: x_of(&t.result), config: t.config, result: t.result, held_out: t.errors };
                    if self.candidate(t.test.effect).structural {
                        progress(&format!("round {}: {} recalibrated (structural, not an effect)", round + 1, t.test.effect));
                        structure.push(t.test.effect);
                        let mut log = StructuralConvergence::default();
                        current = self.converge(current, &mut log, progress)?;
                        convergence = Some(log);
                    } else {
                        named.push(t.test.effect);
                    }
                    if ambiguous.is_some() {
                        break;
                    }
                }
                None => break,
            }
        }
        Ok(Forward { current, named, structure, tests, ambiguous, convergence })
    }

    /// Recalibrate the round's most promising candidates (best screened
    /// first, at most `options.screened` of those that can be named) and
    /// return their tests; the candidates only screened go into `tests`.
    /// The structural candidate is tested first: once it passed, an effect
    /// whose screen is more than [`CANNOT_BEAT_CURVES`] below the curves'
    /// held-out gain is only screened this round (it is screened again on
    /// the model with the curves).
    #[allow(clippy::too_many_arguments)]
    fn test_round(
        &self,
        current: &Current,
        pool: &[&Candidate],
        screened: &[Screened],
        round: usize,
        after_structure: bool,
        tests: &mut Vec<CandidateTest>,
        progress: &dyn Fn(&str),
    ) -> Result<Vec<RoundTest>> {
        let mut round_tests: Vec<RoundTest> = Vec::new();
        // Ranks count the candidates that can be named: one the
        // curves confound is shown, not recalibrated, and takes no slot.
        let mut ranked: Vec<(&Screened, usize)> = Vec::new();
        let mut rank = 0;
        for s in screened {
            let c = pool[s.index];
            if after_structure && c.after_curves == AfterCurves::Confounded {
                tests.push(CandidateTest { confounded: true, ..untested(c, round, s.screen, current) });
                continue;
            }
            rank += 1;
            ranked.push((s, rank));
        }
        // A stable sort: the structural candidate first, the rest in screened order.
        ranked.sort_by_key(|(s, _)| !pool[s.index].structural);
        let mut structural_gain: Option<f64> = None;
        for (s, rank) in ranked {
            let c = pool[s.index];
            // Delay is always recalibrated: at d = 0 its linearisation sits on
            // the bound, and a delay the filter poles absorbed looks like no gain.
            // After the first round, a candidate whose linearised gain is
            // below `later_round_min_screen` is only screened; so is the
            // structural candidate in every round (its recalibration
            // re-runs every MTC at each evaluation: on the seed-1 clean
            // control it screened at 0.8 %, gained 1.0 % and doubled the
            // session's time).
            // (The same holds after the curves are taken. Linearised at
            // recalibrated curves from De Groote sessions, the screens
            // once said −13 % to −11 000 % for effects whose
            // recalibration then gained 76 %: a failed implicit stage
            // made one trial's residual jump under the finite
            // differences. With the stage bracketed, the seed-1 screens
            // after the curves ranged −9 % to +32 %, and every effect
            // that was hidden screened ≥ 3 %.)
            let below_screen = (round > 0 || c.structural) && s.screen.gain < self.options.later_round_min_screen;
            let cannot_beat_curves = structural_gain.is_some_and(|g| s.screen.gain + CANNOT_BEAT_CURVES < g);
            if (rank > self.options.screened || below_screen || cannot_beat_curves) && c.effect != Effect::Delay {
                tests.push(untested(c, round, s.screen, current));
                continue;
            }
            progress(&format!("round {}: testing {}", round + 1, c.effect));
            let t = self.test(current, c, s, round, after_structure, progress)?;
            if c.structural && t.test.passes {
                structural_gain = t.test.held_out.map(|h| h.gain);
            }
            round_tests.push(t);
        }
        Ok(round_tests)
    }

    /// Refit `current` from its own values until the refinement stops
    /// within its budget or gains less than [`CONVERGED`] of the objective,
    /// at most [`CONVERGE_REFITS`] times; its held-out errors anew, and
    /// each refit recorded in `log` (the report lists them).
    ///
    /// After a structural candidate (seven to ten more constants on the same
    /// evaluation budget) the fit is not converged, and in the next round
    /// any candidate's refit gains from the baseline's own convergence: on
    /// the seed-1 clean session from MuJoCo's muscles every candidate
    /// refitted after the curves gained 55–63 % held out — the delay, whose
    /// screen was +0.000, 59 % — and a torque offset was named.
    fn converge(&self, mut current: Current, log: &mut StructuralConvergence, progress: &dyn Fn(&str)) -> Result<Current> {
        log.converged = false;
        // Every refit counts towards the cap, a pattern move's too.
        while current.result.refine_termination.out_of_budget() && log.refits.len() < CONVERGE_REFITS {
            // The configuration is the structural test's: its refinement budget and one annealing evaluation.
            let r = refit(self.model, self.replays, &current.config, &current.result)?;
            let (before, after) = (current.result.objective.1, r.objective.1);
            progress(&format!("converging the structural fit: objective {before:.6e} -> {after:.6e}"));
            log.refits.push(StructuralRefit { objective: (before, after), kept: after < before, extrapolated: false });
            if !(after < before) || after > before * (1.0 - CONVERGED) {
                if after < before {
                    current = self.current(current.config.clone(), r)?;
                }
                log.converged = true;
                return Ok(current);
            }
            let last = current.x.clone();
            current = self.current(current.config.clone(), r)?;
            if after > before * (1.0 - SLOW_REFIT) && log.refits.len() < CONVERGE_REFITS {
                // The pattern move (Hooke & Jeeves 1961, J ACM 8:212): along the refit's own step, PATTERN_MOVE times further.
                let mut from = current.result.clone();
                for ((e, p), x0) in from.estimates.iter_mut().zip(&current.config.parameters).zip(&last) {
                    e.value = (e.value + PATTERN_MOVE * (e.value - x0)).clamp(p.range[0], p.range[1]);
                }
                let moved = refit(self.model, self.replays, &current.config, &from)?;
                let kept = moved.objective.1 < after;
                progress(&format!("converging the structural fit from the pattern move: objective {after:.6e} -> {:.6e}{}", moved.objective.1, if kept { "" } else { " (not kept)" }));
                log.refits.push(StructuralRefit { objective: (after, moved.objective.1), kept, extrapolated: true });
                if kept {
                    current = self.current(current.config.clone(), moved)?;
                }
            }
        }
        log.converged = !current.result.refine_termination.out_of_budget();
        Ok(current)
    }

    /// Screening: one linearisation with every candidate's parameters at
    /// "off" — one per layer of candidates that set the same model slot
    /// (within-trial and session fatigue are both the 3CC block: screened
    /// together, the later would overwrite the earlier's column). Best first.
    fn screen(&self, current: &Current, pool: &[&Candidate]) -> Result<Vec<Screened>> {
        let nb = current.x.len();
        let base_subset = interior(&current.config, &current.x);
        let mut layers: Vec<Vec<usize>> = Vec::new();
        for (i, c) in pool.iter().enumerate() {
            match layers.iter_mut().find(|l| l.iter().all(|&j| pool[j].slot() != c.slot())) {
                Some(l) => l.push(i),
                None => layers.push(vec![i]),
            }
        }
        let mut base_held: Option<Vec<f64>> = None;
        let mut screened: Vec<Screened> = Vec::new();
        for layer in &layers {
            let mut cfg_all = current.config.clone();
            let mut x_all = current.x.clone();
            let mut ranges = Vec::new();
            for &i in layer {
                let start = x_all.len();
                cfg_all.parameters.extend(pool[i].parameters.iter().cloned());
                x_all.extend(off_values(pool[i]));
                ranges.push(start..x_all.len());
            }
            let ps_all = ParameterSet::new(self.model, &cfg_all);
            let lin = linearise(self.model, &ps_all, self.replays, &x_all).ok_or_else(|| numerical("a replay failed while screening".into()))?;
            let base = base_held.get_or_insert_with(|| lin.held_out(&base_subset, self.fitted).errors).clone();
            // Each candidate's screening comparison and the start of its
            // recalibration: the linearised full-data refit, kept inside the bounds.
            for (k, &i) in layer.iter().enumerate() {
                let subset: Vec<usize> = base_subset.iter().copied().chain(ranges[k].clone()).collect();
                let ho = lin.held_out(&subset, self.fitted);
                let mut start = x_all.clone();
                for (s, &j) in subset.iter().enumerate() {
                    let r = cfg_all.parameters[j].range;
                    let m = 0.02 * (r[1] - r[0]);
                    start[j] = (start[j] + ho.full_step[s]).clamp(r[0] + m, r[1] - m);
                }
                let start: Vec<f64> = start[..nb].iter().chain(&start[ranges[k].clone()]).copied().collect();
                screened.push(Screened { index: i, screen: paired(&base, &ho.errors), start });
            }
        }
        screened.sort_by(|a, b| b.screen.gain.total_cmp(&a.screen.gain).then(a.index.cmp(&b.index)));
        Ok(screened)
    }

    /// The start of a candidate's recalibration: the lowest objective among the
    /// screening's linearised refit, the candidate's own start and, for the
    /// delay, seed 003's filter presets.
    fn recalibration_start(&self, cfg: &CalibrationConfig, c: &Candidate, screened_start: &[f64]) -> Vec<f64> {
        let ps_start = ParameterSet::new(self.model, cfg);
        let default_start = ps_start.start();
        let obj = Objective::new(self.model, &ps_start, &self.cal_replays, cfg.normalise_by_variance, cfg.fiber_length_penalty);
        let mut starts = vec![screened_start.to_vec(), default_start.clone()];
        if c.effect == Effect::Delay {
            // A delay the poles absorbed sits in another basin: also start
            // from seed 003's presets (d = 40 ms, γ = −0.5) for the filter.
            let mut preset = default_start.clone();
            let b = crate::model::BuchananParams::default();
            for (j, p) in cfg.parameters.iter().enumerate() {
                match p.name {
                    Parameter::Delay => preset[j] = b.delay_s,
                    Parameter::Gamma => preset[j] = 0.5 * (b.gamma1 + b.gamma2),
                    _ => {}
                }
            }
            starts.push(preset);
        }
        starts.into_iter().map(|s0| (obj.value(&s0), s0)).min_by(|a, b| a.0.total_cmp(&b.0)).map(|x| x.1).unwrap_or(default_start)
    }

    /// Recalibrate `current` with candidate `c` added and compare it with
    /// `current` on the held-out trials; `after_structure`: the model's own
    /// curves were recalibrated before.
    fn test(&self, current: &Current, c: &Candidate, s: &Screened, round: usize, after_structure: bool, progress: &dyn Fn(&str)) -> Result<RoundTest> {
        // Once the model's own curves had to be recalibrated, the residual
        // carries the rest of a structural misfit: a higher bar, higher still
        // for an effect that trades with the curves (and no effect the
        // curves' shape confounds is tested, see `forward`).
        let min_gain = match (after_structure, c.after_curves) {
            (false, _) => self.options.min_gain,
            (true, AfterCurves::TradesWithCurves) => self.options.min_gain_trading_curves,
            (true, _) => self.options.min_gain_after_structure,
        };
        let nb = current.x.len();
        let mut cfg = with_candidate(current, c);
        let chosen_start = self.recalibration_start(&cfg, c, &s.start);
        for (p, v) in cfg.parameters.iter_mut().zip(&chosen_start) {
            p.start = Some(*v);
        }
        cfg.annealing.max_evals = 1;
        cfg.refine.max_evals = self.options.refine_evals;
        // (Set either way: the configuration carries on from the current model's.)
        cfg.refine.tolerance = if c.structural { self.options.refine_tolerance } else { self.options.effect_refine_tolerance };
        let r = calibrate_replays(self.model, self.replays, &cfg, &|_, _| {})?;
        progress(&format!("round {}: {} recalibrated in {} evaluations ({})", round + 1, c.effect, r.evaluations.0 + r.evaluations.1, r.refine_termination));
        let x = x_of(&r);
        let ps = ParameterSet::new(self.model, &cfg);
        let lin_c = linearise(self.model, &ps, self.replays, &x).ok_or_else(|| numerical(format!("a replay failed while testing {}", c.effect)))?;
        let inside = interior(&cfg, &x);
        let ho = lin_c.held_out(&inside, self.fitted);
        let se_of = |j: usize| inside.iter().position(|&i| i == j).map(|s| ho.jackknife_se[s]).unwrap_or(f64::NAN);
        let cmp = paired(&current.held_out, &ho.errors);
        // A recalibration that ends above the current model's objective did not converge.
        let converged = r.objective.1 <= current.result.objective.1 * (1.0 + 1e-9);
        let parameters: Vec<EffectParameter> = r
            .estimates
            .iter()
            .enumerate()
            .skip(nb)
            .map(|(j, e)| {
                let se = se_of(j);
                EffectParameter { label: e.label.clone(), value: e.value, jackknife_se: se, interval: [e.value - 1.96 * se, e.value + 1.96 * se], at_bound: e.at_bound }
            })
            .collect();
        let absorbed = current
            .result
            .estimates
            .iter()
            .zip(&r.estimates)
            .filter(|(a, b)| (a.value - b.value).abs() > 0.1 * (a.bounds[1] - a.bounds[0]))
            .map(|(a, b)| (a.label.clone(), a.value, b.value))
            .collect();
        let effect_labels: Vec<&str> = parameters.iter().map(|p| p.label.as_str()).collect();
        let correlated = r.correlated_pairs.iter().filter(|(a, b, _)| effect_labels.contains(&a.as_str()) != effect_labels.contains(&b.as_str())).cloned().collect();
        // An effect whose parameters all end at "off" (or, for A, at the
        // linear end) is no effect, whatever the other parameters gained.
        let off = off_values(c);
        let all_off = r.estimates[nb..]
            .iter()
            .zip(&off)
            .zip(&c.parameters)
            .all(|((e, o), p)| (e.value - o).abs() <= margin(p.range) || (p.name == Parameter::ShapeFactor && e.value >= p.range[1] - margin(p.range)));
        // The validation trials were never fitted: an effect that predicts
        // them worse is not named, whatever the folds say (the seed-2
        // wrong-strength control named a gravity-correction error with
        // held-out gain 33 %, z 2.3, while its validation RMSE rose
        // 1.452 → 1.468 N m; every right answer of the benchmark lowered
        // it, by 5–61 %). Refitting the baseline from that candidate's
        // values did not lower the baseline's objective: not a
        // convergence failure but a fit to the EMG floor. "No worse" is
        // within 3 %: the mean over a handful of validation trials (all
        // fast isokinetics) is itself noisy; strictly no worse refused the
        // seed-3 delay (held-out gain 50 %, z 4.3, +0.4 %), and with an
        // independent EMG noise floor 1 % refused it again (gain 52 %,
        // z 4.3, 1.352 → 1.378 N m, +1.9 %); the false positive had risen
        // 1.1 % with the generator's earlier, amplitude-adding floor.
        let validation_ok = !(mean_rmse(&r, false) > VALIDATION_TOLERANCE * mean_rmse(&current.result, false));
        let on_limit = !c.structural && on_limit(c, &r.estimates[nb..]);
        let passes = converged && !all_off && !on_limit && validation_ok && cmp.gain >= min_gain && cmp.z >= self.options.z_threshold;
        let test = CandidateTest {
            effect: c.effect,
            round,
            screening: s.screen,
            recalibrated: true,
            held_out: Some(cmp),
            parameters,
            calibration_rmse: (mean_rmse(&current.result, true), mean_rmse(&r, true)),
            validation_rmse: (mean_rmse(&current.result, false), mean_rmse(&r, false)),
            validation_trials: validation_trials(&current.result, &r),
            absorbed,
            correlated,
            on_limit,
            confounded: false,
            passes,
        };
        Ok(RoundTest { test, config: cfg, result: r, errors: ho.errors })
    }

    /// The round's decision: the passing candidate with the lowest held-out
    /// error, and "X or Y" when the evidence cannot separate two.
    fn decide(&self, round_tests: &[RoundTest], first_effect: bool) -> (Option<usize>, Option<Answer>) {
        let total = |i: usize| round_tests[i].errors.iter().sum::<f64>();
        let mut passing: Vec<usize> = (0..round_tests.len()).filter(|&i| round_tests[i].test.passes).collect();
        passing.sort_by(|&a, &b| total(a).total_cmp(&total(b)));
        let chosen = passing.first().copied();
        let mut ambiguous = None;
        let structural = |i: usize| self.candidate(round_tests[i].test.effect).structural;
        if let (Some(&a), Some(&b)) = (passing.first(), passing.get(1)) {
            let between = paired(&round_tests[b].errors, &round_tests[a].errors);
            // A structural candidate is never one of "X or Y": the next
            // round tests the effect on the model with it.
            if between.z < 1.0 && first_effect && !structural(a) && !structural(b) {
                let ca = self.candidate(round_tests[a].test.effect);
                ambiguous = Some(Answer::Ambiguous {
                    effects: [round_tests[a].test.effect.to_string(), round_tests[b].test.effect.to_string()],
                    discriminating_trial: ca.discriminating_trial.into(),
                    z: between.z,
                });
            }
        }
        if chosen.is_none() && first_effect {
            ambiguous = self.absorbed_alternative(round_tests).or(ambiguous);
        }
        (chosen, ambiguous)
    }

    /// Nothing passes, but an effect is clearly on in its own fit and a
    /// baseline parameter known to stand in for it absorbed it: "X or Y".
    fn absorbed_alternative(&self, round_tests: &[RoundTest]) -> Option<Answer> {
        for RoundTest { test: t, .. } in round_tests {
            let c = self.candidate(t.effect);
            if c.structural {
                continue;
            }
            let off = off_values(c);
            let clearly_on = t.parameters.iter().zip(&off).any(|(p, o)| p.jackknife_se.is_finite() && !p.at_bound && (p.interval[0] > *o || p.interval[1] < *o));
            let absorber = t.correlated.iter().find_map(|(a, b, r)| {
                let other = if t.parameters.iter().any(|p| &p.label == a) { b } else { a };
                c.absorbed_by.contains(&other.as_str()).then(|| (other.clone(), *r))
            });
            // It must also predict the held-out trials at least a little
            // better, on most of them (gain > 0, z ≥ 1): with "as good" alone,
            // first-order activation dynamics — whose τ is never exactly
            // "off" and trades with γ — turned the seed-2 clean control into
            // "activation_dynamics or gamma" (held-out gain −1.1 %, z −0.9).
            let as_good = t.held_out.is_some_and(|h| h.gain > 0.0 && h.z >= 1.0);
            if let (true, Some((other, _)), true) = (clearly_on, absorber, as_good) {
                return Some(Answer::Ambiguous {
                    effects: [t.effect.to_string(), format!("{other} (the baseline's activation filter, slowed)")],
                    discriminating_trial: c.discriminating_trial.into(),
                    z: t.held_out.map(|h| h.z).unwrap_or(f64::NAN),
                });
            }
        }
        None
    }

    /// Backward pass (DISCOVERY.md §6): with two effects named, drop the
    /// first when the second alone, refitted on the baseline, predicts the
    /// held-out trials as well. Returns the effect dropped.
    pub fn backward(&self, forward: &mut Forward, baseline: Current, progress: &dyn Fn(&str)) -> Result<Option<Effect>> {
        let named = &mut forward.named;
        progress(&format!("backward: {} without {}", named[1], named[0]));
        let c = self.candidate(named[1]);
        let mut cfg = with_candidate(&baseline, c);
        // Start the second effect where the two-effect fit put it.
        let fitted_values: Vec<(String, f64)> = forward.current.result.estimates.iter().map(|e| (e.label.clone(), e.value)).collect();
        let ps = ParameterSet::new(self.model, &cfg);
        for (spec, free) in cfg.parameters.iter_mut().zip(&ps.free).skip(baseline.x.len()) {
            if let Some((_, v)) = fitted_values.iter().find(|(l, _)| *l == free.label) {
                spec.start = Some(v.clamp(spec.range[0], spec.range[1]));
            }
        }
        cfg.annealing.max_evals = 1;
        cfg.refine.max_evals = self.options.refine_evals;
        cfg.refine.tolerance = self.options.effect_refine_tolerance;
        let r = calibrate_replays(self.model, self.replays, &cfg, &|_, _| {})?;
        let x = x_of(&r);
        let errors = self.held(&cfg, &x)?;
        let two = paired(&errors, &forward.current.held_out);
        if two.gain >= self.options.min_gain && two.z >= self.options.z_threshold {
            return Ok(None);
        }
        forward.current = Current { config: cfg, result: r, x, held_out: errors };
        Ok(Some(named.remove(0)))
    }
}

/// Each validation trial's RMSE in `before` and in `after` (the same trials, in order).
fn validation_trials(before: &CalibrationResult, after: &CalibrationResult) -> Vec<(String, f64, f64)> {
    before.trials.iter().zip(&after.trials).filter(|(b, _)| !b.calibration).map(|(b, a)| (b.name.clone(), b.rmse, a.rmse)).collect()
}

/// The report's row for a candidate screened but not recalibrated.
fn untested(c: &Candidate, round: usize, screen: Paired, current: &Current) -> CandidateTest {
    CandidateTest {
        effect: c.effect,
        round,
        screening: screen,
        recalibrated: false,
        held_out: None,
        parameters: Vec::new(),
        calibration_rmse: (mean_rmse(&current.result, true), f64::NAN),
        validation_rmse: (mean_rmse(&current.result, false), f64::NAN),
        validation_trials: Vec::new(),
        absorbed: Vec::new(),
        correlated: Vec::new(),
        on_limit: false,
        confounded: false,
        passes: false,
    }
}

/// Whether one of effect `c`'s fitted parameters ended on a bound of its
/// range that is not its "off" value: the range then set the effect's size,
/// not the data, and the effect has no confidence interval. An effect is not
/// named so: on a seed-1 session from Lloyd & Besier 2003's muscles hiding
/// history, after the curves and history, an angle offset went to its 15°
/// bound (held-out gain 17.6 %, z 4.7) with the extensors' tendon slack on
/// its bound too — a misfit's signature, not a misaligned axis. The ranges
/// are wider than what labs meet (axis misalignment within ±15°, delay
/// ≤ 120 ms, torque offset ±10 N m).
pub(super) fn on_limit(c: &Candidate, estimates: &[crate::fitting::calibration::Estimate]) -> bool {
    let off = off_values(c);
    estimates.iter().zip(&off).zip(&c.parameters).any(|((e, o), p)| e.at_bound && (e.value - o).abs() > margin(p.range))
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::fitting::calibration::Estimate;

    fn estimate(value: f64, bounds: [f64; 2], at_bound: bool) -> Estimate {
        Estimate { label: "p".into(), value, start: 0.0, bounds, std_error: None, at_bound, fixed: false }
    }

    fn candidate(effect: Effect) -> Candidate {
        super::super::candidates(-0.5).into_iter().find(|c| c.effect == effect).unwrap()
    }

    /// The candidates' own ranges: an angle offset at +15° (its bound, off
    /// is 0°) is on a limit; a delay at 0 s (its bound and its "off") is
    /// not; τ_deact at its lower bound is "off", τ_act inside its range.
    #[test]
    fn an_effect_on_a_bound_away_from_off_is_on_its_limit() {
        assert!(on_limit(&candidate(Effect::AngleOffset), &[estimate(15.0, [-15.0, 15.0], true)]));
        assert!(!on_limit(&candidate(Effect::AngleOffset), &[estimate(13.6, [-15.0, 15.0], false)]));
        assert!(!on_limit(&candidate(Effect::Delay), &[estimate(0.0, [0.0, 0.12], true)]));
        assert!(on_limit(&candidate(Effect::Delay), &[estimate(0.12, [0.0, 0.12], true)]));
        let ad = candidate(Effect::ActivationDynamics);
        assert!(!on_limit(&ad, &[estimate(0.017, [0.002, 0.1], false), estimate(0.005, [0.005, 0.3], true)]));
        let torque = candidate(Effect::TorqueOffset);
        assert!(on_limit(&torque, &[estimate(1.3, [-10.0, 10.0], false), estimate(-0.005, [-0.005, 0.005], true)]));
    }
}
