//! Headless rerun recordings (`.rrd`) of trials: bones moving with the pose,
//! MTC paths coloured by activation, and time series of angle, speed,
//! measured and simulated torque, and per-MTC activation, force and fibre
//! length. Static geometry (meshes, wrap surfaces, series styles) is logged
//! once; time series are decimated to `log_hz`, the 3-D frames to a
//! third of that ([`POSE_DECIMATION`]), and everything is sent in columns; the
//! `sim_time` timeline comes from integer step counts; a blueprint lays the
//! views out, one tab per trial.

use std::path::Path;

use rerun::{RecordingStream, RecordingStreamBuilder};

use crate::error::{Error, Result};
use crate::geometry::GeometryState;
use crate::model::Model;
use crate::sim::TrialResult;

/// A recording being written to a file. Trials follow each other on one
/// `sim_time` timeline (with a gap between them), so the arm replays the
/// session; the bone meshes are logged once.
pub struct Recorder {
    rec: RecordingStream,
    /// The recording, held in memory until [`Recorder::finish`] writes it whole.
    storage: rerun::sink::MemorySinkStorage,
    path: std::path::PathBuf,
    log_hz: f64,
    /// Steps (of the first trial's step size) already used on the timeline.
    offset_steps: u64,
    meshes_logged: bool,
    trials: Vec<(String, f64)>,
}

fn rr(e: impl std::fmt::Display) -> Error {
    Error::Numerical { context: "rerun recording".into(), message: e.to_string() }
}

/// Activation 0..1 → colour (blue, relaxed, to red, fully active).
fn activation_color(a: f64) -> rerun::Color {
    let a = a.clamp(0.0, 1.0) as f32;
    rerun::Color::from_rgb((40.0 + 215.0 * a) as u8, (90.0 * (1.0 - a) + 40.0) as u8, (230.0 * (1.0 - a) + 25.0) as u8)
}

/// The 3-D frames (bone poses, MTC paths) are every this many scalar
/// samples: 33 Hz at the default 100 Hz, a viewer's frame rate. Each frame
/// costs an exact path update (wrapping included, about 0.1 ms), so at the
/// scalar series' rate the 3-D view was two thirds of a recording's cost.
pub const POSE_DECIMATION: usize = 3;

/// Pause between trials on the timeline (s).
pub const TRIAL_GAP_S: f64 = 0.5;

impl Recorder {
    /// A recording to be written to `path` (refusing, before anything is
    /// simulated or written, a file that is not a rerun recording, or a FIFO
    /// nobody reads). The recording is kept in memory and written whole by
    /// [`Recorder::finish`] through a temporary file: rerun's own file sink
    /// only logs a failed write (a full disk would leave a truncated `.rrd`
    /// and a successful exit), this way every write error is an error.
    pub fn create(path: &Path, force: bool, log_hz: f64) -> Result<Recorder> {
        crate::safe_write::check_overwrite_data(path, force)?;
        crate::safe_write::check_stream_target(path)?;
        let (rec, storage) = RecordingStreamBuilder::new("brachium").memory().map_err(rr)?;
        rec.set_log_time_enabled(false);
        Ok(Recorder { rec, storage, path: path.to_path_buf(), log_hz, offset_steps: 0, meshes_logged: false, trials: Vec::new() })
    }

    fn log_static(&mut self, model: &Model) -> Result<()> {
        let rec = &self.rec;
        rec.log_static("world", &rerun::ViewCoordinates::RIGHT_HAND_Y_UP()).map_err(rr)?;
        for link in &model.links {
            for v in &link.visuals {
                let stem = v.mesh.file_stem().map(|s| s.to_string_lossy().to_string()).unwrap_or_default();
                let asset = rerun::Asset3D::from_file_path(&v.mesh).map_err(|e| Error::io(&v.mesh, e))?;
                rec.log_static(format!("world/{}/{stem}", link.name), &asset).map_err(rr)?;
            }
        }
        self.meshes_logged = true;
        Ok(())
    }

    /// Append one trial to the recording (`dt`: its step size, `shoulder`: its locked shoulder angle).
    pub fn log_trial(&mut self, model: &Model, res: &TrialResult, dt: f64, shoulder: f64) -> Result<()> {
        if !self.meshes_logged {
            self.log_static(model)?;
        }
        let rec = &self.rec;
        let every = {
            let row_dt = if res.len() > 1 { (res.step[1] - res.step[0]) as f64 * dt } else { dt };
            ((1.0 / self.log_hz) / row_dt).round().max(1.0) as usize
        };
        let rows: Vec<usize> = (0..res.len()).step_by(every).collect();
        let offset = self.offset_steps;
        // Timeline from integer step counts.
        let times: Vec<f64> = rows.iter().map(|&r| (offset + res.step[r]) as f64 * dt).collect();
        let start = offset as f64 * dt;
        rec.set_duration_secs("sim_time", start);
        rec.log("session/trial", &rerun::TextLog::new(format!("trial {}: {}", self.trials.len() + 1, res.name))).map_err(rr)?;
        let tc = || rerun::TimeColumn::new_duration_secs("sim_time", times.iter().copied());
        let send = |entity: String, values: Vec<f64>| -> Result<()> { rec.send_columns(entity, [tc()], rerun::Scalars::new(values).columns_of_unit_batches().map_err(rr)?).map_err(rr) };
        let pick = |v: &[f64], f: &dyn Fn(f64) -> f64| -> Vec<f64> { rows.iter().map(|&r| f(v[r])).collect() };
        send("plots/angle_deg".into(), pick(&res.elbow, &|x| x.to_degrees()))?;
        send("plots/velocity_dps".into(), pick(&res.elbow_velocity, &|x| x.to_degrees()))?;
        send("plots/torque_nm/simulated".into(), pick(&res.torque, &|x| x))?;
        send("plots/torque_nm/mtc".into(), pick(&res.mtc_torque, &|x| x))?;
        for (n, v) in &res.measured {
            let vals: Vec<f64> = rows.iter().map(|&r| v.get(r).copied().unwrap_or(f64::NAN)).collect();
            if n.contains("torque") {
                send("plots/torque_nm/measured".into(), vals)?;
            } else {
                send(format!("plots/measured/{n}"), vals)?;
            }
        }
        let m = res.mtc_names.len();
        for (k, mname) in res.mtc_names.iter().enumerate() {
            let col = |series: &[f64]| -> Vec<f64> { rows.iter().map(|&r| series[r * m + k]).collect() };
            send(format!("plots/activation/{mname}"), col(&res.activation))?;
            send(format!("plots/force_n/{mname}"), col(&res.force))?;
            send(format!("plots/fiber_length_m/{mname}"), col(&res.fiber_length))?;
        }
        // Poses and paths every [`POSE_DECIMATION`] scalar samples (a
        // viewer's frame rate), computed frame by frame and sent as one
        // column per entity (rerun's `send_columns`: a chunk per entity
        // instead of a log call per frame and entity). A frame at the same
        // elbow angle as the one before (a hold) reuses its geometry.
        let pose_rows: Vec<usize> = rows.iter().copied().step_by(POSE_DECIMATION).collect();
        let pose_times: Vec<f64> = times.iter().copied().step_by(POSE_DECIMATION).collect();
        let pose_tc = || rerun::TimeColumn::new_duration_secs("sim_time", pose_times.iter().copied());
        let mut geo = GeometryState::new(model);
        let mut q = model.default_pose();
        if let Some(s) = model.shoulder_coordinate() {
            q[s] = shoulder;
        }
        let e = model.elbow_coordinate();
        let nl = model.links.len();
        let mut translations: Vec<Vec<[f32; 3]>> = vec![Vec::with_capacity(pose_rows.len()); nl];
        let mut rotations: Vec<Vec<rerun::Quaternion>> = vec![Vec::with_capacity(pose_rows.len()); nl];
        let mut strips: Vec<Vec<Vec<[f32; 3]>>> = vec![Vec::with_capacity(pose_rows.len()); m];
        let mut colors: Vec<Vec<rerun::Color>> = vec![Vec::with_capacity(pose_rows.len()); m];
        let mut last_angle = f64::NAN;
        for &r in &pose_rows {
            if res.elbow[r] != last_angle {
                last_angle = res.elbow[r];
                q[e] = last_angle;
                geo.update_paths(model, &q);
            }
            for l in 0..nl {
                let x = geo.poses.world[l];
                let t = x.translation.vector;
                let c = x.rotation.coords;
                translations[l].push([t.x as f32, t.y as f32, t.z as f32]);
                rotations[l].push(rerun::Quaternion::from_xyzw([c.x as f32, c.y as f32, c.z as f32, c.w as f32]));
            }
            for k in 0..m {
                strips[k].push(geo.paths[k].points.iter().map(|p| [p.world.x as f32, p.world.y as f32, p.world.z as f32]).collect());
                colors[k].push(activation_color(res.activation[r * m + k]));
            }
        }
        for (l, link) in model.links.iter().enumerate() {
            let tr = rerun::Transform3D::update_fields().with_many_translation(std::mem::take(&mut translations[l])).with_many_quaternion(std::mem::take(&mut rotations[l]));
            rec.send_columns(format!("world/{}", link.name), [pose_tc()], tr.columns_of_unit_batches().map_err(rr)?).map_err(rr)?;
        }
        for (k, mname) in res.mtc_names.iter().enumerate() {
            let n = strips[k].len();
            let lines = rerun::LineStrips3D::update_fields().with_strips(std::mem::take(&mut strips[k])).with_colors(std::mem::take(&mut colors[k])).with_radii(vec![0.003f32; n]);
            rec.send_columns(format!("world/mtc/{mname}"), [pose_tc()], lines.columns_of_unit_batches().map_err(rr)?).map_err(rr)?;
        }
        let last = res.step.last().copied().unwrap_or(0);
        self.trials.push((res.name.clone(), start));
        self.offset_steps = offset + last + (TRIAL_GAP_S / dt).round() as u64;
        Ok(())
    }

    /// Send the layout (3-D arm, angle and speed, torque, activation, force,
    /// fibre length, trial log) and close the file.
    pub fn finish(self) -> Result<()> {
        use rerun::blueprint::{Blueprint, Horizontal, Spatial3DView, TextLogView, TimeSeriesView, Vertical};
        let layout = Horizontal::new([
            Vertical::new([Spatial3DView::new("arm").with_origin("world").into(), TextLogView::new("trials").with_origin("session").into()]).with_row_shares([4.0, 1.0]).into(),
            Vertical::new([
                TimeSeriesView::new("angle (deg) & speed (deg/s)").with_contents(["plots/angle_deg", "plots/velocity_dps"]).into(),
                TimeSeriesView::new("torque (N m)").with_origin("plots/torque_nm").into(),
                TimeSeriesView::new("activation").with_origin("plots/activation").into(),
                TimeSeriesView::new("MTC force (N)").with_origin("plots/force_n").into(),
                TimeSeriesView::new("fibre length (m)").with_origin("plots/fiber_length_m").into(),
            ])
            .into(),
        ]);
        Blueprint::new(layout).send(&self.rec, Default::default()).map_err(rr)?;
        self.rec.flush_blocking().map_err(rr)?;
        let bytes = self.storage.drain_as_bytes().map_err(rr)?;
        crate::safe_write::write_atomic(&self.path, &bytes)
    }

    /// Trials logged so far, with their start time on the timeline (s).
    pub fn trials(&self) -> &[(String, f64)] {
        &self.trials
    }
}

/// What a recording holds, read back with rerun's own decoder.
#[derive(Debug, Default)]
pub struct Contents {
    /// Rows per entity path (recording store only).
    pub rows: std::collections::BTreeMap<String, usize>,
    /// Scalar series: entity → (sim_time s, value).
    pub scalars: std::collections::BTreeMap<String, Vec<(f64, f64)>>,
    /// Whether a blueprint was stored.
    pub has_blueprint: bool,
}

/// Decode an `.rrd` file (rerun 0.36 `DecoderApp`) and collect entities and scalars.
pub fn read_back(path: &Path) -> Result<Contents> {
    use rerun::external::re_log_encoding::DecoderApp;
    use rerun::log::{Chunk, LogMsg};
    let f = std::fs::File::open(path).map_err(|e| Error::io(path, e))?;
    let decoder = DecoderApp::decode_eager(std::io::BufReader::new(f)).map_err(rr)?;
    let mut out = Contents::default();
    let scalar_id = rerun::Scalars::descriptor_scalars().component;
    for msg in decoder {
        let msg = msg.map_err(rr)?;
        let LogMsg::ArrowMsg(store, arrow) = msg else { continue };
        if store.kind() == rerun::StoreKind::Blueprint {
            out.has_blueprint = true;
            continue;
        }
        let chunk = Chunk::from_arrow_msg(&arrow).map_err(rr)?;
        let entity = chunk.entity_path().to_string().trim_start_matches('/').to_string();
        *out.rows.entry(entity.clone()).or_default() += chunk.num_rows();
        let times: Vec<f64> = match chunk.timelines().get(&"sim_time".into()) {
            Some(tc) => tc.times_raw().iter().map(|ns| *ns as f64 * 1e-9).collect(),
            None => continue,
        };
        let values: Vec<f64> = chunk.iter_slices::<f64>(scalar_id).flat_map(|s| s.to_vec()).collect();
        if values.len() == times.len() && !values.is_empty() {
            out.scalars.entry(entity).or_default().extend(times.into_iter().zip(values));
        }
    }
    for v in out.scalars.values_mut() {
        v.sort_by(|a, b| a.0.total_cmp(&b.0));
    }
    Ok(out)
}
