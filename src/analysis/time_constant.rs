//! The 63.2 % time constant of a force rise (seed 004 §3: the time the force
//! takes to reach 63.2 % of its final value), interpolated between samples.

/// Time from `t_start` until `force` first reaches F₀ + 0.632 (F_final − F₀),
/// with F₀ the force at `t_start` and F_final the last sample's; `None` if it
/// never does.
pub fn time_constant_632(time: &[f64], force: &[f64], t_start: f64) -> Option<f64> {
    let i0 = time.iter().position(|&t| t >= t_start)?;
    let f0 = force[i0];
    let target = f0 + (1.0 - (-1f64).exp()) * (force[force.len() - 1] - f0);
    let rising = target >= f0;
    for i in i0 + 1..force.len() {
        let reached = if rising { force[i] >= target } else { force[i] <= target };
        if reached {
            let w = (target - force[i - 1]) / (force[i] - force[i - 1]);
            return Some(time[i - 1] + w * (time[i] - time[i - 1]) - t_start);
        }
    }
    None
}
