//! Issue 11 item 6: a structure-aware fuzz harness over every input format a
//! user hands brachium — model.toml, URDF, isolated-muscle and ergometer
//! files, protocol files, trial sidecars, trial data CSVs, EMG CSVs, C3D,
//! OpenSim Storage (.mot), calibration files, .osim and batch manifests.
//!
//! Each case copies a working input set (the shipped models and fixtures, or a
//! session `synth-session` writes) into its own directory, corrupts one file
//! with a seeded mutation (a number swapped for NaN, ∞, 0, −1, 1e300…, a line
//! deleted, duplicated or swapped, a key or name swapped, a CSV column dropped,
//! the file truncated; bit flips, zeroed blocks and truncations in binary
//! files), and runs the real command on it in a child process limited in
//! memory and time. What every case must show — the issue's acceptance:
//! - no panic and no abort (exit status 0 or 1, nothing "panicked");
//! - bounded time (killed after [`TIME_LIMIT`]) and memory (`ulimit -v`);
//! - a refusal names the file it refuses (or the field, for derived checks);
//! - anything accepted writes only finite numbers;
//! - no file outside the command's declared outputs is changed or created.
//!
//! The expected behaviour is the issue's; the outcome counts are printed
//! (`cargo test --release --test fuzz_inputs -- --nocapture`) and quoted in
//! the README.

use std::collections::BTreeMap;
use std::path::{Path, PathBuf};
use std::process::{Command, Stdio};
use std::sync::OnceLock;
use std::sync::atomic::{AtomicUsize, Ordering};
use std::time::{Duration, Instant};

use rand::{RngExt, SeedableRng};
use rand_chacha::ChaCha8Rng;
use sha2::{Digest, Sha256};

const BIN: &str = env!("CARGO_BIN_EXE_brachium");
/// A case that runs longer is a hang.
const TIME_LIMIT: Duration = Duration::from_secs(60);
/// Virtual memory limit of a case (KiB): far above what any case needs, far below runaway.
const MEMORY_LIMIT_KIB: u64 = 8 * 1024 * 1024;
/// Mutations per scenario.
const CASES_PER_SCENARIO: usize = 100;

fn root(p: &str) -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join(p)
}

fn scratch() -> &'static Path {
    static DIR: OnceLock<PathBuf> = OnceLock::new();
    DIR.get_or_init(|| {
        let d = std::env::temp_dir().join(format!("brachium_fuzz_{}", std::process::id()));
        let _ = std::fs::remove_dir_all(&d);
        std::fs::create_dir_all(&d).unwrap();
        d
    })
}

fn copy(from: &Path, to: &Path) {
    std::fs::create_dir_all(to.parent().unwrap()).unwrap();
    std::fs::copy(from, to).unwrap_or_else(|e| panic!("{} → {}: {e}", from.display(), to.display()));
}

/// The arm26 model (model.toml and its URDF) in `dir/arm26`.
fn put_model(dir: &Path) {
    for f in ["model.toml", "arm26.urdf"] {
        copy(&root(&format!("models/arm26/{f}")), &dir.join("arm26").join(f));
    }
}

/// A short protocol (two trials, 0.3 s each) on `arm26/`.
const PROTOCOL: &str = r#"format = "brachium-protocol/1"
name = "fuzz"
model = "arm26"

[sim]
dt_s = 0.001
record_hz = 200.0

[dynamometer]
gravity_correction = true
shoulder_deg = 0.0

[[trials]]
name = "isometric_90"
duration_s = 0.3
mode = { mode = "isometric", angle_deg = 90.0 }
drive = { kind = "activation", levels = "flexors=1" }

[[trials]]
name = "isotonic_extension"
duration_s = 0.3
mode = { mode = "isotonic", from_deg = 120.0, to_deg = 20.0, torque_nm = 10.0, preactivate_s = 0.1 }
drive = { kind = "excitation", levels = "extensors=0.8" }
"#;

/// A calibration that evaluates the objective a few times only.
const CALIBRATION: &str = r#"format = "brachium-calibration/1"
calibrate = ["isometric*"]
validate = []
replay_dt_s = 0.005

[annealing]
max_evals = 4

[refine]
max_evals = 4

[[parameters]]
name = "strength"
group = "flexors"
range = [0.5, 2.5]
relative = true

[[parameters]]
name = "strength"
group = "extensors"
range = [0.5, 2.5]
relative = true
"#;

/// A session `synth-session` wrote once for all cases (the clean control, seed 1).
fn synth_session() -> &'static Path {
    static DIR: OnceLock<PathBuf> = OnceLock::new();
    DIR.get_or_init(|| {
        let d = scratch().join("synth");
        let out = Command::new(BIN).args(["synth-session", "--seed", "1", "--out"]).arg(&d).arg("--model").arg(root("models/arm26")).output().unwrap();
        assert!(out.status.success(), "synth-session: {}", String::from_utf8_lossy(&out.stderr));
        d
    })
}

/// The shortest isometric trial of the synthetic session (its three files) in `dir/session/`.
fn synth_trial_name() -> &'static str {
    static NAME: OnceLock<String> = OnceLock::new();
    NAME.get_or_init(|| {
        let mut best: Option<(u64, String)> = None;
        for e in std::fs::read_dir(synth_session()).unwrap() {
            let p = e.unwrap().path();
            let n = p.file_name().unwrap().to_string_lossy().to_string();
            if n.ends_with("_emg.csv") || !n.ends_with(".csv") || !n.starts_with("isometric") {
                continue;
            }
            let size = std::fs::metadata(&p).unwrap().len();
            if best.as_ref().is_none_or(|(s, _)| size < *s) {
                best = Some((size, n.trim_end_matches(".csv").to_string()));
            }
        }
        best.expect("an isometric trial").1
    })
}

fn put_trial(dir: &Path) {
    let n = synth_trial_name();
    for f in [format!("{n}.toml"), format!("{n}.csv"), format!("{n}_emg.csv")] {
        copy(&synth_session().join(&f), &dir.join("session").join(&f));
    }
}

/// Two synthetic trials (the shortest isometric and one more) for calibration.
fn put_two_trials(dir: &Path) {
    put_trial(dir);
    let mut others: Vec<String> = std::fs::read_dir(synth_session())
        .unwrap()
        .map(|e| e.unwrap().file_name().to_string_lossy().to_string())
        .filter(|n| n.ends_with(".toml") && n.starts_with("isometric") && n.trim_end_matches(".toml") != synth_trial_name())
        .collect();
    others.sort();
    let n = others[0].trim_end_matches(".toml").to_string();
    for f in [format!("{n}.toml"), format!("{n}.csv"), format!("{n}_emg.csv")] {
        copy(&synth_session().join(&f), &dir.join("session").join(&f));
    }
}

/// A trial whose EMG is the pyomeca C3D recording (2 kHz, 5.8 s; Biceps.EMG4, Triceps.EMG5).
fn put_c3d_trial(dir: &Path) {
    copy(&root("tests/fixtures/pyomeca/markers_analogs.c3d"), &dir.join("session/emg.c3d"));
    let mut data = String::from("time_s,elbow_deg,elbow_velocity_dps,torque_nm\n");
    for i in 0..=1000 {
        data.push_str(&format!("{:.3},90,0,{:.3}\n", i as f64 * 1e-3, 5.0 + (i as f64 * 0.01).sin()));
    }
    std::fs::write(dir.join("session/c3d_trial.csv"), data).unwrap();
    std::fs::write(
        dir.join("session/c3d_trial.toml"),
        r#"format = "brachium-trial/1"
name = "c3d_trial"
subject = "S01"
side = "right"
data = "c3d_trial.csv"
sample_rate_hz = 1000.0
protocol = { mode = "isometric", angle_deg = 90.0 }

[columns]
time = "time_s"
angle = "elbow_deg"
velocity = "elbow_velocity_dps"
torque = "torque_nm"

[emg]
file = "emg.c3d"
sample_rate_hz = 2000.0
chain = "seed003"

[emg.channels]
"Biceps.EMG4" = ["BIClong", "BICshort", "BRA", "BRD"]
"Triceps.EMG5" = ["TRIlong", "TRIlat", "TRImed"]
"#,
    )
    .unwrap();
}

/// A working input set, the file a case corrupts, and the command run on it.
struct Scenario {
    /// What is corrupted (for the report).
    name: &'static str,
    /// Writes the working inputs into the case directory.
    setup: fn(&Path),
    /// The corrupted file, relative to the case directory.
    target: String,
    /// Arguments of the command (run in the case directory).
    args: Vec<String>,
    /// Outputs the command may write (relative; a directory covers what is under it).
    outputs: Vec<&'static str>,
}

fn s(v: &[&str]) -> Vec<String> {
    v.iter().map(|x| x.to_string()).collect()
}

fn scenarios() -> Vec<Scenario> {
    let trial = synth_trial_name();
    fn model_and_protocol(d: &Path) {
        put_model(d);
        std::fs::write(d.join("protocol.toml"), PROTOCOL).unwrap();
    }
    fn trial_set(d: &Path) {
        model_and_protocol(d);
        put_trial(d);
    }
    fn c3d_set(d: &Path) {
        model_and_protocol(d);
        put_c3d_trial(d);
    }
    fn ergometer_set(d: &Path) {
        copy(&root("models/muscles/haeufle2014_mus01.toml"), &d.join("muscle.toml"));
        copy(&root("models/ergometer/mus01_quick_release.toml"), &d.join("ergo.toml"));
    }
    fn calibration_set(d: &Path) {
        put_model(d);
        put_two_trials(d);
        std::fs::write(d.join("calib.toml"), CALIBRATION).unwrap();
    }
    fn osim_set(d: &Path) {
        copy(&root("models/arm26/source/arm26.osim"), &d.join("arm26.osim"));
    }
    fn mot_set(d: &Path) {
        model_and_protocol(d);
        copy(&root("tests/fixtures/opensim/opensim_sweep.mot"), &d.join("session/sweep.mot"));
        std::fs::write(
            d.join("session/sweep.toml"),
            "format = \"brachium-trial/1\"\nname = \"sweep\"\nsubject = \"S01\"\nside = \"right\"\ndata = \"sweep.mot\"\nsample_rate_hz = 200.0\nprotocol = { mode = \"free\" }\n\n[columns]\ntime = \"time\"\nangle = \"r_elbow_flex\"\n[units]\nangle = \"deg\"\n[emg]\nsample_rate_hz = 200.0\ndefault_excitation = 0.01\n[emg.channels]\n",
        )
        .unwrap();
    }
    fn batch_set(d: &Path) {
        model_and_protocol(d);
        std::fs::write(
            d.join("batch.toml"),
            "format = \"brachium-batch/1\"\n\n[[jobs]]\nname = \"sim\"\nkind = \"simulate\"\nprotocol = \"protocol.toml\"\ncsv = \"out/sim\"\n\n[[jobs]]\nname = \"sto\"\nkind = \"simulate\"\nprotocol = \"protocol.toml\"\nmodel = \"arm26\"\nsto = \"out/sto\"\n",
        )
        .unwrap();
    }
    // `simulate` of one measured trial (its sidecar), CSV to out.csv.
    let simulate_trial = |sidecar: &str| s(&["simulate", "protocol.toml", "--trial", sidecar, "--csv", "out.csv", "--quiet"]);
    let ergometer = s(&["ergometer", "--muscle", "muscle.toml", "--protocol", "ergo.toml", "--out", "out.csv"]);
    let isometric = s(&["isometric", "--model", "arm26", "--angles-deg", "30:120:45", "--hold-s", "0.05"]);
    vec![
        Scenario { name: "model.toml", setup: model_and_protocol, target: "arm26/model.toml".into(), args: isometric.clone(), outputs: vec![] },
        Scenario { name: "URDF", setup: model_and_protocol, target: "arm26/arm26.urdf".into(), args: isometric, outputs: vec![] },
        Scenario {
            name: "protocol",
            setup: model_and_protocol,
            target: "protocol.toml".into(),
            args: s(&["simulate", "protocol.toml", "--csv", "out", "--sto", "sto", "--quiet"]),
            outputs: vec!["out", "sto"],
        },
        Scenario { name: "trial sidecar", setup: trial_set, target: format!("session/{trial}.toml"), args: simulate_trial(&format!("session/{trial}.toml")), outputs: vec!["out.csv"] },
        Scenario { name: "trial data CSV", setup: trial_set, target: format!("session/{trial}.csv"), args: simulate_trial(&format!("session/{trial}.toml")), outputs: vec!["out.csv"] },
        Scenario { name: "EMG CSV", setup: trial_set, target: format!("session/{trial}_emg.csv"), args: simulate_trial(&format!("session/{trial}.toml")), outputs: vec!["out.csv"] },
        Scenario { name: "C3D", setup: c3d_set, target: "session/emg.c3d".into(), args: simulate_trial("session/c3d_trial.toml"), outputs: vec!["out.csv"] },
        Scenario { name: "OpenSim .mot trial", setup: mot_set, target: "session/sweep.mot".into(), args: simulate_trial("session/sweep.toml"), outputs: vec!["out.csv"] },
        Scenario { name: "muscle file", setup: ergometer_set, target: "muscle.toml".into(), args: ergometer.clone(), outputs: vec!["out.csv"] },
        Scenario { name: "ergometer protocol", setup: ergometer_set, target: "ergo.toml".into(), args: ergometer.clone(), outputs: vec!["out.csv"] },
        Scenario {
            name: "calibration file",
            setup: calibration_set,
            target: "calib.toml".into(),
            args: s(&["calibrate", "session", "--model", "arm26", "--config", "calib.toml", "--out", "cal", "--quiet"]),
            outputs: vec!["cal"],
        },
        Scenario { name: ".osim", setup: osim_set, target: "arm26.osim".into(), args: s(&["import-osim", "arm26.osim", "--out", "imported"]), outputs: vec!["imported"] },
        Scenario { name: "batch manifest", setup: batch_set, target: "batch.toml".into(), args: s(&["batch", "batch.toml", "--quiet"]), outputs: vec!["out"] },
    ]
}

/// Bad numbers a user or a broken exporter writes.
const BAD_NUMBERS: &[&str] = &["nan", "NaN", "inf", "-inf", "-1", "0", "-0.0", "1e300", "-1e300", "1e-300", "1e9", "1e-9", "\"x\"", "", "1.5.2", "9999999999999999999999", "-999", "0x10", "1,5"];

/// A corruption of a text file: numbers, lines, names, columns, truncation.
fn mutate_text(text: &str, rng: &mut ChaCha8Rng, is_csv: bool) -> (String, String) {
    let lines: Vec<&str> = text.lines().collect();
    let n = lines.len().max(1);
    let kind = rng.random_range(0..if is_csv { 9 } else { 7 });
    match kind {
        0..=2 => {
            // A number swapped for a bad one (three of nine: the most common corruption).
            let spans = number_spans(text);
            if spans.is_empty() {
                return (text.chars().take(text.len() / 2).collect(), "truncated to half".into());
            }
            let (a, b) = spans[rng.random_range(0..spans.len())];
            let bad = BAD_NUMBERS[rng.random_range(0..BAD_NUMBERS.len())];
            let line = text[..a].matches('\n').count() + 1;
            (format!("{}{}{}", &text[..a], bad, &text[b..]), format!("line {line}: number `{}` → `{bad}`", &text[a..b]))
        }
        3 => {
            let i = rng.random_range(0..n);
            let out: Vec<&str> = lines.iter().enumerate().filter(|(k, _)| *k != i).map(|(_, l)| *l).collect();
            (out.join("\n") + "\n", format!("line {} deleted", i + 1))
        }
        4 => {
            let i = rng.random_range(0..n);
            let mut out: Vec<&str> = lines.clone();
            out.insert(i, lines.get(i).copied().unwrap_or(""));
            (out.join("\n") + "\n", format!("line {} duplicated", i + 1))
        }
        5 => {
            // A name swapped for another word of the file (keys, channels, MTCs, columns).
            let words = word_spans(text);
            if words.len() < 2 {
                return (String::new(), "emptied".into());
            }
            let (a, b) = words[rng.random_range(0..words.len())];
            let (c, d) = words[rng.random_range(0..words.len())];
            (format!("{}{}{}", &text[..a], &text[c..d], &text[b..]), format!("word `{}` → `{}`", &text[a..b], &text[c..d]))
        }
        6 => {
            let mut cut = rng.random_range(0..text.len().max(1));
            while !text.is_char_boundary(cut) {
                cut -= 1;
            }
            (text[..cut].to_string(), format!("truncated at byte {cut} of {}", text.len()))
        }
        7 => {
            // A CSV column dropped from every row.
            let header_at = lines.iter().position(|l| !l.starts_with('#')).unwrap_or(0);
            let cols = lines.get(header_at).map(|l| l.split(',').count()).unwrap_or(1);
            let c = rng.random_range(0..cols.max(1));
            let out: Vec<String> = lines
                .iter()
                .enumerate()
                .map(|(k, l)| if k < header_at { l.to_string() } else { l.split(',').enumerate().filter(|(j, _)| *j != c).map(|(_, f)| f).collect::<Vec<_>>().join(",") })
                .collect();
            (out.join("\n") + "\n", format!("column {} dropped", c + 1))
        }
        _ => {
            // Rows dropped from the middle (a gap in time) or the data cut to a few rows.
            let from = rng.random_range(0..n);
            let to = (from + rng.random_range(1..n.max(2))).min(n);
            let out: Vec<&str> = lines.iter().enumerate().filter(|(k, _)| *k < from.max(2) || *k >= to).map(|(_, l)| *l).collect();
            (out.join("\n") + "\n", format!("lines {}–{} deleted", from.max(2) + 1, to))
        }
    }
}

/// Byte spans of the numbers in a text.
fn number_spans(text: &str) -> Vec<(usize, usize)> {
    let b = text.as_bytes();
    let mut v = Vec::new();
    let mut i = 0;
    while i < b.len() {
        let starts = (b[i].is_ascii_digit() || (b[i] == b'-' && i + 1 < b.len() && b[i + 1].is_ascii_digit())) && (i == 0 || !(b[i - 1].is_ascii_alphanumeric() || b[i - 1] == b'_'));
        if starts {
            let a = i;
            i += 1;
            while i < b.len() && (b[i].is_ascii_digit() || matches!(b[i], b'.' | b'e' | b'E' | b'-' | b'+')) {
                i += 1;
            }
            v.push((a, i));
        } else {
            i += 1;
        }
    }
    v
}

/// Byte spans of the words (identifiers) in a text.
fn word_spans(text: &str) -> Vec<(usize, usize)> {
    let b = text.as_bytes();
    let mut v = Vec::new();
    let mut i = 0;
    while i < b.len() {
        if b[i].is_ascii_alphabetic() {
            let a = i;
            while i < b.len() && (b[i].is_ascii_alphanumeric() || b[i] == b'_') {
                i += 1;
            }
            v.push((a, i));
        } else {
            i += 1;
        }
    }
    v
}

/// A corruption of a binary file: bit flips, a zeroed or duplicated block, truncation.
fn mutate_binary(bytes: &[u8], rng: &mut ChaCha8Rng) -> (Vec<u8>, String) {
    let mut v = bytes.to_vec();
    // Most of a C3D is analog samples, where a flip is a legal (if wrong) value:
    // aim half the corruptions at the header and parameter section.
    let head = 512 * 10;
    let len = v.len();
    let pick = |rng: &mut ChaCha8Rng| if rng.random_bool(0.5) { rng.random_range(0..head.min(len)) } else { rng.random_range(0..len) };
    match rng.random_range(0..4) {
        0 => {
            let k = rng.random_range(1..=8);
            let mut at = Vec::new();
            for _ in 0..k {
                let i = pick(rng);
                v[i] ^= 1 << rng.random_range(0..8);
                at.push(i);
            }
            (v, format!("{k} bit flip(s) at {at:?}"))
        }
        1 => {
            let a = pick(rng);
            let len = rng.random_range(1..=512).min(v.len() - a);
            v[a..a + len].fill(0);
            (v, format!("{len} bytes zeroed at {a}"))
        }
        2 => {
            let a = pick(rng);
            let len = rng.random_range(1..=512).min(v.len() - a);
            let block = v[a..a + len].to_vec();
            v.splice(a..a, block);
            (v, format!("{len} bytes duplicated at {a}"))
        }
        _ => {
            let cut = rng.random_range(0..v.len());
            v.truncate(cut);
            (v, format!("truncated at byte {cut} of {}", bytes.len()))
        }
    }
}

/// SHA-256 of every file under `dir`, by relative path.
fn snapshot(dir: &Path) -> BTreeMap<PathBuf, [u8; 32]> {
    let mut m = BTreeMap::new();
    let mut stack = vec![dir.to_path_buf()];
    while let Some(d) = stack.pop() {
        for e in std::fs::read_dir(&d).unwrap() {
            let p = e.unwrap().path();
            let kind = std::fs::symlink_metadata(&p).unwrap().file_type();
            if kind.is_dir() {
                stack.push(p);
            } else if kind.is_file() {
                // (A FIFO is never read: that would wait for a writer.)
                m.insert(p.strip_prefix(dir).unwrap().to_path_buf(), Sha256::digest(std::fs::read(&p).unwrap()).into());
            }
        }
    }
    m
}

/// How a case ended.
#[derive(Debug, Clone, Copy, PartialEq, Eq, PartialOrd, Ord)]
enum Outcome {
    /// Refused with a message naming the file (or the flag or field).
    ClearError,
    /// Accepted: the corruption was harmless, every number written is finite.
    Accepted,
    /// Refused, but the message does not say which file.
    UnclearError,
    /// Accepted, but a number written is NaN or infinite.
    NonFinite,
    /// A file outside the declared outputs changed or appeared.
    FileChanged,
    /// Panicked or aborted.
    Panic,
    /// Killed at the time limit.
    Hang,
}

struct Case {
    scenario: &'static str,
    mutation: String,
    outcome: Outcome,
    message: String,
}

fn is_declared(rel: &Path, outputs: &[&str]) -> bool {
    outputs.iter().any(|o| rel.starts_with(o))
}

/// Every number in a text output: NaN or ±∞ are nonsense.
fn non_finite_in(text: &str) -> Option<String> {
    for line in text.lines() {
        for field in line.split([',', '\t', ' ']) {
            let f = field.trim();
            if let Ok(v) = f.parse::<f64>()
                && !v.is_finite()
            {
                return Some(line.chars().take(160).collect());
            }
        }
    }
    None
}

/// What a child run of the binary gave: its status (`None`: killed at the time limit) and output.
struct Run {
    status: Option<std::process::ExitStatus>,
    stdout: String,
    stderr: String,
}

/// Run the binary with `args` in `dir`, limited in memory and time; with
/// `read_bytes`, stdout is a pipe closed after that many bytes (EPIPE).
fn run(dir: &Path, args: &[String], read_bytes: Option<usize>) -> Run {
    let start = Instant::now();
    let mut child = Command::new("sh")
        .arg("-c")
        .arg(format!("ulimit -v {MEMORY_LIMIT_KIB}; exec \"$0\" \"$@\""))
        .arg(BIN)
        .args(args)
        .current_dir(dir)
        .env("BRACHIUM_CACHE_DIR", scratch().join("cache"))
        .stdin(Stdio::null())
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .unwrap();
    // Drain the pipes in threads so a chatty child never blocks on a full pipe.
    let mut out_pipe = child.stdout.take().unwrap();
    let mut err_pipe = child.stderr.take().unwrap();
    let out_thread = std::thread::spawn(move || {
        use std::io::Read;
        match read_bytes {
            None => {
                let mut s = String::new();
                let _ = out_pipe.read_to_string(&mut s);
                s
            }
            Some(n) => {
                let mut buf = vec![0u8; n];
                let got = out_pipe.read(&mut buf).unwrap_or(0);
                drop(out_pipe);
                String::from_utf8_lossy(&buf[..got]).to_string()
            }
        }
    });
    let err_thread = std::thread::spawn(move || {
        let mut s = String::new();
        let _ = std::io::Read::read_to_string(&mut err_pipe, &mut s);
        s
    });
    let status = loop {
        if let Some(st) = child.try_wait().unwrap() {
            break Some(st);
        }
        if start.elapsed() > TIME_LIMIT {
            let _ = child.kill();
            let _ = child.wait();
            break None;
        }
        std::thread::sleep(Duration::from_millis(5));
    };
    Run { status, stdout: out_thread.join().unwrap(), stderr: err_thread.join().unwrap() }
}

fn run_case(sc: &Scenario, index: usize, case_dir: &Path) -> Case {
    std::fs::create_dir_all(case_dir).unwrap();
    (sc.setup)(case_dir);
    let target = case_dir.join(&sc.target);
    let original = std::fs::read(&target).unwrap();
    let mut rng = ChaCha8Rng::seed_from_u64(0x5eed_0000 + index as u64 * 7919 + sc.name.len() as u64);
    let (bytes, mutation) = match std::str::from_utf8(&original) {
        Ok(text) => {
            let (t, m) = mutate_text(text, &mut rng, sc.target.ends_with(".csv") || sc.target.ends_with(".mot"));
            (t.into_bytes(), m)
        }
        Err(_) => mutate_binary(&original, &mut rng),
    };
    std::fs::write(&target, &bytes).unwrap();
    let before = snapshot(case_dir);
    let Run { status, stdout, stderr } = run(case_dir, &sc.args, None);
    let last_error = stderr.lines().rfind(|l| l.starts_with("error:")).unwrap_or("").to_string();
    let message = if last_error.is_empty() { stderr.lines().last().unwrap_or("").to_string() } else { last_error };
    let case = |outcome, message: String| Case { scenario: sc.name, mutation: mutation.clone(), outcome, message };
    let Some(status) = status else {
        return case(Outcome::Hang, format!("killed after {:?}", TIME_LIMIT));
    };
    if stderr.contains("panicked") || !matches!(status.code(), Some(0) | Some(1)) {
        return case(Outcome::Panic, format!("{status}: {}", stderr.chars().take(400).collect::<String>()));
    }
    // Nothing outside the declared outputs changed or appeared.
    let after = snapshot(case_dir);
    for (rel, h) in &after {
        // A manifest declares its own outputs: a corrupted one may name new ones, never an existing file.
        let new_output = sc.name == "batch manifest" && !before.contains_key(rel);
        if !is_declared(rel, &sc.outputs) && before.get(rel) != Some(h) && !new_output {
            return case(Outcome::FileChanged, format!("{} changed or appeared", rel.display()));
        }
    }
    for rel in before.keys() {
        if !after.contains_key(rel) {
            return case(Outcome::FileChanged, format!("{} removed", rel.display()));
        }
    }
    if status.code() == Some(1) {
        let file = Path::new(&sc.target).file_name().unwrap().to_string_lossy().to_string();
        // A refusal is clear when it names the corrupted file, or a file or field
        // that the corruption made wrong (a sidecar naming its data file, a model naming its URDF).
        let names_a_file = message.contains(&file) || after.keys().chain(before.keys()).any(|k| k.file_name().is_some_and(|f| message.contains(&*f.to_string_lossy())));
        let names_a_field = message.contains('`');
        let outcome = if names_a_file || names_a_field { Outcome::ClearError } else { Outcome::UnclearError };
        return case(outcome, message);
    }
    // Accepted: every number it wrote is finite.
    if let Some(l) = non_finite_in(&stdout) {
        return case(Outcome::NonFinite, format!("stdout: {l}"));
    }
    for (rel, _) in after.iter().filter(|(rel, _)| is_declared(rel, &sc.outputs)) {
        let ext = rel.extension().and_then(|e| e.to_str()).unwrap_or("");
        if matches!(ext, "csv" | "sto" | "mot") {
            let text = std::fs::read_to_string(case_dir.join(rel)).unwrap_or_default();
            if let Some(l) = non_finite_in(&text) {
                return case(Outcome::NonFinite, format!("{}: {l}", rel.display()));
            }
        }
    }
    case(Outcome::Accepted, String::new())
}

#[test]
fn every_input_format_survives_generated_corruptions() {
    let scenarios = scenarios();
    // Each working input set runs as given: a refusal must come from the corruption.
    for (i, sc) in scenarios.iter().enumerate() {
        let dir = scratch().join(format!("clean_{i:02}"));
        std::fs::create_dir_all(&dir).unwrap();
        (sc.setup)(&dir);
        let r = run(&dir, &sc.args, None);
        assert!(r.status.is_some_and(|s| s.success()), "the uncorrupted {} scenario fails: {}", sc.name, r.stderr);
        let _ = std::fs::remove_dir_all(&dir);
    }
    let jobs: Vec<(usize, usize)> = (0..scenarios.len()).flat_map(|s| (0..CASES_PER_SCENARIO).map(move |k| (s, k))).collect();
    let next = AtomicUsize::new(0);
    let results = std::sync::Mutex::new(Vec::new());
    let workers = std::thread::available_parallelism().map(|n| n.get()).unwrap_or(2).min(4);
    let start = Instant::now();
    std::thread::scope(|sc| {
        for _ in 0..workers {
            sc.spawn(|| {
                loop {
                    let j = next.fetch_add(1, Ordering::Relaxed);
                    let Some(&(s, k)) = jobs.get(j) else { break };
                    let dir = scratch().join(format!("case_{s:02}_{k:03}"));
                    let c = run_case(&scenarios[s], k, &dir);
                    if matches!(c.outcome, Outcome::ClearError | Outcome::Accepted) {
                        let _ = std::fs::remove_dir_all(&dir);
                    }
                    results.lock().unwrap().push((s, k, c));
                }
            });
        }
    });
    let mut results = results.into_inner().unwrap();
    results.sort_by_key(|(s, k, _)| (*s, *k));
    let mut table: BTreeMap<&str, BTreeMap<Outcome, usize>> = BTreeMap::new();
    let mut totals: BTreeMap<Outcome, usize> = BTreeMap::new();
    for (_, _, c) in &results {
        *table.entry(c.scenario).or_default().entry(c.outcome).or_default() += 1;
        *totals.entry(c.outcome).or_default() += 1;
    }
    println!("fuzz harness: {} cases in {:.1} s", results.len(), start.elapsed().as_secs_f64());
    println!("{:<20} {:>6} {:>8} {:>8} {:>9} {:>8} {:>6} {:>5}", "input", "clear", "accepted", "unclear", "nonfinite", "changed", "panic", "hang");
    let row = |name: &str, m: &BTreeMap<Outcome, usize>| {
        let g = |o| m.get(&o).copied().unwrap_or(0);
        println!(
            "{:<20} {:>6} {:>8} {:>8} {:>9} {:>8} {:>6} {:>5}",
            name,
            g(Outcome::ClearError),
            g(Outcome::Accepted),
            g(Outcome::UnclearError),
            g(Outcome::NonFinite),
            g(Outcome::FileChanged),
            g(Outcome::Panic),
            g(Outcome::Hang)
        );
    };
    for (name, m) in &table {
        row(name, m);
    }
    row("all", &totals);
    if std::env::var_os("BRACHIUM_FUZZ_VERBOSE").is_some() {
        for (_, _, c) in &results {
            println!("{:?} [{}] {}: {}", c.outcome, c.scenario, c.mutation, c.message);
        }
    }
    let bad: Vec<&Case> = results.iter().map(|(_, _, c)| c).filter(|c| c.outcome > Outcome::Accepted).collect();
    for c in &bad {
        println!("FAIL {:?} [{}] {}: {}", c.outcome, c.scenario, c.mutation, c.message);
    }
    assert!(bad.is_empty(), "{} of {} cases failed (listed above)", bad.len(), results.len());
}

/// A one-trial protocol, so `--csv` names a file.
fn one_trial_protocol() -> String {
    PROTOCOL.split("\n[[trials]]").take(2).collect::<Vec<_>>().join("\n[[trials]]")
}

/// Issue 11 item 2: every kind of output target — a full device, a pipe
/// closed early (EPIPE), a FIFO no process reads, a directory, the
/// command's own input, a lab file brachium did not write, a path whose
/// directories do not exist — is written or refused in bounded time, with
/// a message naming it, and nothing but the declared output changes.
#[test]
fn every_output_target_is_written_or_refused_cleanly() {
    let dir = scratch().join("targets");
    std::fs::create_dir_all(&dir).unwrap();
    put_model(&dir);
    std::fs::write(dir.join("protocol.toml"), one_trial_protocol()).unwrap();
    copy(&root("models/muscles/haeufle2014_mus01.toml"), &dir.join("muscle.toml"));
    copy(&root("models/ergometer/mus01_quick_release.toml"), &dir.join("ergo.toml"));
    std::fs::write(dir.join("lab.csv"), "time_s,elbow_deg,elbow_velocity_dps,torque_nm\n0,90,0,1.5\n").unwrap();
    // The model's meshes (arm26/../../assets) for the recordings.
    for e in std::fs::read_dir(root("assets/arm26")).unwrap() {
        let p = e.unwrap().path();
        copy(&p, &scratch().join("assets/arm26").join(p.file_name().unwrap()));
    }
    let fifo = dir.join("fifo");
    assert!(Command::new("mkfifo").arg(&fifo).status().unwrap().success());
    let commands: Vec<(&str, Vec<&str>)> = vec![
        ("simulate --csv", vec!["simulate", "protocol.toml", "--quiet", "--csv"]),
        ("simulate --rrd", vec!["simulate", "protocol.toml", "--quiet", "--rrd"]),
        ("ergometer --out", vec!["ergometer", "--muscle", "muscle.toml", "--protocol", "ergo.toml", "--out"]),
    ];
    let targets = ["/dev/full", "/dev/null", "fifo", ".", "protocol.toml", "muscle.toml", "arm26/model.toml", "lab.csv", "missing/sub/dir/out.csv"];
    let mut counts: BTreeMap<&str, usize> = BTreeMap::new();
    let mut failures = Vec::new();
    for (label, cmd) in &commands {
        for target in targets {
            // `--csv DIR` writes one CSV per trial into a directory: `.` is a valid target there.
            if (cfg!(not(feature = "rerun")) && label.contains("rrd")) || (*label == "simulate --csv" && target == ".") {
                continue;
            }
            let before = snapshot(&dir);
            let mut args = s(cmd);
            args.push(target.to_string());
            let r = run(&dir, &args, None);
            let after = snapshot(&dir);
            let _ = std::fs::remove_dir_all(dir.join("missing"));
            let changed: Vec<String> = after.iter().filter(|(k, h)| !k.starts_with("missing") && before.get(*k) != Some(*h)).map(|(k, _)| k.display().to_string()).collect();
            let err = r.stderr.lines().rfind(|l| l.starts_with("error:")).unwrap_or("").to_string();
            let verdict = match r.status.and_then(|s| s.code()) {
                None => "hang or signal",
                _ if r.stderr.contains("panicked") => "panic",
                _ if !changed.is_empty() => "file changed",
                Some(0) if matches!(target, "/dev/full" | "fifo" | "." | "protocol.toml" | "muscle.toml" | "arm26/model.toml" | "lab.csv") => "accepted a target it must refuse",
                Some(0) => "written",
                Some(1) if err.contains(target.trim_start_matches("/dev/").trim_start_matches("arm26/")) || (target == "." && err.contains("directory")) => "refused, target named",
                Some(1) => "refused, target not named",
                Some(_) => "abnormal exit",
            };
            println!("{label:<18} {target:<26} {verdict:<32} {}", if err.is_empty() { r.stderr.lines().last().unwrap_or("") } else { &err });
            *counts.entry(verdict).or_default() += 1;
            if !matches!(verdict, "written" | "refused, target named") {
                failures.push(format!("{label} {target}: {verdict}: {err} {changed:?}"));
            }
        }
    }
    // A pipe the reader closes early: the rest is refused by EPIPE, never a panic.
    for cmd in [
        vec!["isometric", "--model", "arm26", "--angles-deg", "0:130:1", "--hold-s", "0.02"],
        vec!["geometry", "--model", "arm26"],
        vec!["verify", "--only", "seed001"],
        vec!["simulate", "protocol.toml", "--quiet"],
    ] {
        let r = run(&dir, &s(&cmd), Some(40));
        let code = r.status.and_then(|s| s.code());
        let verdict = match code {
            None => "hang or signal",
            _ if r.stderr.contains("panicked") => "panic",
            Some(0) | Some(1) => "clean",
            Some(_) => "abnormal exit",
        };
        println!("{:<18} {:<26} {verdict:<32} {}", cmd[0], "| head -c 40", r.stderr.lines().last().unwrap_or(""));
        *counts.entry(verdict).or_default() += 1;
        if verdict != "clean" {
            failures.push(format!("{} into a closed pipe: {verdict}: {}", cmd[0], r.stderr));
        }
    }
    println!("{counts:?}");
    assert!(failures.is_empty(), "{failures:#?}");
}

/// Issue 11 items 4–5: every bad number a user can type for a numeric flag
/// ([`BAD_NUMBERS`]) is refused naming the flag, or accepted with only finite
/// numbers written — never a panic, a hang or a runaway run.
#[test]
fn every_numeric_flag_refuses_bad_numbers_by_name() {
    let dir = scratch().join("flags");
    std::fs::create_dir_all(&dir).unwrap();
    put_model(&dir);
    let iso = ["isometric", "--model", "arm26", "--angles-deg", "60:90:30", "--hold-s", "0.05"];
    let kin = ["isokinetic", "--model", "arm26", "--from-deg", "60", "--to-deg", "70", "--preactivate-s", "0.02", "--velocity-dps", "120"];
    let geo = ["geometry", "--model", "arm26", "--elbow-deg", "0:130:65"];
    // (base command, the flag whose value is replaced)
    let flags: Vec<(&[&str], &str)> = vec![
        (&iso, "--hold-s"),
        (&iso, "--angles-deg"),
        (&iso, "--shoulder-deg"),
        (&iso, "--dt"),
        (&kin, "--velocity-dps"),
        (&kin, "--from-deg"),
        (&kin, "--to-deg"),
        (&kin, "--preactivate-s"),
        (&kin, "--ramp-s"),
        (&kin, "--output-hz"),
        (&geo, "--shoulder-deg"),
        (&geo, "--elbow-deg"),
    ];
    let mut values: Vec<String> = BAD_NUMBERS.iter().map(|v| v.trim_matches('"').to_string()).collect();
    // Ranges that go the wrong way, step nothing, or ask for a billion angles.
    values.extend(["0:130:0", "130:0:10", "0:130:-10", "0:1e9:1e-3", "nan:130:10", "0:130", "0::10"].map(String::from));
    let jobs: Vec<(usize, usize)> = (0..flags.len()).flat_map(|f| (0..values.len()).map(move |v| (f, v))).collect();
    let next = AtomicUsize::new(0);
    let failures = std::sync::Mutex::new(Vec::new());
    let counts = std::sync::Mutex::new(BTreeMap::<&str, usize>::new());
    let workers = std::thread::available_parallelism().map(|n| n.get()).unwrap_or(2).min(4);
    std::thread::scope(|sc| {
        for _ in 0..workers {
            sc.spawn(|| {
                loop {
                    let j = next.fetch_add(1, Ordering::Relaxed);
                    let Some(&(f, v)) = jobs.get(j) else { break };
                    let (base, flag) = flags[f];
                    let value = &values[v];
                    // A range value only goes to a range flag; a plain one to every flag.
                    if value.contains(':') && !flag.ends_with("angles-deg") && !flag.ends_with("elbow-deg") {
                        continue;
                    }
                    let mut args = s(base);
                    match args.iter().position(|a| a == flag) {
                        Some(i) => args[i + 1] = value.clone(),
                        None => {
                            args.push(flag.to_string());
                            args.push(value.clone());
                        }
                    }
                    let r = run(&dir, &args, None);
                    let err = r.stderr.lines().find(|l| l.starts_with("error:")).unwrap_or("").to_string();
                    let verdict = match r.status.and_then(|s| s.code()) {
                        None => "hang or signal",
                        _ if r.stderr.contains("panicked") => "panic",
                        Some(0) if non_finite_in(&r.stdout).is_some() => "non-finite output",
                        Some(0) => "accepted",
                        // clap's own usage errors exit with 2.
                        Some(1) | Some(2) if err.contains(flag) => "refused, flag named",
                        Some(1) | Some(2) => "refused, flag not named",
                        Some(_) => "abnormal exit",
                    };
                    *counts.lock().unwrap().entry(verdict).or_default() += 1;
                    if !matches!(verdict, "accepted" | "refused, flag named") {
                        failures.lock().unwrap().push(format!("{} {flag} {value:?}: {verdict}: {err}", base[0]));
                    }
                }
            });
        }
    });
    println!("numeric flags: {:?}", counts.into_inner().unwrap());
    let failures = failures.into_inner().unwrap();
    assert!(failures.is_empty(), "{failures:#?}");
}
