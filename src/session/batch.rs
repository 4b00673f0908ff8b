//! Batch manifests (`brachium-batch/1`): a list of jobs — simulate,
//! calibrate, discover, synth-session — that `brachium batch` runs, one
//! shard of them when a job array splits the list (`--shard I/N` takes the
//! jobs whose index k has k mod N = I, so N array tasks run every job once).
//! Every job depends on its own inputs only: its outputs are the same
//! whichever shard or machine runs it.
//!
//! ```toml
//! format = "brachium-batch/1"
//! [[jobs]]
//! name = "s01_calibrate"
//! kind = "calibrate"          # simulate | calibrate | discover | synth_session
//! session = "data/s01"        # paths are relative to the manifest
//! out = "results/s01"
//! ```

use std::path::{Path, PathBuf};

use serde::Deserialize;

use crate::error::{Error, Result, read_to_string};

/// The manifest format tag.
pub const BATCH_FORMAT: &str = "brachium-batch/1";

/// What a job does, with its own fields.
#[derive(Debug, Clone, PartialEq, Deserialize)]
#[serde(tag = "kind", rename_all = "snake_case", deny_unknown_fields)]
pub enum JobKind {
    /// `brachium simulate PROTOCOL [--csv DIR] [--sto DIR] [--rrd FILE]`.
    Simulate {
        /// Protocol file.
        protocol: PathBuf,
        /// Model directory (default: the protocol's).
        #[serde(default)]
        model: Option<PathBuf>,
        /// CSV directory.
        #[serde(default)]
        csv: Option<PathBuf>,
        /// OpenSim Storage directory.
        #[serde(default)]
        sto: Option<PathBuf>,
        /// rerun recording.
        #[serde(default)]
        rrd: Option<PathBuf>,
    },
    /// `brachium calibrate SESSION --out DIR [--config FILE] [--osim FILE]`.
    Calibrate {
        /// Session directory.
        session: PathBuf,
        /// Output directory.
        out: PathBuf,
        /// Model directory (default: models/arm26 in the working directory, as on the command line).
        #[serde(default)]
        model: Option<PathBuf>,
        /// Calibration file.
        #[serde(default)]
        config: Option<PathBuf>,
        /// OpenSim model to write the calibrated values back into.
        #[serde(default)]
        osim: Option<PathBuf>,
    },
    /// `brachium discover SESSION --out DIR [--config FILE] [--envelope NAME]`.
    Discover {
        /// Session directory.
        session: PathBuf,
        /// Output directory.
        out: PathBuf,
        /// Model directory.
        #[serde(default)]
        model: Option<PathBuf>,
        /// Calibration file.
        #[serde(default)]
        config: Option<PathBuf>,
        /// EMG chain preset (default sanger2007).
        #[serde(default)]
        envelope: Option<String>,
    },
    /// `brachium synth-session --out DIR --effect NAME[=VALUE] --seed S`.
    SynthSession {
        /// Output directory.
        out: PathBuf,
        /// Hidden effect (default none).
        #[serde(default)]
        effect: Option<String>,
        /// Seed (default 7).
        #[serde(default)]
        seed: Option<u64>,
        /// Torque noise SD (N m, default 0.3).
        #[serde(default)]
        noise_nm: Option<f64>,
        /// Model directory.
        #[serde(default)]
        model: Option<PathBuf>,
    },
}

/// One job: a name and its kind's fields (an unknown field is refused, naming the fields the kind has).
#[derive(Debug, Clone, PartialEq, Deserialize)]
pub struct Job {
    /// Unique name (the progress lines and the summary use it).
    pub name: String,
    /// What it does.
    #[serde(flatten)]
    pub kind: JobKind,
}

/// A batch manifest.
#[derive(Debug, Clone, PartialEq, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Manifest {
    /// Always [`BATCH_FORMAT`].
    pub format: String,
    /// The jobs, in order.
    pub jobs: Vec<Job>,
}

/// One shard of N: `I/N`, 0 ≤ I < N.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Shard {
    /// This shard's index.
    pub index: usize,
    /// Number of shards.
    pub count: usize,
}

impl Shard {
    /// The whole list.
    pub const ALL: Shard = Shard { index: 0, count: 1 };

    /// Parse `I/N` (as a Slurm array passes `$SLURM_ARRAY_TASK_ID/$N`).
    pub fn parse(s: &str) -> Result<Shard> {
        let bad = |why: &str| Error::invalid("<cli>", "--shard", format!("`{s}`: {why}"), "give I/N with 0 ≤ I < N, e.g. --shard $SLURM_ARRAY_TASK_ID/8");
        let (i, n) = s.split_once('/').ok_or_else(|| bad("not I/N"))?;
        let (index, count): (usize, usize) = (i.trim().parse().map_err(|_| bad("I is not a whole number"))?, n.trim().parse().map_err(|_| bad("N is not a whole number"))?);
        if count == 0 || index >= count {
            return Err(bad("I must lie in 0..N"));
        }
        Ok(Shard { index, count })
    }

    /// Whether job `k` belongs to this shard.
    pub fn has(&self, k: usize) -> bool {
        k % self.count == self.index
    }
}

impl Job {
    /// The job's output paths (files or directories), relative paths resolved against `dir`.
    pub fn outputs(&self, dir: &Path) -> Vec<PathBuf> {
        let j = |p: &PathBuf| dir.join(p);
        match &self.kind {
            JobKind::Simulate { csv, sto, rrd, .. } => [csv, sto, rrd].into_iter().flatten().map(j).collect(),
            JobKind::Calibrate { out, .. } | JobKind::Discover { out, .. } | JobKind::SynthSession { out, .. } => vec![j(out)],
        }
    }
}

/// Read and check a manifest: its format, unique job names, and no two jobs
/// writing to the same place (or one into another's output).
pub fn load(path: &Path) -> Result<Manifest> {
    let label = path.display().to_string();
    let m: Manifest = toml::from_str(&read_to_string(path)?).map_err(|e| Error::parse(&label, e))?;
    if m.format != BATCH_FORMAT {
        return Err(Error::invalid(&label, "format", format!("unknown format `{}`", m.format), format!("set format = \"{BATCH_FORMAT}\"")));
    }
    if m.jobs.is_empty() {
        return Err(Error::invalid(&label, "jobs", "no job", "add [[jobs]] entries (kind = simulate, calibrate, discover or synth_session)"));
    }
    let dir = path.parent().unwrap_or(Path::new("."));
    for (k, a) in m.jobs.iter().enumerate() {
        if a.name.trim().is_empty() {
            return Err(Error::invalid(&label, format!("jobs[{k}].name"), "empty", "give every job a name"));
        }
        for b in &m.jobs[..k] {
            if a.name == b.name {
                return Err(Error::invalid(&label, format!("jobs[{k}].name"), format!("`{}` is used twice", a.name), "give every job a unique name"));
            }
            for oa in a.outputs(dir) {
                for ob in b.outputs(dir) {
                    if oa.starts_with(&ob) || ob.starts_with(&oa) {
                        return Err(Error::invalid(
                            &label,
                            format!("jobs[{k}] ({})", a.name),
                            format!("writes to {}, where job `{}` writes ({})", oa.display(), b.name, ob.display()),
                            "give every job its own output",
                        ));
                    }
                }
            }
        }
    }
    Ok(m)
}
