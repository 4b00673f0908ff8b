//! The `brachium` command line: parses arguments, calls the library, prints.

use std::path::PathBuf;
use std::process::ExitCode;

use clap::{Parser, Subcommand};

use brachium::control::Constant;
use brachium::geometry::LengthConvention;
use brachium::model::{self, ContractionModel, Model};
use brachium::protocol::files::ProtocolFile;
use brachium::protocol::{DynamometerSettings, Mode};
use brachium::record;
use brachium::session;
use brachium::sim::{Coupling, SimOptions, TrialResult};
use brachium::{Error, Result};

/// `println!` that returns an error instead of panicking when stdout is
/// closed (a pipe into `head`) or full: `error: <stdout>: Broken pipe`.
macro_rules! out {
    ($($arg:tt)*) => {{
        use std::io::Write as _;
        writeln!(std::io::stdout().lock(), $($arg)*).map_err(|e| Error::io("<stdout>", e))?
    }};
}

fn progress(n: usize, quiet: bool) -> indicatif::ProgressBar {
    if quiet {
        return indicatif::ProgressBar::hidden();
    }
    let pb = indicatif::ProgressBar::new(n as u64);
    pb.set_style(indicatif::ProgressStyle::with_template("{spinner} [{elapsed_precise}] {bar:30} {pos}/{len} {msg}").unwrap_or_else(|_| indicatif::ProgressStyle::default_bar()));
    pb
}

fn print_csv(header: &[String], rows: impl Iterator<Item = Vec<String>>) -> Result<()> {
    let mut w = csv::Writer::from_writer(std::io::stdout());
    w.write_record(header).map_err(|e| Error::parse("<stdout>", e))?;
    for r in rows {
        w.write_record(&r).map_err(|e| Error::parse("<stdout>", e))?;
    }
    w.flush().map_err(|e| Error::io("<stdout>", e))
}

/// Where a command's trial results go, and what it must never overwrite.
struct Outputs<'a> {
    /// A CSV per trial in this directory.
    csv_dir: Option<&'a std::path::Path>,
    /// The first trial's CSV to this file.
    csv_file: Option<&'a std::path::Path>,
    /// A rerun recording.
    rrd: Option<&'a std::path::Path>,
    /// OpenSim Storage files (.sto, .mot) per trial in this directory.
    sto_dir: Option<&'a std::path::Path>,
    /// Files the command read.
    inputs: &'a [std::path::PathBuf],
    /// Overwrite files brachium did not write.
    force: bool,
    /// No progress bar.
    quiet: bool,
}

/// What the recording needs besides the results: the step (s) and the locked shoulder angle (rad).
struct RecordingPose {
    dt: f64,
    shoulder: f64,
}

/// Write results: CSVs and an optional recording; print the peak-torque table.
fn write_results(model: &Model, results: &[TrialResult], efforts: &[Option<f64>], pose: RecordingPose, o: &Outputs) -> Result<()> {
    let Outputs { csv_dir, csv_file, rrd, sto_dir, inputs, force, quiet } = *o;
    let RecordingPose { dt, shoulder } = pose;
    // Every output is checked before the first write: never an input, never a file brachium did not write.
    #[cfg(not(feature = "rerun"))]
    if rrd.is_some() {
        return Err(Error::invalid("<cli --rrd>", "rerun", "this build has no rerun support", "build with the default `rerun` feature, or leave out --rrd"));
    }
    let mut outputs: Vec<std::path::PathBuf> = Vec::new();
    if let Some(dir) = csv_dir {
        outputs.extend(results.iter().map(|r| dir.join(format!("{}.csv", r.name))));
    }
    if let Some(f) = csv_file {
        outputs.push(f.to_path_buf());
    }
    if let Some(r) = rrd {
        outputs.push(r.to_path_buf());
    }
    if let Some(dir) = sto_dir {
        outputs.extend(results.iter().flat_map(|r| record::opensim_storage::trial_paths(r, dir)));
    }
    for o in &outputs {
        brachium::safe_write::refuse_input(o, inputs)?;
        brachium::safe_write::check_overwrite_data(o, force)?;
        brachium::safe_write::check_stream_target(o)?;
    }
    if let Some(dir) = csv_dir {
        std::fs::create_dir_all(dir).map_err(|e| Error::io(dir, e))?;
        for r in results {
            record::csv::write(r, &dir.join(format!("{}.csv", r.name)), force)?;
        }
    }
    if let Some(f) = csv_file
        && let Some(r) = results.first()
    {
        record::csv::write(r, f, force)?;
    }
    if let Some(dir) = sto_dir {
        let mut pose = model.default_pose();
        if let Some(s) = model.shoulder_coordinate() {
            pose[s] = shoulder;
        }
        for r in results {
            record::opensim_storage::write_trial(model, r, &pose, dir, force)?;
        }
    }
    if let Some(path) = rrd {
        #[cfg(feature = "rerun")]
        {
            let pb = progress(results.len(), quiet);
            pb.set_message("recording");
            let mut rec = record::rerun::Recorder::create(path, force, 100.0)?;
            for r in results {
                rec.log_trial(model, r, dt, shoulder)?;
                pb.inc(1);
            }
            rec.finish()?;
            pb.finish_and_clear();
        }
        #[cfg(not(feature = "rerun"))]
        let _ = (path, dt, shoulder, quiet);
    }
    let _ = model;
    out!("{:<34} {:>7} {:>12} {:>9} {:>12} {:>9}", "trial", "effort", "peak flex", "at", "peak ext", "at");
    out!("{:<34} {:>7} {:>12} {:>9} {:>12} {:>9}", "", "", "(N m)", "(deg)", "(N m)", "(deg)");
    for (r, e) in results.iter().zip(efforts) {
        let p = session::peaks(r);
        let eff = e.map(|x| format!("{:.0} %", 100.0 * x)).unwrap_or_else(|| "—".into());
        out!("{:<34} {:>7} {:>12.2} {:>9.1} {:>12.2} {:>9.1}", r.name, eff, p.flexion.0, p.flexion.1, p.extension.0, p.extension.1);
    }
    Ok(())
}

#[derive(Parser)]
#[command(name = "brachium", version, about = "Muscle-driven elbow simulator: Hill-type MTCs on a rapier arm")]
struct Cli {
    #[command(subcommand)]
    command: Command,
}

/// Options shared by the isometric and isokinetic shortcuts.
#[derive(clap::Args, Clone)]
struct Common {
    /// Model directory.
    #[arg(long, default_value = "models/arm26")]
    model: PathBuf,
    /// Shoulder elevation, locked (degrees).
    #[arg(long, default_value_t = 0.0, value_parser = finite_f64, allow_hyphen_values = true)]
    shoulder_deg: f64,
    /// Contraction model for every MTC (e.g. thelen2003).
    #[arg(long)]
    muscle_model: Option<ContractionModel>,
    /// MTCs that exert no force, comma separated.
    #[arg(long, value_delimiter = ',')]
    exclude: Vec<String>,
    /// Levels GROUP=VALUE,… (GROUP: MTC name, flexors, extensors, all); others 0.
    #[arg(long, default_value = "flexors=1")]
    activation: String,
    /// Treat the levels as excitations through the activation dynamics.
    #[arg(long)]
    excitation: bool,
    /// Step (s).
    #[arg(long, default_value_t = 0.5e-3, value_parser = finite_f64, allow_hyphen_values = true)]
    dt: f64,
    /// Coupling of the muscles to rapier's step: trapezoidal (first order) or
    /// leapfrog (second order; a free movement under steady excitations within
    /// 0.1° of the converged motion at --dt 5e-3, 2.5e-3 when they change every 10 ms).
    #[arg(long, value_enum, default_value = "trapezoidal")]
    coupling: Coupling,
}

/// A number for a message: exponent form where plain digits would run on.
fn show(v: f64) -> String {
    if v != 0.0 && !(1e-4..1e6).contains(&v.abs()) { format!("{v:e}") } else { format!("{v}") }
}

/// Refuse a flag's value outside `[lo, hi]`, naming the flag.
fn check_flag(flag: &str, v: f64, lo: f64, hi: f64, fix: &str) -> Result<()> {
    if v >= lo && v <= hi { Ok(()) } else { Err(Error::invalid("<cli>", flag, format!("{} is out of range", show(v)), fix)) }
}

/// Refuse elbow angles outside the model's elbow range, naming the flag.
fn check_elbow_angles(m: &Model, angles_deg: &[f64], flag: &str) -> Result<()> {
    let range = m.coordinates[m.elbow_coordinate()].range;
    let (lo, hi) = (range[0].to_degrees(), range[1].to_degrees());
    match angles_deg.iter().find(|a| !(**a >= lo - 1e-7 && **a <= hi + 1e-7)) {
        Some(a) => Err(Error::invalid("<cli>", flag, format!("{}° is outside the elbow range {lo:.1}°–{hi:.1}°", show(*a)), "choose angles inside the model's elbow range (degrees, 0 = extended)")),
        None => Ok(()),
    }
}

impl Common {
    /// The shared flags' ranges, each refused by name.
    fn check(&self) -> Result<()> {
        check_flag("--dt", self.dt, 1e-5, 1e-2, "give the step in seconds, between 1e-5 and 0.01 (default 5e-4)")?;
        check_flag("--shoulder-deg", self.shoulder_deg, -90.0, 180.0, "give the shoulder elevation in degrees, between -90 and 180")
    }

    fn sim(&self) -> SimOptions {
        SimOptions { dt: self.dt, shoulder: Some(self.shoulder_deg.to_radians()), muscle_model: self.muscle_model, exclude: self.exclude.clone(), coupling: self.coupling, ..Default::default() }
    }
}

/// What `calibrate` and `discover` work on.
#[derive(clap::Args)]
struct SessionArgs {
    /// Session directory or trial sidecars.
    session: Vec<PathBuf>,
    /// Calibration file (brachium-calibration/1); default: seed 003's parameter set.
    #[arg(long)]
    config: Option<PathBuf>,
    /// Model directory to start from.
    #[arg(long, default_value = "models/arm26")]
    model: PathBuf,
    /// Output directory.
    #[arg(long)]
    out: PathBuf,
    /// No progress bar or messages.
    #[arg(long)]
    quiet: bool,
    /// Overwrite outputs that brachium did not write.
    #[arg(long)]
    force: bool,
}

impl SessionArgs {
    /// The model, the session's trials and the calibration configuration.
    fn load(&self) -> Result<(Model, Vec<brachium::protocol::trial::Trial>, brachium::fitting::calibration::CalibrationConfig)> {
        self.load_with_chain(None)
    }

    /// As [`SessionArgs::load`], the EMG processed with `chain` (a preset) instead of each file's own.
    fn load_with_chain(&self, chain: Option<brachium::emg::ChainPreset>) -> Result<(Model, Vec<brachium::protocol::trial::Trial>, brachium::fitting::calibration::CalibrationConfig)> {
        use brachium::fitting::calibration::CalibrationConfig;
        let m = Model::load(&self.model)?;
        let trials = brachium::protocol::trial::load_session(&self.session, &m, chain)?;
        let cfg = self.config.as_deref().map(|p| CalibrationConfig::load(p, &m)).transpose()?.unwrap_or_else(CalibrationConfig::default_config);
        Ok((m, trials, cfg))
    }
}

#[derive(Subcommand)]
enum Command {
    /// Run the built-in Biodex session (seed 003) on a model: writes an .rrd recording,
    /// a CSV per trial and prints the peak torques.
    Session(BuiltinSessionArgs),
    /// Simulate the trials of a protocol file.
    Simulate(SimulateArgs),
    /// Steady isometric torque at a set of angles (CSV to stdout).
    Isometric(IsometricArgs),
    /// An isokinetic trial (CSV to stdout, one row per output step).
    Isokinetic(IsokineticArgs),
    /// Import an OpenSim 4 model into brachium model files (URDF + model.toml + OBJ meshes).
    ImportOsim(ImportOsimArgs),
    /// Isolated-muscle ergometer: run an ergometer protocol on a muscle file (CSV out).
    Ergometer(ErgometerArgs),
    /// Calibrate a model to a session of measured trials (a directory of
    /// brachium-trial/1 sidecars, or sidecar files): writes the calibrated
    /// model, calibration.json, report.md and plots/.
    Calibrate(CalibrateArgs),
    /// Discrepancy workflow on a session: calibrate without any candidate
    /// effect, screen every candidate, recalibrate the most promising, decide
    /// by blocked cross-validation over trials, and write the report and the
    /// model with the missing effect.
    Discover(DiscoverArgs),
    /// Write a synthetic measured session (trial sidecars, data and raw EMG CSVs)
    /// from a known "true" subject, for trying and checking calibration.
    SynthSession(SynthSessionArgs),
    /// Print MTC lengths and elbow lever arms as CSV.
    Geometry(GeometryArgs),
    /// Run the jobs of a batch manifest (brachium-batch/1: simulate,
    /// calibrate, discover, synth-session), or one shard of them (--shard I/N
    /// for job arrays); every job runs and is reported, the exit status is
    /// non-zero if any failed.
    Batch(BatchArgs),
    /// Reproduce every published number brachium claims (seed papers, OpenSim
    /// 4.6 parity) and print the table: quantity, source, published value,
    /// brachium's value, tolerance, pass/fail. Exits non-zero on a failure.
    Verify(VerifyArgs),
}

/// Run the built-in Biodex session (seed 003) on a model: writes an .rrd recording,
/// a CSV per trial and prints the peak torques.
#[derive(clap::Args)]
struct BuiltinSessionArgs {
    /// Model directory.
    #[arg(long, default_value = "models/arm26")]
    model: PathBuf,
    /// Output directory for the CSVs.
    #[arg(long, default_value = "session")]
    out: PathBuf,
    /// rerun recording to write.
    #[arg(long, default_value = "session.rrd")]
    rrd: PathBuf,
    /// Also write OpenSim Storage files per trial here (states and controls
    /// .sto with OpenSim state paths, kinematics .mot in degrees, forces .sto).
    #[arg(long)]
    sto: Option<PathBuf>,
    /// Seed of the synthetic EMG.
    #[arg(long, default_value_t = 1)]
    seed: u64,
    /// Contraction model for every MTC.
    #[arg(long)]
    muscle_model: Option<ContractionModel>,
    /// No progress bar.
    #[arg(long)]
    quiet: bool,
    /// Overwrite outputs that brachium did not write.
    #[arg(long)]
    force: bool,
}

/// Simulate the trials of a protocol file.
#[derive(clap::Args)]
struct SimulateArgs {
    /// Protocol file (brachium-protocol/1).
    protocol: PathBuf,
    /// A measured trial (brachium-trial/1) to simulate instead of the protocol's trials.
    #[arg(long)]
    trial: Option<PathBuf>,
    /// Model directory (default: the protocol's).
    #[arg(long)]
    model: Option<PathBuf>,
    /// rerun recording to write.
    #[arg(long)]
    rrd: Option<PathBuf>,
    /// CSV to write (one trial) or directory (several).
    #[arg(long)]
    csv: Option<PathBuf>,
    /// Directory for OpenSim Storage files per trial (states and controls
    /// .sto with OpenSim state paths, kinematics .mot in degrees, forces .sto).
    #[arg(long)]
    sto: Option<PathBuf>,
    /// No progress bar.
    #[arg(long)]
    quiet: bool,
    /// Overwrite outputs that brachium did not write.
    #[arg(long)]
    force: bool,
}

/// Steady isometric torque at a set of angles (CSV to stdout).
#[derive(clap::Args)]
struct IsometricArgs {
    #[command(flatten)]
    common: Common,
    /// Angles FROM:TO:STEP or a single value (degrees).
    #[arg(long, default_value = "10:130:10", allow_hyphen_values = true)]
    angles_deg: String,
    /// Hold per angle (s).
    #[arg(long, default_value_t = 0.5, value_parser = finite_f64, allow_hyphen_values = true)]
    hold_s: f64,
}

/// An isokinetic trial (CSV to stdout, one row per output step).
#[derive(clap::Args)]
struct IsokineticArgs {
    #[command(flatten)]
    common: Common,
    /// Set speed (degrees/s).
    #[arg(long, default_value_t = 120.0, value_parser = finite_f64, allow_hyphen_values = true)]
    velocity_dps: f64,
    /// Start angle (degrees).
    #[arg(long, default_value_t = 10.0, value_parser = finite_f64, allow_hyphen_values = true)]
    from_deg: f64,
    /// End angle (degrees).
    #[arg(long, default_value_t = 130.0, value_parser = finite_f64, allow_hyphen_values = true)]
    to_deg: f64,
    /// Isometric hold at the start (s).
    #[arg(long, default_value_t = 0.3, value_parser = finite_f64, allow_hyphen_values = true)]
    preactivate_s: f64,
    /// Machine acceleration/deceleration time (s).
    #[arg(long, default_value_t = 0.0, value_parser = finite_f64, allow_hyphen_values = true)]
    ramp_s: f64,
    /// Drive the lever along the speed profile even when the subject is slower.
    #[arg(long)]
    driven: bool,
    /// Rows per second written.
    #[arg(long, default_value_t = 200.0, value_parser = finite_f64, allow_hyphen_values = true)]
    output_hz: f64,
}

/// Import an OpenSim 4 model into brachium model files (URDF + model.toml + OBJ meshes).
#[derive(clap::Args)]
struct ImportOsimArgs {
    /// The .osim file.
    file: PathBuf,
    /// Output model directory.
    #[arg(long)]
    out: PathBuf,
    /// Where to write converted meshes (default: OUT/meshes).
    #[arg(long)]
    mesh_dir: Option<PathBuf>,
    /// Extra directories to search for mesh files (besides the model's folder and its Geometry/).
    #[arg(long)]
    geometry_dir: Vec<PathBuf>,
    /// Addition files (MTCs, wrap objects, frames from other models) to merge in.
    #[arg(long)]
    add: Vec<PathBuf>,
    /// Overwrite files not written by brachium.
    #[arg(long)]
    force: bool,
}

/// Isolated-muscle ergometer: run an ergometer protocol on a muscle file (CSV out).
#[derive(clap::Args)]
struct ErgometerArgs {
    /// Muscle file (brachium-muscle/1), e.g. models/muscles/haeufle2014_mus01.toml.
    #[arg(long)]
    muscle: PathBuf,
    /// Ergometer protocol (brachium-ergometer/1), e.g. models/ergometer/mus01_isometric.toml.
    #[arg(long)]
    protocol: PathBuf,
    /// Contraction model instead of the muscle file's.
    #[arg(long)]
    muscle_model: Option<ContractionModel>,
    /// CSV to write (default: stdout).
    #[arg(long)]
    out: Option<PathBuf>,
    /// Overwrite an output that brachium did not write.
    #[arg(long)]
    force: bool,
}

/// Calibrate a model to a session of measured trials (a directory of
/// brachium-trial/1 sidecars, or sidecar files): writes the calibrated
/// model, calibration.json, report.md and plots/.
#[derive(clap::Args)]
struct CalibrateArgs {
    #[command(flatten)]
    args: SessionArgs,
    /// Also write the calibrated muscle parameters (F_max, l_opt, l_s; V_max
    /// and Thelen curve constants when calibrated) back into a copy of this
    /// OpenSim model: OUT/<stem>_calibrated.osim.
    #[arg(long)]
    osim: Option<PathBuf>,
}

/// Discrepancy workflow on a session: calibrate without any candidate
/// effect, screen every candidate, recalibrate the most promising, decide
/// by blocked cross-validation over trials, and write the report and the
/// model with the missing effect.
#[derive(clap::Args)]
struct DiscoverArgs {
    #[command(flatten)]
    args: SessionArgs,
    /// EMG chain the raw EMG is processed with again for discovery
    /// (seed003, ceinms, hof1981, sanger2007), or `trial` for each trial
    /// file's own chain. Default: Sanger's Bayesian amplitude estimate.
    #[arg(long, default_value = "sanger2007")]
    envelope: String,
    /// Fit without the torque error model: errors unweighted within a
    /// trial, trials weighted by 1/(variance × steps) (CEINMS's
    /// objective). Default: every step weighted by 1/σ, σ² = a + b τ²
    /// (a from the torque's successive differences, b from the
    /// baseline's residuals), every trial alike.
    #[arg(long)]
    unweighted: bool,
    /// Keep the model's muscle model: do not refit the baseline in the
    /// other of Thelen 2003 / De Groote 2016 and switch when the data's
    /// muscles follow it better (discovery's step 1b).
    #[arg(long)]
    keep_muscle_model: bool,
}

/// Write a synthetic measured session (trial sidecars, data and raw EMG CSVs)
/// from a known "true" subject, for trying and checking calibration.
#[derive(clap::Args)]
struct SynthSessionArgs {
    /// Output directory.
    #[arg(long)]
    out: PathBuf,
    /// Model directory.
    #[arg(long, default_value = "models/arm26")]
    model: PathBuf,
    /// Seed of EMG and noise.
    #[arg(long, default_value_t = 7)]
    seed: u64,
    /// Torque noise SD (N m).
    #[arg(long, default_value_t = 0.3)]
    noise_nm: f64,
    /// Effect the subject has and the model lacks, NAME[=VALUE]: none,
    /// strength, tendon_slack, optimal_fiber (controls), delay,
    /// activation_nonlinearity, activation_dynamics,
    /// length_dependent_activation, history, fatigue, session_fatigue,
    /// session_potentiation, angle_offset, torque_offset,
    /// gravity_correction_error.
    #[arg(long, default_value = "none")]
    effect: String,
    /// The true muscles' contraction model (default: the model file's), e.g.
    /// degroote2016 or lloyd2003: a session from "another simulator", which
    /// the fitted model can only approximate.
    #[arg(long)]
    truth_muscle_model: Option<ContractionModel>,
    /// Overwrite outputs that brachium did not write.
    #[arg(long)]
    force: bool,
}

/// Print MTC lengths and elbow lever arms as CSV.
#[derive(clap::Args)]
struct GeometryArgs {
    /// Model directory.
    #[arg(long, default_value = "models/arm26")]
    model: PathBuf,
    /// Shoulder elevation (degrees).
    #[arg(long, default_value_t = 0.0, value_parser = finite_f64, allow_hyphen_values = true)]
    shoulder_deg: f64,
    /// Elbow angles FROM:TO:STEP or a single value (degrees).
    #[arg(long, default_value = "0:130:1", allow_hyphen_values = true)]
    elbow_deg: String,
    /// Reproduce OpenSim 4.6's path lengths for paths with several wraps
    /// (it measures them with wrap points cached from the first wrap iteration).
    #[arg(long)]
    opensim46_lengths: bool,
}

/// Run the jobs of a batch manifest.
#[derive(clap::Args)]
struct BatchArgs {
    /// The manifest (brachium-batch/1).
    manifest: PathBuf,
    /// Run only the jobs k with k mod N = I (I/N, 0 ≤ I < N), e.g. --shard $SLURM_ARRAY_TASK_ID/8.
    #[arg(long)]
    shard: Option<String>,
    /// No progress bars or messages from the jobs.
    #[arg(long)]
    quiet: bool,
    /// Overwrite outputs that brachium did not write.
    #[arg(long)]
    force: bool,
}

/// Reproduce every published number brachium claims.
#[derive(clap::Args)]
struct VerifyArgs {
    /// The shipped arm26 model directory (the OpenSim parity and seed 003 checks run on it).
    #[arg(long, default_value = "models/arm26")]
    model: PathBuf,
    /// Only these groups (repeatable); all by default.
    #[arg(long = "only", value_enum)]
    only: Vec<brachium::verify::Reference>,
    /// Print JSON (an array of checks) instead of the table.
    #[arg(long)]
    json: bool,
}

/// Angles from `FROM:TO:STEP` (inclusive) or a single number (degrees), at most `max_count` of them.
fn parse_range_deg(s: &str, what: &str, max_count: usize) -> Result<Vec<f64>> {
    let bad = || Error::invalid("<cli>", what, format!("`{s}` is not FROM:TO:STEP or a number"), "e.g. 0:130:10 or 90");
    let parts: Vec<f64> = s.split(':').map(|p| p.trim().parse::<f64>()).collect::<std::result::Result<_, _>>().map_err(|_| bad())?;
    match parts.as_slice() {
        [v] if v.is_finite() => Ok(vec![*v]),
        [a, b, st] if a.is_finite() && b.is_finite() && *st > 0.0 => {
            let n = ((b - a) / st + 1e-9).floor();
            if !(n >= 0.0) {
                return Err(Error::invalid("<cli>", what, format!("`{s}` holds no angle: FROM is above TO"), "give FROM:TO:STEP with FROM ≤ TO and STEP > 0"));
            }
            if n + 1.0 > max_count as f64 {
                return Err(Error::invalid("<cli>", what, format!("`{s}` is {} angles", show(n + 1.0)), format!("give at most {max_count} angles: a larger STEP")));
            }
            Ok((0..=n as usize).map(|k| a + k as f64 * st).collect())
        }
        _ => Err(bad()),
    }
}

/// A finite number (clap value parser: `nan` and `inf` are refused with the flag named).
fn finite_f64(s: &str) -> std::result::Result<f64, String> {
    let v: f64 = s.trim().parse().map_err(|_| format!("`{s}` is not a number"))?;
    if v.is_finite() { Ok(v) } else { Err(format!("`{s}` is not finite: give a number")) }
}

fn run(cli: Cli) -> Result<()> {
    match cli.command {
        Command::Session(a) => session(a),
        Command::Simulate(a) => simulate(a),
        Command::Isometric(a) => isometric(a),
        Command::Isokinetic(a) => isokinetic(a),
        Command::ImportOsim(a) => import_osim(a),
        Command::Ergometer(a) => ergometer(a),
        Command::Calibrate(a) => calibrate(a),
        Command::Discover(a) => discover(a),
        Command::SynthSession(a) => synth_session(a),
        Command::Geometry(a) => geometry(a),
        Command::Batch(a) => batch(a),
        Command::Verify(a) => verify(a),
    }
}

/// `brachium verify`: the table (or JSON) of every check; an error when any fails.
fn verify(VerifyArgs { model, only, json }: VerifyArgs) -> Result<()> {
    use brachium::verify::{self, Reference, VerifyInputs};
    let groups: Vec<Reference> = if only.is_empty() { Reference::ALL.to_vec() } else { only };
    let checks = verify::run(&groups, &VerifyInputs { arm26: &model });
    if json {
        let text = serde_json::to_string_pretty(&checks).map_err(|e| Error::parse("<verify json>", e))?;
        out!("{text}");
    } else {
        {
            use std::io::Write as _;
            std::io::stdout().lock().write_all(verify::table(&checks).as_bytes()).map_err(|e| Error::io("<stdout>", e))?;
        }
    }
    let failed = checks.iter().filter(|c| !c.pass).count();
    if failed > 0 {
        return Err(Error::Numerical { context: "verify".into(), message: format!("{failed} of {} checks failed (marked FAIL above)", checks.len()) });
    }
    Ok(())
}

/// `brachium session`.
fn session(BuiltinSessionArgs { model, out, rrd, sto, seed, muscle_model, quiet, force }: BuiltinSessionArgs) -> Result<()> {
    let m = Model::load(&model)?;
    let mut p = session::builtin_session(&m, seed);
    p.sim.muscle_model = muscle_model;
    let pb = progress(p.trials.len(), quiet);
    let mut cache = brachium::geometry::table_cache::TableCache::default();
    let results = session::run_trials(&m, &p, std::path::Path::new("."), &mut cache, &|name: &str| {
        pb.set_message(name.to_string());
        pb.inc(1);
    })?;
    pb.finish_and_clear();
    let efforts: Vec<Option<f64>> = p.trials.iter().map(|t| t.effort).collect();
    let inputs = [model.join("model.toml")];
    let outputs = Outputs { csv_dir: Some(&out), csv_file: None, rrd: Some(&rrd), sto_dir: sto.as_deref(), inputs: &inputs, force, quiet };
    write_results(&m, &results, &efforts, RecordingPose { dt: p.sim.dt_s, shoulder: p.dynamometer.shoulder_deg.to_radians() }, &outputs)?;
    eprintln!("wrote {} and {} CSV files in {}", rrd.display(), results.len(), out.display());
    Ok(())
}

/// `brachium simulate`.
fn simulate(SimulateArgs { protocol, trial, model, rrd, csv, sto, quiet, force }: SimulateArgs) -> Result<()> {
    let p = ProtocolFile::load(&protocol)?;
    let dir = protocol.parent().unwrap_or(std::path::Path::new(".")).to_path_buf();
    let model_dir = model
        .or_else(|| p.model.as_ref().map(|m| dir.join(m)))
        .ok_or_else(|| Error::invalid(protocol.display().to_string(), "model", "no model given", "set model = \"DIR\" in the protocol or pass --model"))?;
    let m = Model::load(&model_dir)?;
    let mut cache = brachium::geometry::table_cache::TableCache::default();
    // What the command reads, which it must never write.
    let mut inputs = vec![protocol.clone(), model_dir.join("model.toml")];
    let (results, efforts): (Vec<TrialResult>, Vec<Option<f64>>) = match &trial {
        Some(tf) => {
            let t = brachium::protocol::trial::Trial::load(tf, &m)?;
            let base = tf.parent().unwrap_or(std::path::Path::new("."));
            inputs.push(tf.clone());
            inputs.push(base.join(&t.file.data));
            inputs.extend(t.file.emg.file.as_ref().map(|e| base.join(e)));
            let shoulder = t.file.dynamometer.shoulder_deg.to_radians();
            let mut opts = session::sim_options(&p.sim, shoulder);
            opts.table = Some(cache.get(&m, shoulder)?);
            (vec![session::run_measured_trial(&m, &t, &opts, None)?], vec![t.file.effort])
        }
        None => {
            let pb = progress(p.trials.len(), quiet);
            let v = session::run_trials(&m, &p, &dir, &mut cache, &|name: &str| {
                pb.set_message(name.to_string());
                pb.inc(1);
            })?;
            pb.finish_and_clear();
            (v, p.trials.iter().map(|t| t.effort).collect())
        }
    };
    let (csv_dir, csv_file) = match &csv {
        Some(c) if results.len() > 1 || c.is_dir() => (Some(c.as_path()), None),
        Some(c) => (None, Some(c.as_path())),
        None => (None, None),
    };
    let outputs = Outputs { csv_dir, csv_file, rrd: rrd.as_deref(), sto_dir: sto.as_deref(), inputs: &inputs, force, quiet };
    write_results(&m, &results, &efforts, RecordingPose { dt: p.sim.dt_s, shoulder: p.dynamometer.shoulder_deg.to_radians() }, &outputs)
}

/// `brachium isometric`.
fn isometric(IsometricArgs { common, angles_deg, hold_s }: IsometricArgs) -> Result<()> {
    common.check()?;
    check_flag("--hold-s", hold_s, 1e-3, 600.0, "hold each angle for 0.001–600 s; torque settles within a second")?;
    let m = Model::load(&common.model)?;
    let angles = parse_range_deg(&angles_deg, "--angles-deg", 1000)?;
    check_elbow_angles(&m, &angles, "--angles-deg")?;
    if angles.len() as f64 * hold_s > 600.0 {
        return Err(Error::invalid(
            "<cli>",
            "--hold-s",
            format!("{} angles × {} s = {} s of simulation", angles.len(), show(hold_s), show(angles.len() as f64 * hold_s)),
            "keep angles × hold within 600 s: fewer angles or a shorter hold",
        ));
    }
    let values = session::levels(&m, &common.activation, 0.0)?;
    let rad: Vec<f64> = angles.iter().map(|a| a.to_radians()).collect();
    let rows = session::isometric(&m, &rad, &values, !common.excitation, hold_s, &common.sim(), DynamometerSettings { shoulder_deg: common.shoulder_deg, ..Default::default() })?;
    let mut header = vec!["elbow_deg".to_string(), "mtc_torque_nm".to_string()];
    header.extend(m.mtcs.iter().map(|x| format!("{}_force_n", x.name)));
    print_csv(
        &header,
        rows.iter().map(|r| {
            let mut v = vec![format!("{:.4}", r.elbow.to_degrees()), format!("{:.6}", r.mtc_torque)];
            v.extend(r.forces.iter().map(|f| format!("{f:.6}")));
            v
        }),
    )
}

/// `brachium isokinetic`.
fn isokinetic(IsokineticArgs { common, velocity_dps, from_deg, to_deg, preactivate_s, ramp_s, driven, output_hz }: IsokineticArgs) -> Result<()> {
    common.check()?;
    check_flag("--velocity-dps", velocity_dps, 1e-3, 500.0, "give the set speed in degrees per second, above 0 and up to 500")?;
    check_flag("--preactivate-s", preactivate_s, 0.0, 60.0, "give the isometric hold before the movement in seconds, 0–60")?;
    check_flag("--ramp-s", ramp_s, 0.0, 60.0, "give the machine's acceleration time in seconds, 0–60")?;
    check_flag("--output-hz", output_hz, 1e-3, 1e5, "give the rows written per second, above 0 (every step is written at 1/dt or more)")?;
    let m = Model::load(&common.model)?;
    check_elbow_angles(&m, &[from_deg], "--from-deg")?;
    check_elbow_angles(&m, &[to_deg], "--to-deg")?;
    if from_deg == to_deg {
        return Err(Error::invalid("<cli>", "--to-deg", format!("{to_deg}° is the start angle too"), "give an end angle different from --from-deg"));
    }
    let mode = Mode::Isokinetic { from_deg, to_deg, velocity_dps, ramp_s, preactivate_s, free_when_slower: !driven };
    brachium::protocol::files::check_mode(&mode, "<cli>", "isokinetic")?;
    let mut opts = common.sim();
    opts.record_every = ((1.0 / output_hz) / opts.dt).round().max(1.0) as usize;
    let mut ctl = Constant { values: session::levels(&m, &common.activation, 0.0)?, as_activation: !common.excitation };
    let dur = preactivate_s + (to_deg - from_deg).abs() / velocity_dps + ramp_s + 0.3;
    let res = session::trial(&m, "isokinetic", mode, DynamometerSettings { shoulder_deg: common.shoulder_deg, ..Default::default() }, dur, &opts, &mut ctl)?;
    record::csv::write_to(&res, std::io::stdout().lock(), "<stdout>")
}

/// `brachium import-osim`.
fn import_osim(ImportOsimArgs { file, out, mesh_dir, geometry_dir, add, force }: ImportOsimArgs) -> Result<()> {
    let mut dirs = vec![];
    if let Some(p) = file.parent() {
        dirs.push(p.to_path_buf());
        dirs.push(p.join("Geometry"));
    }
    dirs.extend(geometry_dir);
    let mut imported = model::osim::import(&file, &dirs)?;
    let mut notes = Vec::new();
    for a in &add {
        notes.extend(model::addition::apply(&mut imported.model, a)?);
    }
    // The model is built and checked in memory (without its meshes) before
    // anything is written: a refused import leaves no partial model behind,
    // and its errors name the .osim.
    Model::from_parts(imported.model.clone(), imported.robot.clone(), &out, &file.display().to_string())?;
    if let Some((link, _, _, scale)) = imported.meshes.iter().find(|(_, _, _, s)| !s.iter().all(|v| (1e-6..=1e3).contains(&v.abs()))) {
        return Err(Error::invalid(
            file.display().to_string(),
            format!("body `{link}` scale_factors"),
            format!("{scale:?}"),
            "give non-zero mesh scale factors of ordinary size (1 = as drawn, −1 mirrors)",
        ));
    }
    let mesh_dir = mesh_dir.unwrap_or_else(|| out.join("meshes"));
    let written = model::write::write_imported(&imported, &file, &out, &mesh_dir, &notes, force)?;
    // Check the result loads.
    let m = Model::load(&out)?;
    for w in &imported.warnings {
        eprintln!("note: {w}");
    }
    for n in &notes {
        eprintln!("added: {n}");
    }
    for w in &written {
        eprintln!("wrote {}", w.display());
    }
    eprintln!("model `{}`: {} links, {} coordinates, {} MTCs", m.name, m.links.len(), m.coordinates.len(), m.mtcs.len());
    Ok(())
}

/// `brachium ergometer`.
fn ergometer(ErgometerArgs { muscle, protocol, muscle_model, out, force }: ErgometerArgs) -> Result<()> {
    let m = model::muscle_file::MuscleFile::load(&muscle)?;
    let p = brachium::protocol::ergometer::ErgometerProtocol::load(&protocol)?;
    let name = muscle_model.unwrap_or(m.contraction);
    let label = if muscle_model.is_some() { "<cli --muscle-model>".to_string() } else { muscle.display().to_string() };
    if let Some(path) = &out {
        // Decided before the run: a refused output costs nothing and writes nothing.
        brachium::safe_write::refuse_input(path, &[muscle.clone(), protocol.clone()])?;
        brachium::safe_write::check_overwrite_data(path, force)?;
        brachium::safe_write::check_stream_target(path)?;
    }
    let unit = brachium::muscle::build_isolated(&m, Some(name), p.dt_s, &label)?;
    let res = brachium::sim::ergometer::run_unit(unit.view(), &p)?;
    match out {
        Some(path) => {
            let mut bytes = Vec::new();
            record::csv::write_ergometer(&res, &mut bytes, &path.display().to_string())?;
            brachium::safe_write::write_atomic(&path, &bytes)?;
            let peak = res.force().iter().cloned().fold(f64::MIN, f64::max);
            eprintln!("{} on {} ({}): {} rows, peak force {peak:.3} N → {}", p.name, m.name, name, res.time.len(), path.display());
        }
        None => record::csv::write_ergometer(&res, std::io::stdout().lock(), "<stdout>")?,
    }
    Ok(())
}

/// `brachium calibrate`.
fn calibrate(CalibrateArgs { args, osim }: CalibrateArgs) -> Result<()> {
    use brachium::fitting::calibration;
    let (m, trials, cfg) = args.load()?;
    if let Some(o) = &osim {
        // Refused before the calibration runs and before anything is written:
        // an .osim the values cannot go back into (a dry run with the model's own).
        let text = brachium::error::read_to_string(o)?;
        let own: Vec<(String, _)> = m.mtcs.iter().map(|x| (x.name.clone(), brachium::model::osim::write_back::hill_properties(&x.hill))).collect();
        brachium::model::osim::write_back::write_back(&text, &o.display().to_string(), &own, "")?;
        let cfg_file = args.config.as_ref().map(|p| p.display().to_string()).unwrap_or_else(|| "the default calibration".into());
        calibration::report::check_osim_parameters(&m, &cfg, &cfg_file)?;
        calibration::report::check_osim_output(o, &args.out, args.force)?;
    }
    let SessionArgs { out, quiet, force, .. } = args;
    let budget = cfg.annealing.max_evals;
    let pb = progress(budget, quiet);
    pb.set_message("annealing");
    let replays = calibration::prepare(&m, &trials, cfg.replay_dt_s)?;
    let r = calibration::calibrate_replays(&m, &replays, &cfg, &|n, best| {
        pb.set_position(n.min(budget) as u64);
        pb.set_message(format!("best {best:.5}"));
    })?;
    pb.finish_and_clear();
    let sims = calibration::replay_estimates(&m, replays, &cfg, &r)?;
    calibration::report::write_all(&m, &r, &sims, &out, force)?;
    if let Some(o) = &osim {
        let (path, missing) = calibration::report::write_osim(&m, &r, o, &out, force)?;
        eprintln!("wrote {}{}", path.display(), if missing.is_empty() { String::new() } else { format!(" (not in the .osim, left out: {})", missing.join(", ")) });
    }
    out!("parameter,value,std_error,start,lo,hi");
    for e in &r.estimates {
        out!("{},{:.6},{},{:.6},{},{}", e.label, e.value, e.std_error.map(|s| format!("{s:.6}")).unwrap_or_default(), e.start, e.bounds[0], e.bounds[1]);
    }
    eprintln!("objective {:.5} → {:.5}; not identifiable: {:?}; wrote {}/model.toml, calibration.json, report.md, plots/", r.objective.0, r.objective.1, r.not_identifiable, out.display());
    Ok(())
}

/// `brachium discover`.
fn discover(DiscoverArgs { args, envelope, unweighted, keep_muscle_model }: DiscoverArgs) -> Result<()> {
    use brachium::fitting::discovery;
    let envelope = match envelope.as_str() {
        "trial" => None,
        name => Some(name.parse::<brachium::emg::ChainPreset>().map_err(|e| Error::invalid("<cli>", "--envelope", e, "use trial or a chain preset"))?),
    };
    // Loaded once, with the chain discovery uses: discover then has nothing to re-process.
    let (m, trials, cfg) = args.load_with_chain(envelope)?;
    let SessionArgs { out, quiet, force, .. } = args;
    let options = discovery::DiscoveryOptions { envelope, error_model: !unweighted, compare_muscle_models: !keep_muscle_model, ..Default::default() };
    let d = discovery::discover(&m, &trials, &cfg, &options, &|s| {
        if !quiet {
            eprintln!("discover: {s}");
        }
    })?;
    discovery::report::write_outputs(&m, &d, &out, force)?;
    match &d.answer {
        discovery::Answer::NoMissingEffect => out!("no missing effect; wrote {0}/discovery.md and the recalibrated model {0}/model.toml", out.display()),
        a => out!("missing: {}; wrote {1}/discovery.md and {1}/model.toml (with it switched on)", a.label(), out.display()),
    }
    if let Some(f) = d.muscle_model {
        eprintln!("discover: the data's muscles follow {f} better than the model's; the model was switched to it (not an effect, see discovery.md)");
    }
    for e in &d.structure {
        eprintln!("discover: the fitted muscles' curves were recalibrated ({e}); not an effect, see discovery.md");
    }
    eprintln!("discovery took {:.1} s", d.timings.total_s);
    Ok(())
}

/// `brachium synth-session`.
fn synth_session(SynthSessionArgs { out, model, seed, noise_nm, effect, truth_muscle_model, force }: SynthSessionArgs) -> Result<()> {
    use brachium::fitting::synthetic::{benchmark_subject, discovery_session, parse_hidden_effect, write_session};
    if !(noise_nm.is_finite() && (0.0..=50.0).contains(&noise_nm)) {
        return Err(Error::invalid("<cli>", "--noise-nm", format!("{noise_nm}"), "give the torque noise SD in N m, within 0–50"));
    }
    let m = Model::load(&model)?;
    let (hidden, value) = parse_hidden_effect(&effect)?;
    let subject = brachium::fitting::synthetic::SyntheticSubject { torque_noise_nm: noise_nm, truth_contraction: truth_muscle_model, ..benchmark_subject(&hidden, value, seed)? };
    let paths = write_session(&m, &subject, &discovery_session(&m, seed), &out, force)?;
    eprintln!("wrote {} trials to {} (hidden: {} = {value}; {}; torque noise {noise_nm} N m; EMG at {} Hz)", paths.len(), out.display(), hidden.name, hidden.value_meaning, subject.emg_rate_hz);
    Ok(())
}

/// `brachium batch`: the shard's jobs in manifest order, each through its command's own function.
fn batch(BatchArgs { manifest, shard, quiet, force }: BatchArgs) -> Result<()> {
    use brachium::session::batch::{self, JobKind, Shard};
    let m = batch::load(&manifest)?;
    let shard = shard.as_deref().map(Shard::parse).transpose()?.unwrap_or(Shard::ALL);
    let dir = manifest.parent().unwrap_or(std::path::Path::new("."));
    let at = |p: &PathBuf| dir.join(p);
    let default_model = || PathBuf::from("models/arm26");
    let mut failed = Vec::new();
    let selected: Vec<(usize, &batch::Job)> = m.jobs.iter().enumerate().filter(|(k, _)| shard.has(*k)).collect();
    for (n, (k, job)) in selected.iter().enumerate() {
        eprintln!("batch [{}/{}] job {k} `{}` ({})", n + 1, selected.len(), job.name, manifest.display());
        let started = std::time::Instant::now();
        let session_args = |session: &PathBuf, out: &PathBuf, model: &Option<PathBuf>, config: &Option<PathBuf>| SessionArgs {
            session: vec![at(session)],
            config: config.as_ref().map(at),
            model: model.as_ref().map(at).unwrap_or_else(default_model),
            out: at(out),
            quiet,
            force,
        };
        let result = match &job.kind {
            JobKind::Simulate { protocol, model, csv, sto, rrd } => simulate(SimulateArgs {
                protocol: at(protocol),
                trial: None,
                model: model.as_ref().map(at),
                rrd: rrd.as_ref().map(at),
                csv: csv.as_ref().map(at),
                sto: sto.as_ref().map(at),
                quiet,
                force,
            }),
            JobKind::Calibrate { session, out, model, config, osim } => calibrate(CalibrateArgs { args: session_args(session, out, model, config), osim: osim.as_ref().map(at) }),
            JobKind::Discover { session, out, model, config, envelope } => discover(DiscoverArgs {
                args: session_args(session, out, model, config),
                envelope: envelope.clone().unwrap_or_else(|| "sanger2007".into()),
                unweighted: false,
                keep_muscle_model: false,
            }),
            JobKind::SynthSession { out, effect, seed, noise_nm, model } => synth_session(SynthSessionArgs {
                out: at(out),
                model: model.as_ref().map(at).unwrap_or_else(default_model),
                seed: seed.unwrap_or(7),
                noise_nm: noise_nm.unwrap_or(0.3),
                effect: effect.clone().unwrap_or_else(|| "none".into()),
                truth_muscle_model: None,
                force,
            }),
        };
        match result {
            Ok(()) => eprintln!("batch job `{}`: done in {:.1} s", job.name, started.elapsed().as_secs_f64()),
            Err(e) => {
                eprintln!("batch job `{}`: failed: {e}", job.name);
                failed.push(format!("`{}` ({e})", job.name));
            }
        }
    }
    if !failed.is_empty() {
        return Err(Error::Numerical { context: "batch".into(), message: format!("{} of {} jobs failed: {}", failed.len(), selected.len(), failed.join("; ")) });
    }
    eprintln!("batch: {} jobs of shard {}/{} done", selected.len(), shard.index, shard.count);
    Ok(())
}

/// `brachium geometry`.
fn geometry(GeometryArgs { model, shoulder_deg, elbow_deg, opensim46_lengths }: GeometryArgs) -> Result<()> {
    let m = Model::load(&model)?;
    let elbow = m.elbow_coordinate();
    let angles = parse_range_deg(&elbow_deg, "--elbow-deg", 100_000)?;
    let mut q = m.default_pose();
    if let Some(s) = m.shoulder_coordinate() {
        let r = m.coordinates[s].range;
        check_flag(
            "--shoulder-deg",
            shoulder_deg,
            r[0].to_degrees() - 1e-7,
            r[1].to_degrees() + 1e-7,
            &format!("give a shoulder elevation within the model's range, {:.1}° to {:.1}°", r[0].to_degrees(), r[1].to_degrees()),
        )?;
        q[s] = shoulder_deg.to_radians();
    } else if shoulder_deg != 0.0 {
        return Err(Error::invalid("<cli>", "--shoulder-deg", "the model has no shoulder coordinate", "omit --shoulder-deg"));
    }
    check_elbow_angles(&m, &angles, "--elbow-deg")?;
    let rad: Vec<f64> = angles.iter().map(|a| a.to_radians()).collect();
    let convention = if opensim46_lengths { LengthConvention::OpenSim46 } else { LengthConvention::Consistent };
    let rows = brachium::geometry::sweep(&m, &q, elbow, &rad, convention);
    let mut w = csv::Writer::from_writer(std::io::stdout());
    let mut header = vec!["elbow_deg".to_string()];
    for mtc in &m.mtcs {
        header.push(format!("{}_length_m", mtc.name));
        header.push(format!("{}_moment_arm_m", mtc.name));
    }
    w.write_record(&header).map_err(|e| Error::parse("<stdout>", e))?;
    for (a, row) in angles.iter().zip(rows) {
        let mut rec = vec![format!("{a}")];
        for (l, r) in row {
            rec.push(format!("{l:.9}"));
            rec.push(format!("{r:.9}"));
        }
        w.write_record(&rec).map_err(|e| Error::parse("<stdout>", e))?;
    }
    w.flush().map_err(|e| Error::io("<stdout>", e))?;
    Ok(())
}

/// Library sources that are command-line arguments here, and their flags.
const ARGUMENT_SOURCES: [(&str, &str); 4] =
    [("<levels>", "<cli --activation>"), ("<muscle model override>", "<cli --muscle-model>"), ("<hidden effect>", "<cli --effect>"), ("<simulation options>", "<cli --exclude>")];

fn main() -> ExitCode {
    let result = run(Cli::parse()).map_err(|e| ARGUMENT_SOURCES.iter().fold(e, |e, (from, to)| e.relabel(from, to)));
    let fallbacks = brachium::numerics::fallbacks::summary();
    if !fallbacks.is_empty() {
        eprintln!("warning: {fallbacks}");
    }
    match result {
        Ok(()) => ExitCode::SUCCESS,
        Err(e) => {
            eprintln!("error: {e}");
            ExitCode::FAILURE
        }
    }
}
