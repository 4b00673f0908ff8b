//! The isolated-muscle ergometer loop: one MTC, its length prescribed by an
//! [`ErgometerProtocol`] (or, after a quick release, set by a lever carrying a
//! constant load), its stimulus given as activation or excitation. Each step:
//! stimulus → activation → length (prescribed, or the lever's semi-implicit
//! Euler step against the MTC force) → contraction (the model's own
//! integrator) → record.

use crate::error::{Error, Result};
use crate::muscle::{integrate, ActivationDynamics, Contraction, MtcInput, MtcOutput};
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
    /// Activation.
    pub activation: Vec<f64>,
    /// The contraction model's state.
    pub state: Vec<f64>,
    /// Model outputs.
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

/// Run `protocol` on `model` with activation dynamics `dynamics` (used when the
/// stimulus is an excitation).
pub fn run(model: &dyn Contraction, dynamics: &ActivationDynamics, protocol: &ErgometerProtocol) -> Result<ErgometerRun> {
    let dt = protocol.dt_s;
    let n = (protocol.duration_s / dt).round() as usize;
    let excitation = protocol.stimulus_is == StimulusMeaning::Excitation;
    let act_of = |u: f64| if excitation { dynamics.steady_state(u) } else { u.clamp(0.0, 1.0) };
    let (mut l, mut v) = match protocol.length_at(0.0) {
        Some(lv) => lv,
        None => match &protocol.length {
            LengthProgram::QuickRelease { length_m, .. } => (*length_m, 0.0),
            _ => unreachable!("only a quick release is load-controlled"),
        },
    };
    let mut u = protocol.stimulus_at(0.0);
    let mut a = act_of(u);
    let mut input = MtcInput { length: l, speed: v, activation: a };
    let mut x = model.equilibrium(&input)?;
    let mut out = model.evaluate(&input, x).1;
    let mut res = ErgometerRun::default();
    let rows = n / protocol.record_every + 1;
    for col in [&mut res.time, &mut res.length, &mut res.speed, &mut res.stimulus, &mut res.activation, &mut res.state] {
        col.reserve(rows);
    }
    res.output.reserve(rows);
    let record = |res: &mut ErgometerRun, t: f64, input: &MtcInput, u: f64, x: f64, out: MtcOutput| {
        res.time.push(t);
        res.length.push(input.length);
        res.speed.push(input.speed);
        res.stimulus.push(u);
        res.activation.push(input.activation);
        res.state.push(x);
        res.output.push(out);
    };
    record(&mut res, 0.0, &input, u, x, out);
    let mut released = false;
    for k in 0..n {
        let t1 = (k + 1) as f64 * dt;
        let u1 = protocol.stimulus_at(t1);
        let a1 = if excitation { dynamics.step(a, u, u1, dt) } else { u1.clamp(0.0, 1.0) };
        match protocol.length_at(t1) {
            Some((l1, v1)) => {
                l = l1;
                v = v1;
            }
            None => {
                let LengthProgram::QuickRelease { load_n, mass_kg, stop_m, .. } = &protocol.length else { unreachable!() };
                if !released {
                    released = true;
                    check_lever_stability(model, &input, x, *mass_kg, dt)?;
                }
                // Lever: m v̇ = load − F (load pulls the MTC longer), semi-implicit Euler.
                v += dt * (load_n - out.force) / mass_kg;
                l += dt * v;
                if l < *stop_m {
                    l = *stop_m;
                    v = v.max(0.0);
                }
            }
        }
        let next = MtcInput { length: l, speed: v, activation: a1 };
        out = integrate(model, &input, &next, dt, &mut x);
        if !(x.is_finite() && out.force.is_finite()) {
            return Err(Error::Numerical {
                context: format!("ergometer `{}` with {}", protocol.name, model.name()),
                message: format!("the state became non-finite at t = {t1:.4} s (L = {l:.6} m, a = {a1:.3}); reduce dt_s"),
            });
        }
        input = next;
        a = a1;
        u = u1;
        if (k + 1) % protocol.record_every == 0 {
            record(&mut res, t1, &input, u, x, out);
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
