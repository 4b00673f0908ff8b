//! The `brachium` command line: parses arguments, calls the library, prints.

use std::path::PathBuf;
use std::process::ExitCode;

use clap::{Parser, Subcommand};

use brachium::geometry::LengthConvention;
use brachium::model::{self, Model};
use brachium::{Error, Result};

#[derive(Parser)]
#[command(name = "brachium", version, about = "Muscle-driven elbow simulator: Hill-type MTCs on a rapier arm")]
struct Cli {
    #[command(subcommand)]
    command: Command,
}

#[derive(Subcommand)]
enum Command {
    /// Import an OpenSim 4 model into brachium model files (URDF + model.toml + OBJ meshes).
    ImportOsim {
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
    },
    /// Print MTC lengths and elbow lever arms as CSV.
    Geometry {
        /// Model directory.
        #[arg(long, default_value = "models/arm26")]
        model: PathBuf,
        /// Shoulder elevation (degrees).
        #[arg(long, default_value_t = 0.0)]
        shoulder_deg: f64,
        /// Elbow angles FROM:TO:STEP or a single value (degrees).
        #[arg(long, default_value = "0:130:1")]
        elbow_deg: String,
        /// Reproduce OpenSim 4.6's path lengths for paths with several wraps
        /// (it measures them with wrap points cached from the first wrap iteration).
        #[arg(long)]
        opensim46_lengths: bool,
    },
}

/// Parse `FROM:TO:STEP` (inclusive) or a single number, in degrees.
fn parse_range_deg(s: &str, what: &str) -> Result<Vec<f64>> {
    let bad = || Error::invalid("<cli>", what, format!("`{s}` is not FROM:TO:STEP or a number"), "e.g. 0:130:10 or 90");
    let parts: Vec<f64> = s.split(':').map(|p| p.trim().parse::<f64>()).collect::<std::result::Result<_, _>>().map_err(|_| bad())?;
    match parts.as_slice() {
        [v] if v.is_finite() => Ok(vec![*v]),
        [a, b, st] if a.is_finite() && b.is_finite() && *st > 0.0 => {
            let n = ((b - a) / st + 1e-9).floor();
            if n < 0.0 || n > 1e6 {
                return Err(bad());
            }
            Ok((0..=n as usize).map(|k| a + k as f64 * st).collect())
        }
        _ => Err(bad()),
    }
}

fn run(cli: Cli) -> Result<()> {
    match cli.command {
        Command::ImportOsim { file, out, mesh_dir, geometry_dir, add, force } => {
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
        Command::Geometry { model, shoulder_deg, elbow_deg, opensim46_lengths } => {
            let m = Model::load(&model)?;
            let elbow = m.elbow_coordinate();
            let angles = parse_range_deg(&elbow_deg, "--elbow-deg")?;
            let mut q = m.default_pose();
            if let Some(s) = m.shoulder_coordinate() {
                q[s] = shoulder_deg.to_radians();
            } else if shoulder_deg != 0.0 {
                return Err(Error::invalid("<cli>", "--shoulder-deg", "the model has no shoulder coordinate", "omit --shoulder-deg"));
            }
            let range = m.coordinates[elbow].range;
            for a in &angles {
                let r = a.to_radians();
                if r < range[0] - 1e-9 || r > range[1] + 1e-9 {
                    return Err(Error::invalid(
                        "<cli>",
                        "--elbow-deg",
                        format!("{a}° is outside the elbow range {:.1}°–{:.1}°", range[0].to_degrees(), range[1].to_degrees()),
                        "choose angles inside the coordinate's range",
                    ));
                }
            }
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
    }
}

fn main() -> ExitCode {
    match run(Cli::parse()) {
        Ok(()) => ExitCode::SUCCESS,
        Err(e) => {
            eprintln!("error: {e}");
            ExitCode::FAILURE
        }
    }
}
