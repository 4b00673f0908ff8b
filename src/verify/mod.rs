//! The verification manual: every published number brachium claims,
//! recomputed by brachium and set beside its source.
//!
//! A [`Check`] names a quantity, where the expected value comes from (paper
//! and equation, figure or table, or the OpenSim 4.6 fixture and the script
//! that wrote it), the published value, brachium's value and the tolerance.
//! The checks are grouped by [`Reference`], one module per seed paper and
//! one for the OpenSim parity; `brachium verify` prints them as a table (or
//! JSON) and the test suite runs the same functions (`tests/verify.rs`).
//!
//! A check that cannot be computed (a model error) is a failed check whose
//! note says why, never a missing row.

mod opensim;
mod seed000;
mod seed001;
mod seed002;
mod seed003;
mod seed004;

use std::path::Path;

use rayon::prelude::*;
use serde::Serialize;

/// What a group of checks reproduces.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Serialize, clap::ValueEnum)]
#[serde(rename_all = "snake_case")]
pub enum Reference {
    /// van Zandwijk, Bobbert, Baan & Huijing 1996 (seed 000).
    Seed000,
    /// Kosterina, Wang, Eriksson & Arndt 2012 (seed 001).
    Seed001,
    /// Hof & van den Berg 1981 (seed 002).
    Seed002,
    /// The EMG-driven forward-dynamics thesis chapter 8 (seed 003).
    Seed003,
    /// Ovesy, Nazari & Mahdavian 2016, with Siebert et al. 2008's elements (seed 004).
    Seed004,
    /// OpenSim 4.6 (fixtures from the scripts under `tools/opensim/`).
    Opensim,
}

impl Reference {
    /// Every group, in the order the table prints them.
    pub const ALL: [Reference; 6] = [Reference::Seed000, Reference::Seed001, Reference::Seed002, Reference::Seed003, Reference::Seed004, Reference::Opensim];

    /// Short label for the table.
    pub fn label(self) -> &'static str {
        match self {
            Reference::Seed000 => "seed 000",
            Reference::Seed001 => "seed 001",
            Reference::Seed002 => "seed 002",
            Reference::Seed003 => "seed 003",
            Reference::Seed004 => "seed 004",
            Reference::Opensim => "OpenSim 4.6",
        }
    }
}

/// How brachium's value is compared with the published one.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
#[serde(tag = "kind", content = "bound", rename_all = "snake_case")]
pub enum Tolerance {
    /// |value − published| ≤ bound.
    Absolute(f64),
    /// |value − published| ≤ bound · |published|.
    Relative(f64),
    /// value ≤ published (the published value is a ceiling, e.g. an acceptance bound).
    AtMost,
    /// value ≥ published (the published value is a floor, e.g. a direction the paper reports).
    AtLeast,
}

impl Tolerance {
    /// Whether `value` passes against `published` (NaN never passes).
    pub fn passes(self, published: f64, value: f64) -> bool {
        if !value.is_finite() {
            return false;
        }
        match self {
            Tolerance::Absolute(b) => (value - published).abs() <= b,
            Tolerance::Relative(b) => (value - published).abs() <= b * published.abs(),
            Tolerance::AtMost => value <= published,
            Tolerance::AtLeast => value >= published,
        }
    }

    /// The tolerance as the table prints it.
    pub fn describe(self, unit: &str) -> String {
        match self {
            Tolerance::Absolute(b) => format!("± {} {unit}", number(b)).trim_end().to_string(),
            Tolerance::Relative(b) => format!("± {} %", number(100.0 * b)),
            Tolerance::AtMost => "≤ published".into(),
            Tolerance::AtLeast => "≥ published".into(),
        }
    }
}

/// One verified quantity.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Check {
    /// The group (seed paper or OpenSim).
    pub reference: Reference,
    /// What is compared, with the conditions (parameters, protocol).
    pub quantity: String,
    /// Where the expected value comes from: paper, equation / figure / table.
    pub source: String,
    /// The published (or reference-implementation, or analytic) value.
    pub published: f64,
    /// brachium's value.
    pub value: f64,
    /// Unit of both values ("" for dimensionless).
    pub unit: String,
    /// The comparison.
    pub tolerance: Tolerance,
    /// Whether it passes.
    pub pass: bool,
    /// Anything a reader must know (substitute parameters, why it could not run).
    pub note: String,
}

impl Check {
    /// A check; `pass` is decided here from the tolerance.
    pub fn new(reference: Reference, quantity: impl Into<String>, source: impl Into<String>, published: f64, value: f64, unit: &str, tolerance: Tolerance) -> Check {
        Check { reference, quantity: quantity.into(), source: source.into(), published, value, unit: unit.into(), pass: tolerance.passes(published, value), tolerance, note: String::new() }
    }

    /// The same check with a note.
    pub fn with_note(mut self, note: impl Into<String>) -> Check {
        self.note = note.into();
        self
    }
}

/// Where the checks find what is not compiled in.
#[derive(Debug, Clone)]
pub struct VerifyInputs<'a> {
    /// The shipped arm26 model directory (`models/arm26`): the OpenSim parity and seed 003 checks run on it.
    pub arm26: &'a Path,
}

/// Run the checks of `groups` (each group's checks in parallel with the
/// others'; the result is in [`Reference::ALL`] order whatever the threads did).
pub fn run(groups: &[Reference], inputs: &VerifyInputs) -> Vec<Check> {
    let wanted: Vec<Reference> = Reference::ALL.iter().copied().filter(|g| groups.contains(g)).collect();
    let per_group: Vec<Vec<Check>> = wanted.par_iter().map(|g| run_group(*g, inputs)).collect();
    per_group.into_iter().flatten().collect()
}

/// One group's checks; a group that cannot run at all is one failed check naming the error.
pub fn run_group(group: Reference, inputs: &VerifyInputs) -> Vec<Check> {
    let result = match group {
        Reference::Seed000 => seed000::checks(),
        Reference::Seed001 => seed001::checks(),
        Reference::Seed002 => seed002::checks(),
        Reference::Seed003 => seed003::checks(inputs.arm26),
        Reference::Seed004 => seed004::checks(),
        Reference::Opensim => opensim::checks(inputs.arm26),
    };
    result.unwrap_or_else(|e| vec![Check::new(group, "the group's checks", "—", f64::NAN, f64::NAN, "", Tolerance::Absolute(0.0)).with_note(format!("could not run: {e}"))])
}

/// Hill parameters with v_max 10 l_opt/s (the checks' MTCs).
fn hill(fmax: f64, lopt: f64, lts: f64, penn: f64) -> crate::model::HillParameters {
    crate::model::HillParameters { max_isometric_force: fmax, optimal_fiber_length: lopt, tendon_slack_length: lts, pennation_angle_at_optimal: penn, max_contraction_velocity: 10.0 }
}

/// An `Option` a check needs, as an error naming what was missing.
fn need<T>(o: Option<T>, what: &str) -> crate::Result<T> {
    o.ok_or_else(|| crate::Error::Numerical { context: "verify".into(), message: format!("{what} not found") })
}

/// A number as the table prints it: four significant digits, scientific outside [1e-3, 1e5).
pub fn number(x: f64) -> String {
    if !x.is_finite() {
        return format!("{x}");
    }
    if x == 0.0 {
        return "0".into();
    }
    let a = x.abs();
    if (1e-3..1e5).contains(&a) {
        let digits = (3 - a.log10().floor() as i32).max(0) as usize;
        let s = format!("{x:.digits$}");
        if s.contains('.') { s.trim_end_matches('0').trim_end_matches('.').to_string() } else { s }
    } else {
        let s = format!("{x:.3e}");
        match s.split_once('e') {
            Some((mantissa, exponent)) if mantissa.contains('.') => format!("{}e{exponent}", mantissa.trim_end_matches('0').trim_end_matches('.')),
            _ => s,
        }
    }
}

/// The checks as a plain-text table, grouped, with a summary line.
pub fn table(checks: &[Check]) -> String {
    let mut out = String::new();
    let mut current: Option<Reference> = None;
    let width = checks.iter().map(|c| c.quantity.chars().count()).max().unwrap_or(8).min(78);
    for c in checks {
        if current != Some(c.reference) {
            out.push_str(&format!("\n== {} ==\n", c.reference.label()));
            current = Some(c.reference);
        }
        let quantity: String = c.quantity.chars().take(width).collect();
        out.push_str(&format!(
            "{} {quantity:<width$}  published {:>10} {:<6} brachium {:>10}  tol {}\n       source: {}\n",
            if c.pass { "pass" } else { "FAIL" },
            number(c.published),
            c.unit,
            number(c.value),
            c.tolerance.describe(&c.unit),
            c.source
        ));
        if !c.note.is_empty() {
            out.push_str(&format!("       note: {}\n", c.note));
        }
    }
    let failed = checks.iter().filter(|c| !c.pass).count();
    out.push_str(&format!("\n{} checks: {} pass, {} fail\n", checks.len(), checks.len() - failed, failed));
    out
}
