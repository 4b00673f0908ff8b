//! Seed 000's determination of the elastic constants from experiments (van
//! Zandwijk et al. 1996 §2.3.1): the SEE spring constant from quick releases
//! by fitting eq 1, ΔF = −k_SEE Δl² + 2 √(F k_SEE) Δl, to the drops in force
//! ΔF at the rapid length changes Δl from force F; the passive MTC's
//! effective constant k_eff from passive forces F = k_eff (L − L₀)²; and the
//! PEE constant from eq 3, k_eff = k_SEE k_PEE / (k_SEE + k_PEE + 2 √(k_SEE k_PEE)),
//! solved for k_PEE: 1/√k_PEE = 1/√k_eff − 1/√k_SEE.

use crate::error::{Error, Result};

/// One quick release: the force before it (N), the rapid MTC length change (m, > 0 shortening) and the force drop (N, > 0).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct QuickRelease {
    /// Force at the onset of the release F (N).
    pub force_n: f64,
    /// Rapid change in MTC length Δl (m).
    pub length_change_m: f64,
    /// Drop in force ΔF (N).
    pub force_drop_n: f64,
}

/// k_SEE (N/m²) by least squares of eq 1 over `releases` (Gauss–Newton in s = √k_SEE).
pub fn see_stiffness(releases: &[QuickRelease]) -> Result<f64> {
    let what = "SEE stiffness from quick releases (seed 000 eq 1)";
    if releases.is_empty() || releases.iter().any(|r| !(r.force_n > 0.0 && r.length_change_m > 0.0 && r.force_drop_n > 0.0 && r.force_drop_n <= r.force_n)) {
        return Err(Error::invalid(what, "releases", "each release needs F > 0, Δl > 0 and 0 < ΔF ≤ F", "give at least one release with positive force, length change and force drop"));
    }
    // Linear start: ΔF ≈ 2 √F s Δl.
    let mut s = releases.iter().map(|r| r.force_drop_n * 2.0 * r.force_n.sqrt() * r.length_change_m).sum::<f64>() / releases.iter().map(|r| 4.0 * r.force_n * r.length_change_m.powi(2)).sum::<f64>();
    for _ in 0..50 {
        let (mut jtr, mut jtj) = (0.0, 0.0);
        for r in releases {
            let dl = r.length_change_m;
            let res = r.force_drop_n - (2.0 * r.force_n.sqrt() * s * dl - s * s * dl * dl);
            let j = -(2.0 * r.force_n.sqrt() * dl - 2.0 * s * dl * dl);
            jtr += j * res;
            jtj += j * j;
        }
        let step = -jtr / jtj;
        s += step;
        if step.abs() < 1e-14 * s.abs() {
            break;
        }
    }
    if !(s > 0.0 && s.is_finite()) {
        return Err(Error::Numerical { context: what.into(), message: format!("the fit gave √k = {s}") });
    }
    Ok(s * s)
}

/// The passive MTC's k_eff (N/m²) and slack length L₀ (m) from passive (length, force) samples with F > 0:
/// √F = √k_eff (L − L₀) fitted as a straight line.
pub fn effective_passive_stiffness(samples: &[(f64, f64)]) -> Result<(f64, f64)> {
    let pts: Vec<(f64, f64)> = samples.iter().filter(|(_, f)| *f > 0.0).map(|(l, f)| (*l, f.sqrt())).collect();
    if pts.len() < 2 {
        return Err(Error::invalid("passive stiffness (seed 000 eq 3)", "samples", "fewer than two lengths with passive force", "give passive forces at two or more lengths beyond slack"));
    }
    let n = pts.len() as f64;
    let (ml, mf) = (pts.iter().map(|p| p.0).sum::<f64>() / n, pts.iter().map(|p| p.1).sum::<f64>() / n);
    let slope = pts.iter().map(|(l, f)| (l - ml) * (f - mf)).sum::<f64>() / pts.iter().map(|(l, _)| (l - ml).powi(2)).sum::<f64>();
    Ok((slope * slope, ml - mf / slope))
}

/// k_PEE from eq 3 given the passive MTC's k_eff and k_SEE (both N/m²); k_eff must be below k_SEE.
pub fn pee_stiffness(k_eff: f64, k_see: f64) -> Result<f64> {
    let inv = 1.0 / k_eff.sqrt() - 1.0 / k_see.sqrt();
    if !(k_eff > 0.0 && k_see > 0.0 && inv > 0.0) {
        return Err(Error::invalid("PEE stiffness (seed 000 eq 3)", "k_eff", format!("k_eff {k_eff} with k_SEE {k_see}"), "in series the passive MTC is softer than its SEE: k_eff < k_SEE"));
    }
    Ok(1.0 / (inv * inv))
}
