//! A combined additive and proportional error model of the measured torque:
//! Var(τ_meas − τ_model) = a + b·τ̂², τ̂ the model's torque — a variance
//! function of the mean, estimated and then used as weights (generalised
//! least squares; Carroll & Ruppert 1988, Transformation and Weighting in
//! Regression, ch. 2). The additive part comes from the torque's successive
//! differences (von Neumann et al. 1941, Ann Math Stat 12:367).
//!
//! Why the torque needs one: the error of an EMG-driven model is mostly the
//! error of its input — the EMG amplitude estimate fluctuates by a few per
//! cent of its level on a plateau — and it reaches the torque multiplied by
//! the active force, so a maximal hold's samples scatter ten times as much as
//! a relaxed rest's, where only the dynamometer's noise is left. Unweighted,
//! the large-torque samples drown the rests, which are where a torque offset,
//! a gravity-correction error or a shifted passive curve show most clearly.

use serde::Serialize;

use super::ReplayTrial;

/// σ² = a + b τ̂² of the torque error.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct ErrorModel {
    /// Additive part √a (N m): the error where the model's torque is zero.
    pub additive_nm: f64,
    /// Proportional part √b: the error per newton-metre of model torque.
    pub proportional: f64,
}

impl ErrorModel {
    /// The additive part from the measurement noise rather than from the
    /// residuals (which carry the missing effect too: fitted to them, a
    /// torque offset's rest residual passes for noise and the rests lose the
    /// weight that would reveal it): the robust standard deviation of
    /// successive differences of the residual (von Neumann's mean squared
    /// successive difference, with the median for the mean: σ =
    /// median|Δe| / (0.6745 √2)), over the steps of `series` — (error, model
    /// torque) per step, one series per trial — in the quarter with the
    /// smallest model torque, where the smooth model error changes least
    /// from one step to the next. The proportional part then by least
    /// squares of e² − a on τ̂² (b ≥ 0).
    pub fn fit_with_noise(series: &[Vec<(f64, f64)>]) -> Option<ErrorModel> {
        let mut all: Vec<(f64, f64)> = series.iter().flatten().copied().filter(|(e, m)| e.is_finite() && m.is_finite()).collect();
        if all.len() < 8 {
            return None;
        }
        let mut mags: Vec<f64> = all.iter().map(|(_, m)| m.abs()).collect();
        mags.sort_by(f64::total_cmp);
        let cut = mags[mags.len() / 4];
        let mut diffs: Vec<f64> =
            series.iter().flat_map(|s| s.windows(2).filter(|w| w[0].1.abs() <= cut && w[1].1.abs() <= cut).map(|w| (w[1].0 - w[0].0).abs()).collect::<Vec<_>>()).filter(|d| d.is_finite()).collect();
        if diffs.len() < 8 {
            return None;
        }
        diffs.sort_by(f64::total_cmp);
        let noise = diffs[diffs.len() / 2] / (0.6745 * std::f64::consts::SQRT_2);
        let ms = all.iter().map(|(e, _)| e * e).sum::<f64>() / all.len() as f64;
        let a = (noise * noise).max(0.01 * ms);
        if !(a > 0.0 && a.is_finite()) {
            return None; // a perfect fit: nothing to weight by
        }
        let (sxx, sxy) = all.drain(..).fold((0.0, 0.0), |(sxx, sxy), (e, m)| {
            let x = m * m;
            (sxx + x * x, sxy + x * (e * e - a))
        });
        let b = if sxx > 0.0 { (sxy / sxx).max(0.0) } else { 0.0 };
        Some(ErrorModel { additive_nm: a.sqrt(), proportional: b.sqrt() })
    }

    /// Standard deviation of the torque error where the model gives `torque` (N m).
    pub fn sigma(&self, torque: f64) -> f64 {
        (self.additive_nm.powi(2) + (self.proportional * torque).powi(2)).sqrt()
    }

    /// The (error, model torque) pairs of the scored steps of `trial`.
    pub fn samples<'a>(trial: &'a ReplayTrial, simulated: &'a [f64]) -> impl Iterator<Item = (f64, f64)> + 'a {
        trial.errors(simulated).zip(&trial.weight).zip(simulated).filter(|((_, w), _)| **w > 0.0).map(|((e, _), m)| (e, *m))
    }

    /// Weight `trial`'s steps by this model, at the model torque `simulated`.
    pub fn apply(&self, trial: &mut ReplayTrial, simulated: &[f64]) {
        trial.precision = Some(simulated.iter().map(|m| 1.0 / self.sigma(*m)).collect());
    }
}

#[cfg(test)]
mod tests {
    use super::ErrorModel;

    /// White noise of SD 0.3 N m plus a smooth model error (a 1.5 N m offset
    /// and a slow 2 % wobble of the torque): the additive part comes out at
    /// the noise, not at the offset (analytic: successive differences of the
    /// smooth part are ~0), the proportional part near the wobble's RMS.
    #[test]
    fn additive_part_from_the_noise() {
        // A deterministic pseudo-Gaussian sequence (sum of 12 uniforms − 6).
        let mut s = 12345u64;
        let mut uniform = || {
            s = s.wrapping_mul(6364136223846793005).wrapping_add(1442695040888963407);
            (s >> 11) as f64 / (1u64 << 53) as f64
        };
        let series: Vec<Vec<(f64, f64)>> = (0..4)
            .map(|k| {
                (0..4000)
                    .map(|i| {
                        let t = i as f64 * 0.004;
                        let torque = if (i / 500) % 2 == 0 { 0.0 } else { 40.0 + 10.0 * k as f64 };
                        let g: f64 = (0..12).map(|_| uniform()).sum::<f64>() - 6.0;
                        (1.5 + 0.02 * torque * (2.0 * t).sin() * std::f64::consts::SQRT_2 + 0.3 * g, torque)
                    })
                    .collect()
            })
            .collect();
        let fit = ErrorModel::fit_with_noise(&series).expect("fit");
        assert!((fit.additive_nm - 0.3).abs() < 0.02, "{fit:?}");
        assert!(fit.proportional > 0.01 && fit.proportional < 0.06, "{fit:?}");
    }
}
