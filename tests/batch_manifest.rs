//! `brachium batch`: a manifest's jobs, split into shards as a job array
//! would, give the outputs of running the whole list, byte for byte; bad
//! manifests and shards are refused before any job runs.

mod common;
use common::root;

use std::path::{Path, PathBuf};
use std::process::Command;

fn brachium(args: &[&str], cwd: &Path) -> std::process::Output {
    Command::new(env!("CARGO_BIN_EXE_brachium")).args(args).current_dir(cwd).output().unwrap()
}

fn scratch(tag: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!("brachium-batch-{tag}-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&d);
    std::fs::create_dir_all(&d).unwrap();
    d
}

fn manifest(dir: &Path, out: &str) -> PathBuf {
    let protocol = root("models/protocols/biodex_modes.toml");
    let text = format!(
        "format = \"brachium-batch/1\"\n\
         [[jobs]]\nname = \"a\"\nkind = \"simulate\"\nprotocol = \"{p}\"\ncsv = \"{out}/a\"\n\
         [[jobs]]\nname = \"b\"\nkind = \"simulate\"\nprotocol = \"{p}\"\ncsv = \"{out}/b\"\nsto = \"{out}/b_sto\"\n\
         [[jobs]]\nname = \"c\"\nkind = \"simulate\"\nprotocol = \"{p}\"\ncsv = \"{out}/c\"\n",
        p = protocol.display()
    );
    let path = dir.join(format!("{out}.toml"));
    std::fs::write(&path, text).unwrap();
    path
}

fn files(dir: &Path) -> Vec<(String, Vec<u8>)> {
    let mut v: Vec<(String, Vec<u8>)> =
        std::fs::read_dir(dir).unwrap().map(|e| e.unwrap().path()).map(|p| (p.file_name().unwrap().to_string_lossy().to_string(), std::fs::read(&p).unwrap())).collect();
    v.sort();
    v
}

#[test]
fn shards_together_equal_the_whole_list() {
    let d = scratch("shards");
    let whole = manifest(&d, "whole");
    let split = manifest(&d, "split");
    assert!(brachium(&["batch", whole.to_str().unwrap(), "--quiet"], &root("")).status.success());
    for i in 0..2 {
        let o = brachium(&["batch", split.to_str().unwrap(), "--shard", &format!("{i}/2"), "--quiet"], &root(""));
        assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    }
    // Shard 0 of 2 ran jobs 0 and 2, shard 1 job 1: every output is there, identical to the whole run's.
    for job in ["a", "b", "c", "b_sto"] {
        assert_eq!(files(&d.join("whole").join(job)), files(&d.join("split").join(job)), "job output {job}");
    }
    // And a job's output does not depend on the job: a and c ran the same protocol.
    assert_eq!(files(&d.join("whole/a")), files(&d.join("whole/c")));
    std::fs::remove_dir_all(&d).unwrap();
}

#[test]
fn bad_manifests_and_shards_are_refused_before_any_job_runs() {
    let d = scratch("bad");
    let m = manifest(&d, "m");
    for (shard, want) in [("2/2", "I must lie in 0..N"), ("1", "not I/N"), ("x/3", "not a whole number")] {
        let o = brachium(&["batch", m.to_str().unwrap(), "--shard", shard], &root(""));
        assert!(!o.status.success());
        assert!(String::from_utf8_lossy(&o.stderr).contains(want), "{shard}: {}", String::from_utf8_lossy(&o.stderr));
    }
    let text = std::fs::read_to_string(&m).unwrap();
    let twice = d.join("twice.toml");
    std::fs::write(&twice, text.replace("name = \"b\"", "name = \"a\"")).unwrap();
    let overlap = d.join("overlap.toml");
    std::fs::write(&overlap, text.replace("csv = \"m/c\"", "csv = \"m/a/inner\"")).unwrap();
    for (file, want) in [(&twice, "`a` is used twice"), (&overlap, "where job `a` writes")] {
        let o = brachium(&["batch", file.to_str().unwrap()], &root(""));
        let err = String::from_utf8_lossy(&o.stderr);
        assert!(!o.status.success() && err.contains(want), "{err}");
    }
    assert!(!d.join("m").exists(), "a refused manifest ran nothing");
    std::fs::remove_dir_all(&d).unwrap();
}
