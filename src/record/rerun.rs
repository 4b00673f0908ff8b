//! Headless rerun recordings (`.rrd`) of trials: bones moving with the pose,
//! MTC paths coloured by activation, and time series of angle, speed,
//! measured and simulated torque, and per-MTC activation, force and fibre
//! length. Static geometry (meshes, wrap surfaces, series styles) is logged
//! once; time series are decimated to `log_hz` and sent in columns; the
//! `sim_time` timeline comes from integer step counts; a blueprint lays the
//! views out, one tab per trial.

use std::path::Path;

use rerun::{RecordingStream, RecordingStreamBuilder};

use crate::error::{Error, Result};
use crate::geometry::GeometryState;
use crate::model::Model;
use crate::sim::TrialResult;

/// A recording being written to a file.
pub struct Recorder {
    rec: RecordingStream,
    trials: Vec<String>,
    log_hz: f64,
}

fn rr(e: impl std::fmt::Display) -> Error {
    Error::Numerical { context: "rerun recording".into(), message: e.to_string() }
}

/// Activation 0..1 → colour (blue, relaxed, to red, fully active).
fn activation_color(a: f64) -> rerun::Color {
    let a = a.clamp(0.0, 1.0) as f32;
    rerun::Color::from_rgb((40.0 + 215.0 * a) as u8, (90.0 * (1.0 - a) + 40.0) as u8, (230.0 * (1.0 - a) + 25.0) as u8)
}

fn path_name(trial: &str) -> String {
    trial.chars().map(|c| if c.is_ascii_alphanumeric() || c == '_' || c == '-' { c } else { '_' }).collect()
}

impl Recorder {
    /// Create `path` (refusing to replace a file that is not a rerun recording).
    pub fn create(path: &Path, force: bool, log_hz: f64) -> Result<Recorder> {
        crate::model::write::check_overwrite_data(path, force)?;
        let rec = RecordingStreamBuilder::new("brachium").save(path).map_err(rr)?;
        rec.set_log_time_enabled(false);
        Ok(Recorder { rec, trials: Vec::new(), log_hz })
    }

    /// Log one trial under `trials/<name>`.
    pub fn log_trial(&mut self, model: &Model, res: &TrialResult, dt: f64, shoulder: f64) -> Result<()> {
        let name = path_name(&res.name);
        let root = format!("trials/{name}");
        let rec = &self.rec;
        // Static: bone meshes under each link frame.
        for (l, link) in model.links.iter().enumerate() {
            for v in &link.visuals {
                let stem = v.mesh.file_stem().map(|s| s.to_string_lossy().to_string()).unwrap_or_default();
                if let Ok(asset) = rerun::Asset3D::from_file_path(&v.mesh) {
                    rec.log_static(format!("{root}/world/{}/{stem}", model.links[l].name), &asset).map_err(rr)?;
                }
            }
        }
        rec.log_static(format!("{root}/world"), &rerun::ViewCoordinates::RIGHT_HAND_Y_UP()).map_err(rr)?;
        // Decimation.
        let every = {
            let row_dt = if res.len() > 1 { res.time[1] - res.time[0] } else { dt };
            ((1.0 / self.log_hz) / row_dt).round().max(1.0) as usize
        };
        let rows: Vec<usize> = (0..res.len()).step_by(every).collect();
        let times: Vec<f64> = rows.iter().map(|&r| res.step[r] as f64 * dt).collect();
        let tc = || rerun::TimeColumn::new_duration_secs("sim_time", times.iter().copied());
        let send = |entity: String, values: Vec<f64>| -> Result<()> {
            rec.send_columns(entity, [tc()], rerun::Scalars::new(values).columns_of_unit_batches().map_err(rr)?).map_err(rr)
        };
        let pick = |v: &[f64], f: &dyn Fn(f64) -> f64| -> Vec<f64> { rows.iter().map(|&r| f(v[r])).collect() };
        send(format!("{root}/plots/angle_deg"), pick(&res.elbow, &|x| x.to_degrees()))?;
        send(format!("{root}/plots/velocity_dps"), pick(&res.elbow_velocity, &|x| x.to_degrees()))?;
        send(format!("{root}/plots/torque_nm/simulated"), pick(&res.torque, &|x| x))?;
        send(format!("{root}/plots/torque_nm/mtc"), pick(&res.mtc_torque, &|x| x))?;
        for (n, v) in &res.measured {
            if n.contains("torque") {
                send(format!("{root}/plots/torque_nm/measured"), rows.iter().map(|&r| v.get(r).copied().unwrap_or(f64::NAN)).collect())?;
            } else {
                send(format!("{root}/plots/measured/{}", path_name(n)), rows.iter().map(|&r| v.get(r).copied().unwrap_or(f64::NAN)).collect())?;
            }
        }
        let m = res.mtc_names.len();
        for (k, mname) in res.mtc_names.iter().enumerate() {
            let col = |series: &[f64], f: &dyn Fn(f64) -> f64| -> Vec<f64> { rows.iter().map(|&r| f(series[r * m + k])).collect() };
            send(format!("{root}/plots/activation/{mname}"), col(&res.activation, &|x| x))?;
            send(format!("{root}/plots/force_n/{mname}"), col(&res.force, &|x| x))?;
            send(format!("{root}/plots/fiber_length_m/{mname}"), col(&res.fiber_length, &|x| x))?;
        }
        // Poses and paths, frame by frame at the log rate.
        let mut geo = GeometryState::new(model);
        let mut q = model.default_pose();
        if let Some(s) = model.shoulder_coordinate() {
            q[s] = shoulder;
        }
        let e = model.elbow_coordinate();
        for (i, &r) in rows.iter().enumerate() {
            rec.set_duration_secs("sim_time", times[i]);
            q[e] = res.elbow[r];
            geo.update_paths(model, &q);
            for (l, link) in model.links.iter().enumerate() {
                let x = geo.poses.world[l];
                let t = x.translation.vector;
                let c = x.rotation.coords;
                let tr = rerun::Transform3D::from_translation_rotation([t.x as f32, t.y as f32, t.z as f32], rerun::Quaternion::from_xyzw([c.x as f32, c.y as f32, c.z as f32, c.w as f32]));
                rec.log(format!("{root}/world/{}", link.name), &tr).map_err(rr)?;
            }
            for (k, mname) in res.mtc_names.iter().enumerate() {
                let pts: Vec<[f32; 3]> = geo.paths[k].points.iter().map(|p| [p.world.x as f32, p.world.y as f32, p.world.z as f32]).collect();
                let a = res.activation[r * m + k];
                rec.log(
                    format!("{root}/world/mtc/{mname}"),
                    &rerun::LineStrips3D::new([pts]).with_colors([activation_color(a)]).with_radii([0.003f32]),
                )
                .map_err(rr)?;
            }
        }
        self.trials.push(name);
        Ok(())
    }

    /// Send the layout (one tab per trial: 3-D view, angle/speed, torque, per-MTC series) and close the file.
    pub fn finish(self) -> Result<()> {
        use rerun::blueprint::{Blueprint, Horizontal, Spatial3DView, Tabs, TimeSeriesView, Vertical};
        let tabs: Vec<rerun::blueprint::ContainerLike> = self
            .trials
            .iter()
            .map(|t| {
                let root = format!("trials/{t}");
                Horizontal::new([
                    Spatial3DView::new("arm").with_origin(format!("{root}/world")).into(),
                    Vertical::new([
                        TimeSeriesView::new("angle & speed").with_contents([format!("{root}/plots/angle_deg"), format!("{root}/plots/velocity_dps")]).into(),
                        TimeSeriesView::new("torque (N m)").with_origin(format!("{root}/plots/torque_nm")).into(),
                        TimeSeriesView::new("activation").with_origin(format!("{root}/plots/activation")).into(),
                        TimeSeriesView::new("force (N)").with_origin(format!("{root}/plots/force_n")).into(),
                        TimeSeriesView::new("fibre length (m)").with_origin(format!("{root}/plots/fiber_length_m")).into(),
                    ])
                    .into(),
                ])
                .with_name(t.clone())
                .into()
            })
            .collect();
        if !tabs.is_empty() {
            Blueprint::new(Tabs::new(tabs)).send(&self.rec, Default::default()).map_err(rr)?;
        }
        self.rec.flush_blocking().map_err(rr)?;
        Ok(())
    }
}
