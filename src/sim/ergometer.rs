//! The isolated-muscle ergometer loop: one MTC pipeline (activation dynamics,
//! effects, contraction), its length prescribed by an [`ErgometerProtocol`]
//! (or, after a quick release, set by a lever carrying a constant load), its
//! stimulus given as activation or excitation. Each step: stimulus → the
//! pipeline's stages (delay, activation, effects, contraction, history) with
//! the length prescribed or from the lever's semi-implicit Euler step against
//! the MTC force → record.

use crate::error::{Error, Result};
use crate::muscle::effects::Effects;
use crate::muscle::unit::{UnitRef, UnitState};
use crate::muscle::{ActivationDynamics, Contraction, MtcInput, MtcOutput, integrate};
use crate::protocol::ergometer::{ErgometerProtocol, LengthProgram, StimulusMeaning};

/// Columns of an ergometer run, one entry per recorded step.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct ErgometerRun {
    /// Time (s).
    pub time: Vec<f64>,
    /// MTC length (m).
    pub length: Vec<f64>,
    /// MTC lengthening speed (m/s).
    pub speed: Vec<f64>,
    /// Stimulus level.
    pub stimulus: Vec<f64>,
    /// Activation the contraction model used.
    pub activation: Vec<f64>,
    /// The contraction model's state.
    pub state: Vec<f64>,
    /// Model outputs (history's F_mod included in `force`).
    pub output: Vec<MtcOutput>,
}

impl ErgometerRun {
    /// MTC force column (N).
    pub fn force(&self) -> Vec<f64> {
        self.output.iter().map(|o| o.force).collect()
    }

    /// Sample interval (s) of the recorded rows.
    pub fn interval(&self) -> f64 {
        if self.time.len() > 1 { self.time[1] - self.time[0] } else { 0.0 }
    }
}

/// Run `protocol` on a bare contraction model with activation dynamics
/// `dynamics` (used when the stimulus is an excitation) and no effects.
pub fn run(model: &dyn Contraction, dynamics: &ActivationDynamics, protocol: &ErgometerProtocol) -> Result<ErgometerRun> {
    let effects = Effects::default();
    run_unit(UnitRef { contraction: model, activation: dynamics, effects: &effects }, protocol)
}

/// Run `protocol` on a muscle pipeline. With an activation stimulus the
/// activation dynamics are bypassed (the stimulus is the activation); the
/// effects act either way.
pub fn run_unit(unit: UnitRef<'_>, protocol: &ErgometerProtocol) -> Result<ErgometerRun> {
    let direct = ActivationDynamics::Direct;
    let unit = if protocol.stimulus_is == StimulusMeaning::Activation { UnitRef { activation: &direct, ..unit } } else { unit };
    let dt = protocol.dt_s;
    let n = (protocol.duration_s / dt).round() as usize;
    let (mut l, mut v) = match protocol.length_at(0.0) {
        Some(lv) => lv,
        None => match &protocol.length {
            LengthProgram::QuickRelease { length_m, .. } => (*length_m, 0.0),
            _ => unreachable!("only a quick release is load-controlled"),
        },
    };
    let u0 = protocol.stimulus_at(0.0);
    let mut st: UnitState = unit.start(u0, l, v, dt)?;
    let mut res = ErgometerRun::default();
    let rows = n / protocol.record_every + 1;
    for col in [&mut res.time, &mut res.length, &mut res.speed, &mut res.stimulus, &mut res.activation, &mut res.state] {
        col.reserve(rows);
    }
    res.output.reserve(rows);
    let record = |res: &mut ErgometerRun, t: f64, l: f64, v: f64, u: f64, st: &UnitState| {
        res.time.push(t);
        res.length.push(l);
        res.speed.push(v);
        res.stimulus.push(u);
        res.activation.push(st.effective_activation);
        res.state.push(st.x);
        res.output.push(st.out);
    };
    record(&mut res, 0.0, l, v, u0, &st);
    let mut released = false;
    for k in 0..n {
        let t1 = (k + 1) as f64 * dt;
        let u1 = protocol.stimulus_at(t1);
        let (l0, v0) = (l, v);
        match protocol.length_at(t1) {
            Some((l1, v1)) => {
                l = l1;
                v = v1;
            }
            None => {
                let LengthProgram::QuickRelease { load_n, mass_kg, stop_m, .. } = &protocol.length else { unreachable!() };
                if !released {
                    released = true;
                    check_lever_stability(unit.contraction, &MtcInput { length: l, speed: v, activation: st.effective_activation }, st.x, *mass_kg, dt)?;
                }
                // Lever: m v̇ = load − F (the load pulls the MTC longer), semi-implicit Euler.
                v += dt * (load_n - st.out.force) / mass_kg;
                l += dt * v;
                if l < *stop_m {
                    l = *stop_m;
                    v = v.max(0.0);
                }
            }
        }
        let out = unit.advance(&mut st, u1, l0, v0, l, v, dt);
        if !(st.x.is_finite() && out.force.is_finite()) {
            return Err(Error::Numerical {
                context: format!("ergometer `{}` with {}", protocol.name, unit.contraction.name()),
                message: format!("the state became non-finite at t = {t1:.4} s (L = {l:.6} m); reduce dt_s"),
            });
        }
        if (k + 1) % protocol.record_every == 0 {
            record(&mut res, t1, l, v, u1, &st);
        }
    }
    Ok(res)
}

/// The lever's explicit step is stable while ω Δt < 2 with ω² = k/m, k the
/// MTC's stiffness at the release; refuse clearly instead of oscillating.
fn check_lever_stability(model: &dyn Contraction, input: &MtcInput, x: f64, mass: f64, dt: f64) -> Result<()> {
    let h = 1e-6 * model.hill().tendon_slack_length.max(1e-3);
    let f = |dl: f64| {
        let mut i = *input;
        i.length += dl;
        let mut xx = x;
        integrate(model, input, &i, 1e-9, &mut xx).force
    };
    let k = ((f(h) - f(-h)) / (2.0 * h)).abs();
    let omega_dt = (k / mass).sqrt() * dt;
    if omega_dt > 1.0 {
        return Err(Error::invalid(
            "ergometer protocol",
            "length.mass_kg",
            format!("the MTC's stiffness {k:.3e} N/m on a {mass} kg lever gives ω·Δt = {omega_dt:.2}, too large for the lever's explicit step"),
            format!("raise mass_kg above {:.3e} kg or lower dt_s below {:.3e} s", k * dt * dt, (mass / k).sqrt()),
        ));
    }
    Ok(())
}
