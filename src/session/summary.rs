//! What a trial's result comes to: its peak torques and where they occur.

use crate::sim::TrialResult;

/// Peak torques of a trial for the summary table.
#[derive(Debug, Clone)]
pub struct Peaks {
    /// Largest flexion torque (N m) and the angle it occurs at (deg).
    pub flexion: (f64, f64),
    /// Largest extension torque (N m, negative) and its angle (deg).
    pub extension: (f64, f64),
}

/// Peak flexion and extension torque of a result.
pub fn peaks(res: &TrialResult) -> Peaks {
    let mut f = (f64::NEG_INFINITY, 0.0);
    let mut e = (f64::INFINITY, 0.0);
    for (i, t) in res.torque.iter().enumerate() {
        if *t > f.0 {
            f = (*t, res.elbow[i].to_degrees());
        }
        if *t < e.0 {
            e = (*t, res.elbow[i].to_degrees());
        }
    }
    Peaks { flexion: f, extension: e }
}
