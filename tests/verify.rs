//! `brachium verify`'s checks, run by the test suite: every published number
//! the project claims (the seed papers' equations, tables and figures, and
//! OpenSim 4.6's outputs in `tests/fixtures/opensim/`) must be reproduced
//! within its stated tolerance. Each check names its source; the expected
//! values live in `src/verify/`.

mod common;
use common::root;

use brachium::verify::{self, Check, Reference, VerifyInputs};

fn run(group: Reference) -> Vec<Check> {
    let arm26 = root("models/arm26");
    let checks = verify::run_group(group, &VerifyInputs { arm26: &arm26 });
    print!("{}", verify::table(&checks));
    let failed: Vec<String> = checks.iter().filter(|c| !c.pass).map(|c| format!("{}: published {} vs brachium {} ({}) {}", c.quantity, c.published, c.value, c.source, c.note)).collect();
    assert!(failed.is_empty(), "failed checks:\n{}", failed.join("\n"));
    checks
}

#[test]
fn seed000_van_zandwijk_1996() {
    assert!(run(Reference::Seed000).len() >= 10);
}

#[test]
fn seed001_kosterina_2012() {
    assert!(run(Reference::Seed001).len() >= 10);
}

#[test]
fn seed002_hof_van_den_berg_1981() {
    assert!(run(Reference::Seed002).len() >= 10);
}

#[test]
fn seed003_thesis_chapter_8() {
    assert!(run(Reference::Seed003).len() >= 8);
}

#[test]
fn seed004_ovesy_2016() {
    assert!(run(Reference::Seed004).len() >= 8);
}

#[test]
fn opensim_4_6_parity() {
    assert!(run(Reference::Opensim).len() >= 15);
}

#[test]
fn the_json_lists_at_least_forty_checks_over_every_group() {
    // Issue 10's acceptance: `brachium verify --json` lists ≥ 40 checks covering all five seeds.
    let arm26 = root("models/arm26");
    let checks = verify::run(&Reference::ALL, &VerifyInputs { arm26: &arm26 });
    let json: serde_json::Value = serde_json::from_str(&serde_json::to_string(&checks).unwrap()).unwrap();
    let rows = json.as_array().unwrap();
    assert!(rows.len() >= 40, "{} checks", rows.len());
    for g in ["seed000", "seed001", "seed002", "seed003", "seed004", "opensim"] {
        assert!(rows.iter().any(|r| r["reference"] == g), "no check for {g}");
    }
    for r in rows {
        for field in ["quantity", "source", "published", "value", "unit", "tolerance", "pass"] {
            assert!(!r[field].is_null(), "{field} missing in {r}");
        }
    }
    // The same inputs give the same numbers (the groups run in parallel).
    let again = verify::run(&Reference::ALL, &VerifyInputs { arm26: &arm26 });
    assert_eq!(checks, again);
}
