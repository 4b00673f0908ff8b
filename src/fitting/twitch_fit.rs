//! Seed 000's own fitting method (van Zandwijk et al. 1996 §2.3.2, Appendix
//! B): the excitation parameters h₁–h₅ of Hatze's calcium dynamics fitted to
//! an isometric twitch by minimising U(h) = Σ (F_exp(tᵢ) − F_sim(tᵢ, h))²
//! (eq 4), the bounds imposed by SUMT penalties f_k = a_k/|h − h_k,bound|
//! (eqs 5–6) whose weights a_k shrink from run to run, each run a
//! Levenberg–Marquardt minimisation of U* = U + Σ f_k whose derivatives come
//! from the sensitivity equations d/dt (∂s/∂h) = ∂g/∂h + (∂g/∂s)(∂s/∂h)
//! (eq B5) integrated alongside the model (B1), the force's derivative by the
//! chain rule (B3).
//!
//! The model is the five coupled ODEs of §2.1: b̈ + h₁ḃ + h₂b = a(t) (A1),
//! c̈ + h₃ċ + h₄c = b (A2), q(c, l_CE/l_opt) by the chosen relation (A4 or
//! A5–A7), and the van Soest & Bobbert CE velocity at a held MTC length; the
//! force is the SEE's. The parameters are fitted as ln h (they span ten
//! decades); the penalties act on ln h. The calcium rows of ∂g/∂s and ∂g/∂h
//! are analytic; the CE row (through q(c) and the Hill relation) is by
//! central differences of the right-hand side.

use nalgebra::{DMatrix, DVector};

use crate::error::{Error, Result};
use crate::model::HatzeCalciumParams;
use crate::muscle::activation::hatze::calcium_to_active_state;
use crate::muscle::contraction::vansoest1993::VanSoest1993;
use crate::muscle::{Contraction, MtcInput};

/// Number of fitted parameters (h₁–h₅) and of model states (b, ḃ, c, ċ, l_CE).
const P: usize = 5;
const S: usize = 5;

/// An isometric twitch: the MTC held at `length_m`, one 1 ms half-sine pulse (eq A3) at `pulse_s`.
#[derive(Debug, Clone)]
pub struct Twitch {
    /// The MTC model (van Soest & Bobbert with the animal's Table 1 values).
    pub model: VanSoest1993,
    /// Held MTC length (m).
    pub length_m: f64,
    /// Pulse onset (s).
    pub pulse_s: f64,
    /// Sample times of the force (s, increasing, from 0).
    pub time: Vec<f64>,
    /// Integration step (s); the sample times must be multiples of it.
    pub dt_s: f64,
}

/// The simulated twitch force and its derivatives with respect to ln h₁…ln h₅.
#[derive(Debug, Clone)]
pub struct TwitchSimulation {
    /// SEE force at the sample times (N).
    pub force: Vec<f64>,
    /// ∂F/∂ln h_j at the sample times (N), one row per sample.
    pub sensitivity: Vec<[f64; P]>,
}

fn h_of(p: &HatzeCalciumParams) -> [f64; P] {
    [p.h1, p.h2, p.h3, p.h4, p.h5]
}

fn with_h(p: &HatzeCalciumParams, h: &[f64; P]) -> HatzeCalciumParams {
    HatzeCalciumParams { h1: h[0], h2: h[1], h3: h[2], h4: h[3], h5: h[4], relation: p.relation }
}

/// The neural signal: a 1 ms half-sine pulse at `t0` (eq A3).
fn pulse(t: f64, t0: f64) -> f64 {
    if t >= t0 && t < t0 + 1e-3 { (1000.0 * std::f64::consts::PI * (t - t0)).sin() } else { 0.0 }
}

impl Twitch {
    /// CE velocity at CE length `lce` and calcium `c` (van Soest & Bobbert, q by the relation).
    fn ce_rate(&self, p: &HatzeCalciumParams, c: f64, lce: f64) -> f64 {
        let q = calcium_to_active_state(p, c, lce / self.model.hill.optimal_fiber_length);
        self.model.evaluate(&MtcInput { length: self.length_m, speed: 0.0, activation: q }, lce).0
    }

    /// g(s, h, t) of eq B1 and, with `sens`, the right-hand side of eq B5 for the sensitivities.
    fn rhs(&self, p: &HatzeCalciumParams, s: &[f64; S], sens: &[[f64; P]; S], t: f64) -> ([f64; S], [[f64; P]; S]) {
        let h = h_of(p);
        let a = pulse(t, self.pulse_s);
        let g = [s[1], a - h[0] * s[1] - h[1] * s[0], s[3], s[0] - h[2] * s[3] - h[3] * s[2], self.ce_rate(p, s[2], s[4])];
        // ∂g/∂s (analytic for the linear calcium rows; the CE row by central differences).
        let mut dgds = [[0.0; S]; S];
        dgds[0][1] = 1.0;
        dgds[1][0] = -h[1];
        dgds[1][1] = -h[0];
        dgds[2][3] = 1.0;
        dgds[3][0] = 1.0;
        dgds[3][2] = -h[3];
        dgds[3][3] = -h[2];
        // q(c) is steep (c^{r}, r = −3.04 in the modified relation): a relative step of 1e-6 left
        // 2e-3 errors in the sensitivities against finite differences of the whole twitch, 1e-8 leaves 6e-4.
        let dc = 1e-8 * s[2].abs().max(1e-12);
        dgds[4][2] = (self.ce_rate(p, s[2] + dc, s[4]) - self.ce_rate(p, s[2] - dc, s[4])) / (2.0 * dc);
        let dl = 1e-7 * self.model.hill.optimal_fiber_length;
        dgds[4][4] = (self.ce_rate(p, s[2], s[4] + dl) - self.ce_rate(p, s[2], s[4] - dl)) / (2.0 * dl);
        // ∂g/∂ln h_j = h_j ∂g/∂h_j.
        let mut dgdh = [[0.0; P]; S];
        dgdh[1][0] = -h[0] * s[1];
        dgdh[1][1] = -h[1] * s[0];
        dgdh[3][2] = -h[2] * s[3];
        dgdh[3][3] = -h[3] * s[2];
        let e = 1e-6;
        let up = with_h(p, &[h[0], h[1], h[2], h[3], h[4] * (1.0 + e)]);
        let down = with_h(p, &[h[0], h[1], h[2], h[3], h[4] * (1.0 - e)]);
        dgdh[4][4] = h[4] * (self.ce_rate(&up, s[2], s[4]) - self.ce_rate(&down, s[2], s[4])) / (2.0 * e * h[4]);
        let mut ds = [[0.0; P]; S];
        for i in 0..S {
            for j in 0..P {
                ds[i][j] = dgdh[i][j] + (0..S).map(|k| dgds[i][k] * sens[k][j]).sum::<f64>();
            }
        }
        (g, ds)
    }

    /// Simulate the twitch with excitation parameters `p` (classical RK4 on the model and its sensitivities, from rest).
    pub fn simulate(&self, p: &HatzeCalciumParams) -> Result<TwitchSimulation> {
        let what = "seed 000 twitch fit";
        if !(self.dt_s > 0.0) || self.time.is_empty() || self.time.windows(2).any(|w| !(w[1] > w[0])) {
            return Err(Error::invalid(what, "time", "sample times must increase and the step be positive", "give increasing sample times from 0 and dt_s > 0"));
        }
        let lce0 = self.model.equilibrium(&MtcInput { length: self.length_m, speed: 0.0, activation: 0.0 })?;
        let mut s = [0.0, 0.0, 0.0, 0.0, lce0];
        let mut sens = [[0.0; P]; S];
        let mut out = TwitchSimulation { force: Vec::with_capacity(self.time.len()), sensitivity: Vec::with_capacity(self.time.len()) };
        let mut t = 0.0;
        let add = |s: &[f64; S], k: &[f64; S], f: f64| std::array::from_fn::<f64, S, _>(|i| s[i] + f * k[i]);
        let add_m = |s: &[[f64; P]; S], k: &[[f64; P]; S], f: f64| std::array::from_fn::<[f64; P], S, _>(|i| std::array::from_fn(|j| s[i][j] + f * k[i][j]));
        for &ts in &self.time {
            let n = ((ts - t) / self.dt_s).round() as usize;
            for _ in 0..n {
                let h = self.dt_s;
                let (k1, m1) = self.rhs(p, &s, &sens, t);
                let (k2, m2) = self.rhs(p, &add(&s, &k1, 0.5 * h), &add_m(&sens, &m1, 0.5 * h), t + 0.5 * h);
                let (k3, m3) = self.rhs(p, &add(&s, &k2, 0.5 * h), &add_m(&sens, &m2, 0.5 * h), t + 0.5 * h);
                let (k4, m4) = self.rhs(p, &add(&s, &k3, h), &add_m(&sens, &m3, h), t + h);
                for i in 0..S {
                    s[i] += h / 6.0 * (k1[i] + 2.0 * k2[i] + 2.0 * k3[i] + k4[i]);
                    for j in 0..P {
                        sens[i][j] += h / 6.0 * (m1[i][j] + 2.0 * m2[i][j] + 2.0 * m3[i][j] + m4[i][j]);
                    }
                }
                t += h;
            }
            if !s.iter().all(|v| v.is_finite()) {
                return Err(Error::Numerical { context: what.into(), message: format!("the twitch diverged at t = {t:.4} s") });
            }
            // Observable F = F_SEE(L − l_CE) (B2); dF/dln h = −F'_SEE ∂l_CE/∂ln h (B3).
            // With pennation l_SEE = L − l_CE cos α and d(l_CE cos α)/dl_CE = 1/cos α.
            let cos_a = self.model.cos_pennation(s[4]);
            let lsee = self.length_m - s[4] * cos_a;
            let f = self.model.f_see(lsee);
            let d = lsee - self.model.params.l_see0;
            let slope = if d > 0.0 { 2.0 * self.model.params.k_see * d } else { 0.0 };
            out.force.push(f);
            out.sensitivity.push(std::array::from_fn(|j| -slope * sens[4][j] / cos_a));
        }
        Ok(out)
    }
}

/// SUMT and Levenberg–Marquardt settings.
#[derive(Debug, Clone)]
pub struct TwitchFitOptions {
    /// Bounds on each h_j (lower, upper), natural units.
    pub bounds: [(f64, f64); P],
    /// Number of SUMT runs (each a full LM minimisation).
    pub sumt_runs: usize,
    /// Penalty weight a_k of the first run (N², the objective's unit).
    pub initial_weight: f64,
    /// Factor the weights shrink by between runs.
    pub weight_factor: f64,
    /// LM iterations per run at most.
    pub max_iterations: usize,
}

/// The result of a twitch fit.
#[derive(Debug, Clone)]
pub struct TwitchFit {
    /// The fitted excitation parameters.
    pub params: HatzeCalciumParams,
    /// U(h) at the fit (N²), without penalties.
    pub objective: f64,
    /// LM iterations over all runs (each one simulation with sensitivities).
    pub iterations: usize,
}

/// Fit h₁–h₅ of `start` to the measured twitch force `measured` (at `twitch.time`) by SUMT + LM.
pub fn fit_twitch(twitch: &Twitch, measured: &[f64], start: &HatzeCalciumParams, o: &TwitchFitOptions) -> Result<TwitchFit> {
    let what = "seed 000 twitch fit";
    if measured.len() != twitch.time.len() || !measured.iter().all(|v| v.is_finite()) {
        return Err(Error::invalid(what, "measured", format!("{} forces for {} times, or a non-finite force", measured.len(), twitch.time.len()), "give one finite force per sample time"));
    }
    let lo: Vec<f64> = o.bounds.iter().map(|b| b.0.ln()).collect();
    let hi: Vec<f64> = o.bounds.iter().map(|b| b.1.ln()).collect();
    let mut x: Vec<f64> = h_of(start).iter().map(|h| h.ln()).collect();
    if x.iter().zip(lo.iter().zip(&hi)).any(|(x, (l, h))| !(x > l && x < h)) {
        return Err(Error::invalid(what, "start", "the starting parameters are not strictly inside the bounds", "start inside the bounds (SUMT's penalties are infinite on them)"));
    }
    let params_of = |x: &[f64]| with_h(start, &std::array::from_fn(|j| x[j].exp()));
    // Residuals: the force errors and, for each bound, √f_k so that their squares add Σ f_k (eq 6).
    let residuals = |x: &[f64], weight: f64| -> Result<(DVector<f64>, DMatrix<f64>)> {
        let sim = twitch.simulate(&params_of(x))?;
        let n = measured.len();
        let mut r = DVector::zeros(n + 2 * P);
        let mut jac = DMatrix::zeros(n + 2 * P, P);
        for i in 0..n {
            r[i] = sim.force[i] - measured[i];
            for j in 0..P {
                jac[(i, j)] = sim.sensitivity[i][j];
            }
        }
        for j in 0..P {
            for (k, gap, sign) in [(n + 2 * j, x[j] - lo[j], 1.0), (n + 2 * j + 1, hi[j] - x[j], -1.0)] {
                // f = a/gap (eq 5); √f and d√f/dx = −½ √a gap^{-3/2} · d gap/dx.
                r[k] = (weight / gap).sqrt();
                jac[(k, j)] = -0.5 * weight.sqrt() * gap.powf(-1.5) * sign;
            }
        }
        Ok((r, jac))
    };
    let mut weight = o.initial_weight;
    let mut iterations = 0;
    for _ in 0..o.sumt_runs {
        let (mut r, mut jac) = residuals(&x, weight)?;
        let mut mu = 1e-3 * (jac.transpose() * &jac).diagonal().max();
        for _ in 0..o.max_iterations {
            let jtj = jac.transpose() * &jac;
            let g = jac.transpose() * &r;
            let f = r.norm_squared();
            let mut improved = false;
            while mu < 1e30 {
                let a = &jtj + DMatrix::from_diagonal(&jtj.diagonal().map(|d| mu * d.max(1e-30)));
                let Some(step) = a.lu().solve(&(-&g)) else { break };
                let trial: Vec<f64> = x.iter().zip(step.iter()).map(|(x, s)| x + s).collect();
                let inside = trial.iter().zip(lo.iter().zip(&hi)).all(|(x, (l, h))| x > l && x < h);
                if inside && let Ok((rt, jt)) = residuals(&trial, weight) {
                    iterations += 1;
                    if rt.norm_squared() < f {
                        let rel = (f - rt.norm_squared()) / f;
                        x = trial;
                        r = rt;
                        jac = jt;
                        mu = (mu / 3.0).max(1e-12);
                        improved = rel > 1e-10;
                        break;
                    }
                }
                mu *= 4.0;
            }
            if !improved {
                break;
            }
        }
        weight *= o.weight_factor;
    }
    let p = params_of(&x);
    let sim = twitch.simulate(&p)?;
    let objective = sim.force.iter().zip(measured).map(|(s, m)| (s - m).powi(2)).sum();
    Ok(TwitchFit { params: p, objective, iterations })
}
