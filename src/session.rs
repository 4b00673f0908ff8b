//! Top-level runs built from the stages: isometric sweeps, isokinetic and
//! other dynamometer trials, the built-in Biodex session. The CLI calls these.

use crate::control::{Constant, Controller};
use crate::error::{Error, Result};
use crate::model::Model;
use crate::protocol::{Dynamometer, DynamometerSettings, Mode};
use crate::sim::{SimOptions, Simulation, TrialResult};

/// Activation or excitation level per MTC group, as `GROUP=VALUE` items
/// (GROUP: an MTC name, a group of the model such as `flexors`, or `all`).
pub fn levels(model: &Model, spec: &str, default: f64) -> Result<Vec<f64>> {
    let mut v = vec![default; model.mtcs.len()];
    for item in spec.split(',').map(str::trim).filter(|s| !s.is_empty()) {
        let (g, val) = item.split_once('=').ok_or_else(|| Error::invalid("<cli --activation>", item, "expected GROUP=VALUE", "e.g. flexors=1,extensors=0"))?;
        let val: f64 = val.trim().parse().map_err(|_| Error::invalid("<cli --activation>", item, "value is not a number", "give a value in [0, 1]"))?;
        if !(0.0..=1.0).contains(&val) {
            return Err(Error::invalid("<cli --activation>", item, "value outside [0, 1]", "give a value in [0, 1]"));
        }
        let g = g.trim();
        let mut hit = false;
        for (k, m) in model.mtcs.iter().enumerate() {
            if g == "all" || m.name == g || m.groups.iter().any(|x| x == g) {
                v[k] = val;
                hit = true;
            }
        }
        if !hit {
            let mut groups: Vec<&str> = model.mtcs.iter().flat_map(|m| m.groups.iter().map(|s| s.as_str())).collect();
            groups.sort();
            groups.dedup();
            return Err(Error::invalid(
                "<cli --activation>",
                g,
                "no MTC or group of that name",
                format!("use all, an MTC name, or one of the groups: {}", groups.join(", ")),
            ));
        }
    }
    Ok(v)
}

/// One steady isometric result.
#[derive(Debug, Clone)]
pub struct IsometricRow {
    /// Elbow angle (rad).
    pub elbow: f64,
    /// Net MTC torque about the elbow (N m).
    pub mtc_torque: f64,
    /// Torque on the dynamometer (N m).
    pub torque: f64,
    /// MTC forces (N).
    pub forces: Vec<f64>,
}

/// Hold each angle isometrically for `hold_s` with constant `values` (as
/// activations or excitations) and report the state at the end of the hold.
pub fn isometric(model: &Model, angles: &[f64], values: &[f64], as_activation: bool, hold_s: f64, opts: &SimOptions, settings: DynamometerSettings) -> Result<Vec<IsometricRow>> {
    let elbow = model.elbow_coordinate();
    angles
        .iter()
        .map(|&q| {
            let mut ctl = Constant { values: values.to_vec(), as_activation };
            let dyno = Dynamometer::new(Mode::Isometric { angle_deg: q.to_degrees() }, settings, model.coordinates[elbow].range);
            let mut sim = Simulation::new(model, opts.clone(), Some(dyno), q, &mut ctl)?;
            let steps = (hold_s / opts.dt).round().max(1.0) as usize;
            for _ in 0..steps {
                sim.step(&mut ctl);
            }
            Ok(IsometricRow { elbow: q, mtc_torque: sim.mtc_torque, torque: sim.dynamometer_torque(), forces: sim.mtc.iter().map(|m| m.applied_force).collect() })
        })
        .collect()
}

/// Run one dynamometer trial of `duration` seconds with controller `ctl`.
pub fn trial(model: &Model, name: &str, mode: Mode, settings: DynamometerSettings, duration: f64, opts: &SimOptions, ctl: &mut dyn Controller) -> Result<TrialResult> {
    let elbow = model.elbow_coordinate();
    let dyno = Dynamometer::new(mode, settings, model.coordinates[elbow].range);
    let start = dyno.start_angle().unwrap_or(model.coordinates[elbow].default_value);
    let mut opts = opts.clone();
    opts.shoulder = Some(settings.shoulder_deg.to_radians());
    let mut sim = Simulation::new(model, opts, Some(dyno), start, ctl)?;
    let mut res = TrialResult::new(name, model.mtcs.iter().map(|m| m.name.clone()).collect());
    sim.run(duration, ctl, &mut res);
    Ok(res)
}
