//! What the dynamometer does to the measurement (`[measurement]` in the
//! model file): the errors labs fight on the machine side, not in the
//! muscles. Each is zero (absent) unless the model file gives it; the
//! discrepancy workflow adds them by name like the physiological effects.

use serde::{Deserialize, Serialize};

/// Dynamometer-side errors between the subject and the recorded signals.
///
/// - `angle_offset_deg` δ: the recorded lever angle is the anatomical elbow
///   angle plus δ (joint and machine axes misaligned, or the zero set off);
///   the model sees q_recorded − δ.
/// - `torque_offset_nm` c₀ and `torque_drift_nm_per_s` c₁: the recorded
///   torque carries c₀ + c₁ t_s, t_s the time since the session started
///   (a zero that was not tared, or drifts with the strain gauge's warm-up).
/// - `gravity_correction_error` e: the machine's gravity correction removes
///   (1 − e) of the limb's weight torque, so e g(q) stays in the record.
#[derive(Debug, Clone, Copy, PartialEq, Default, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct MeasurementParams {
    /// Angle offset δ (degrees, recorded − anatomical).
    #[serde(default)]
    pub angle_offset_deg: f64,
    /// Torque offset c₀ (N m).
    #[serde(default)]
    pub torque_offset_nm: f64,
    /// Torque drift c₁ (N m/s of session time).
    #[serde(default)]
    pub torque_drift_nm_per_s: f64,
    /// Fraction e of the limb's weight torque the gravity correction leaves in.
    #[serde(default)]
    pub gravity_correction_error: f64,
}

impl MeasurementParams {
    /// Whether every error is zero.
    pub fn is_zero(&self) -> bool {
        *self == Self::default()
    }

    /// Names of the errors that are not zero.
    pub fn enabled(&self) -> Vec<&'static str> {
        let mut v = Vec::new();
        if self.angle_offset_deg != 0.0 {
            v.push("angle_offset");
        }
        if self.torque_offset_nm != 0.0 || self.torque_drift_nm_per_s != 0.0 {
            v.push("torque_offset");
        }
        if self.gravity_correction_error != 0.0 {
            v.push("gravity_correction_error");
        }
        v
    }

    /// Check the values (`label` names the file).
    pub fn check(&self, label: &str) -> crate::error::Result<()> {
        use crate::error::Error;
        let fields = [
            ("measurement.angle_offset_deg", self.angle_offset_deg, 30.0, "a misalignment of more than 30° is a wrong zero: fix the angle column"),
            ("measurement.torque_offset_nm", self.torque_offset_nm, 100.0, "give the offset in N m"),
            ("measurement.torque_drift_nm_per_s", self.torque_drift_nm_per_s, 1.0, "give the drift in N m per second of session time"),
            ("measurement.gravity_correction_error", self.gravity_correction_error, 1.0, "give the fraction of the weight torque left in, within [−1, 1]"),
        ];
        for (field, v, limit, fix) in fields {
            if !(v.is_finite() && v.abs() <= limit) {
                return Err(Error::invalid(label, field, format!("{v} is not a finite value within ±{limit}"), fix));
            }
        }
        Ok(())
    }
}
