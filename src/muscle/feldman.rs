//! Feldman's λ (threshold-control) muscle and the isometric mass–spring
//! set-up of seed 004 ("Equivalent linear damping characterization in linear
//! and nonlinear force–stiffness muscle models"): a [CE+PE] muscle whose
//! CE–SE junction carries the muscle mass m (3.4 g for cat soleus, Scott et
//! al. 1996), in series with the SE, the MTC held isometric.
//!
//! CE laws:
//! - Hill: F_CE = F_A F_L(l) F_V(v) F_max (eq 1, elements of eqs 3–8);
//! - Feldman: F_CE = F_max (exp([l(t−d_e) − λ(t) + μ v(t−d_e)]⁺ / l_c) − 1) (eq 11),
//!   optionally times Hill's F_V(v) ("Feldman + Hill force–velocity"), with or
//!   without its own velocity term μ;
//! - either with F_V replaced by a linear damper B v (the equivalent damping
//!   of seed 004 §3).
//!
//! m l̈ = F_SE(L − l − l_SE0) − F_CE − F_PE(l − l_PE0), integrated with
//! semi-implicit Euler at a fixed step (velocity implicit, by Newton); the delayed
//! length and velocity come from a ring buffer (held at their initial values
//! before t = 0).

use crate::muscle::contraction::siebert2008::SiebertElements;
use crate::numerics::brent_root;

/// Feldman's λ-model parameters (seed 004 eqs 11–14).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct FeldmanParams {
    /// Characteristic length l_c (m); seed 004: 8.93 mm (Asatryan & Feldman 1965b).
    pub l_c: f64,
    /// Velocity coefficient μ (s); seed 004: 0.05 s.
    pub mu: f64,
    /// Reflex delay d_e (s).
    pub delay: f64,
}

impl Default for FeldmanParams {
    /// Seed 004's values: l_c 8.93 mm, μ 0.05 s, d_e 38 ms.
    fn default() -> Self {
        Self { l_c: 8.93e-3, mu: 0.05, delay: 0.038 }
    }
}

/// The CE law of the mass–spring muscle.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum CeLaw {
    /// Hill: F_A F_L F_V F_max.
    Hill,
    /// Hill with F_V replaced by a linear damper: F_A F_L F_max + B v.
    HillDamper {
        /// Damping (N s/m).
        b: f64,
    },
    /// Feldman's λ model (eq 11).
    Feldman {
        /// λ-model parameters.
        params: FeldmanParams,
        /// Multiply by Hill's F_V(v).
        with_force_velocity: bool,
        /// Use the velocity term μ v.
        with_velocity_term: bool,
    },
    /// Feldman's λ model with F_V replaced by a linear damper B v.
    FeldmanDamper {
        /// λ-model parameters.
        params: FeldmanParams,
        /// Use the velocity term μ v.
        with_velocity_term: bool,
        /// Damping (N s/m).
        b: f64,
    },
}

/// Inputs over time: activation F_A(t) for Hill laws, threshold λ(t) for Feldman laws.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Ramp {
    /// Value at t = 0.
    pub from: f64,
    /// Value from `duration` on.
    pub to: f64,
    /// Ramp duration (s); seed 004: 0.1 s.
    pub duration: f64,
}

impl Ramp {
    /// Value at time `t`.
    pub fn at(&self, t: f64) -> f64 {
        self.from + (self.to - self.from) * (t / self.duration).clamp(0.0, 1.0)
    }
}

/// An isometric run of the mass–spring muscle.
#[derive(Debug, Clone, PartialEq)]
pub struct MassMuscleRun {
    /// Time (s).
    pub time: Vec<f64>,
    /// MTC (SE) force (N).
    pub force: Vec<f64>,
    /// CE length (m).
    pub ce_length: Vec<f64>,
}

/// The mass–spring muscle of seed 004.
#[derive(Debug, Clone, Copy)]
pub struct MassMuscle {
    /// Elements (Siebert 2008 [CE+PE]).
    pub elements: SiebertElements,
    /// Muscle mass at the CE–SE junction (kg).
    pub mass: f64,
    /// CE law.
    pub law: CeLaw,
}

impl MassMuscle {
    fn ce_force(&self, t: f64, input: &Ramp, l: f64, v: f64, delayed: (f64, f64)) -> f64 {
        let e = &self.elements;
        match self.law {
            CeLaw::Hill => input.at(t) * e.force_length(l) * e.force_velocity(v) * e.f_max,
            CeLaw::HillDamper { b } => input.at(t) * e.force_length(l) * e.f_max + b * v,
            CeLaw::Feldman { params, with_force_velocity, with_velocity_term } => {
                let mu = if with_velocity_term { params.mu } else { 0.0 };
                let arg = (delayed.0 - input.at(t) + mu * delayed.1).max(0.0) / params.l_c;
                let f = e.f_max * (arg.min(50.0).exp() - 1.0);
                if with_force_velocity { f * e.force_velocity(v) } else { f }
            }
            CeLaw::FeldmanDamper { params, with_velocity_term, b } => {
                let mu = if with_velocity_term { params.mu } else { 0.0 };
                let arg = (delayed.0 - input.at(t) + mu * delayed.1).max(0.0) / params.l_c;
                e.f_max * (arg.min(50.0).exp() - 1.0) + b * v
            }
        }
    }

    fn delay(&self) -> f64 {
        match self.law {
            CeLaw::Feldman { params, .. } | CeLaw::FeldmanDamper { params, .. } => params.delay,
            _ => 0.0,
        }
    }

    /// Passive equilibrium CE length at MTC length `l_mtc` (no CE force).
    pub fn passive_ce_length(&self, l_mtc: f64) -> f64 {
        let e = &self.elements;
        let p = &e.params;
        let r = |l: f64| e.se_force(l_mtc - l - p.l_se0) - e.pe_force(l - p.l_pe0);
        let hi = l_mtc - p.l_se0;
        if r(hi) >= 0.0 || r(0.2 * e.l_opt) <= 0.0 {
            crate::numerics::fallbacks::note("feldman passive CE length without a balance: the bracket's end");
            return hi.max(0.2 * e.l_opt);
        }
        brent_root(&r, 0.2 * e.l_opt, hi, 1e-12, "passive CE length").unwrap_or_else(|_| {
            crate::numerics::fallbacks::note("feldman passive CE length: root finding failed, the longest CE");
            hi
        })
    }

    /// Simulate `duration` s at MTC length `l_mtc`, step `dt`, from the passive state.
    pub fn simulate(&self, l_mtc: f64, input: &Ramp, duration: f64, dt: f64) -> MassMuscleRun {
        let e = &self.elements;
        let p = &e.params;
        let n = (duration / dt).round() as usize;
        let lag = (self.delay() / dt).round() as usize;
        let mut l = self.passive_ce_length(l_mtc);
        let mut v = 0.0;
        let mut hist = vec![(l, v); lag + 1];
        let mut run = MassMuscleRun { time: Vec::with_capacity(n + 1), force: Vec::with_capacity(n + 1), ce_length: Vec::with_capacity(n + 1) };
        for k in 0..=n {
            let t = k as f64 * dt;
            let delayed = hist[k % (lag + 1)];
            let fse = e.se_force(l_mtc - l - p.l_se0);
            run.time.push(t);
            run.force.push(fse);
            run.ce_length.push(l);
            let fpe = e.pe_force(l - p.l_pe0);
            // Velocity implicit (the force–velocity and damper terms are stiff on
            // a 3.4 g mass), length explicit: semi-implicit Euler. Delayed terms
            // are explicit; without delay they are the current ones.
            let net = |vn: f64| {
                let d = if lag == 0 { (l, vn) } else { delayed };
                fse - self.ce_force(t, input, l, vn, d) - fpe
            };
            let g = |vn: f64| vn - v - dt * net(vn) / self.mass;
            let mut vn = v + dt * net(v) / self.mass;
            for _ in 0..30 {
                let gv = g(vn);
                let h = 1e-9 * (1.0 + vn.abs());
                let dg = (g(vn + h) - gv) / h;
                let step = if dg.is_finite() && dg > 0.0 { gv / dg } else { gv };
                vn -= step;
                if step.abs() < 1e-13 * (1.0 + vn.abs()) {
                    break;
                }
            }
            v = vn;
            l += dt * v;
            hist[k % (lag + 1)] = (l, v);
        }
        run
    }
}

/// The linear damping B (N s/m) for which `law_with(B)` reaches the same peak
/// force as `target_peak` (seed 004 §3's equivalent damping), searched on
/// [b_lo, b_hi]; `None` if the peak does not cross the target there.
pub fn equivalent_damping(peak_of: &dyn Fn(f64) -> f64, target_peak: f64, b_lo: f64, b_hi: f64) -> Option<f64> {
    let r = |b: f64| peak_of(b) - target_peak;
    // Scan logarithmically for the first sign change (the peak falls as B grows).
    let n = 60;
    let mut prev = (b_lo, r(b_lo));
    for i in 1..=n {
        let b = b_lo * (b_hi / b_lo).powf(i as f64 / n as f64);
        let rb = r(b);
        if prev.1.signum() != rb.signum() {
            return brent_root(&r, prev.0, b, 1e-9 * b, "equivalent damping").ok();
        }
        prev = (b, rb);
    }
    None
}
