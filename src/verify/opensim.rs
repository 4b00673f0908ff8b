//! Parity with OpenSim 4.6: arm26's path lengths and lever arms, the Thelen
//! 2003 and DeGroote–Fregly 2016 muscles state by state, and the closed-loop
//! isometric and isokinetic torque. The reference values are OpenSim's own
//! outputs, written by the scripts under `tools/opensim/` (named in each
//! fixture's first line) and compiled in from `tests/fixtures/opensim/`.

use std::collections::HashMap;
use std::path::Path;

use super::{Check, Reference, Tolerance, hill, need};
use crate::control::Constant;
use crate::error::{Error, Result};
use crate::geometry::{LengthConvention, sweep};
use crate::model::{ContractionModel, DeGroote2016Params, HillParameters, Model, Thelen2003Curves};
use crate::muscle::contraction::degroote2016::DeGroote2016;
use crate::muscle::contraction::thelen2003::Thelen2003;
use crate::muscle::{Contraction, MtcInput};
use crate::protocol::{DynamometerSettings, Mode};
use crate::session;
use crate::sim::SimOptions;

const R: Reference = Reference::Opensim;

const GEOMETRY: [(f64, &str); 3] = [
    (0.0, include_str!("../../tests/fixtures/opensim/geometry_shoulder0.csv")),
    (45.0, include_str!("../../tests/fixtures/opensim/geometry_shoulder45.csv")),
    (90.0, include_str!("../../tests/fixtures/opensim/geometry_shoulder90.csv")),
];
const THELEN_STATES: &str = include_str!("../../tests/fixtures/opensim/thelen2003_states.csv");
const DEGROOTE_STATES: &str = include_str!("../../tests/fixtures/opensim/degroote2016_states.csv");
const ISOMETRIC: &str = include_str!("../../tests/fixtures/opensim/isometric_torque.csv");
const ISOKINETIC: &str = include_str!("../../tests/fixtures/opensim/isokinetic_torque.csv");

const ARM26_MTCS: [&str; 7] = ["TRIlong", "TRIlat", "TRImed", "BIClong", "BICshort", "BRA", "BRD"];

/// A fixture as rows of strings under a header (`#` lines skipped).
struct Fixture {
    header: Vec<String>,
    rows: Vec<Vec<String>>,
}

impl Fixture {
    fn parse(text: &str, name: &str) -> Result<Fixture> {
        let mut r = csv::ReaderBuilder::new().comment(Some(b'#')).from_reader(text.as_bytes());
        let header = r.headers().map_err(|e| Error::parse(name, e))?.iter().map(str::to_string).collect();
        let rows = r.records().map(|rec| rec.map(|r| r.iter().map(str::to_string).collect())).collect::<std::result::Result<Vec<Vec<String>>, _>>().map_err(|e| Error::parse(name, e))?;
        Ok(Fixture { header, rows })
    }

    /// A numeric column.
    fn col(&self, name: &str) -> Result<Vec<f64>> {
        let k = need(self.header.iter().position(|h| h == name), &format!("fixture column {name}"))?;
        self.rows.iter().map(|r| r[k].parse::<f64>().map_err(|e| Error::parse(format!("fixture column {name}"), e))).collect()
    }

    /// Numeric values of a row from column 1 on.
    fn numbers(row: &[String], name: &str) -> Result<Vec<f64>> {
        row[1..].iter().map(|s| s.parse::<f64>().map_err(|e| Error::parse(name, e))).collect()
    }
}

fn max_diff(a: &[f64], b: &[f64]) -> f64 {
    a.iter().zip(b).map(|(x, y)| (x - y).abs()).fold(0.0, f64::max)
}

/// arm26's Hill parameters of the MTCs the muscle fixtures use.
fn arm26_hill(name: &str) -> HillParameters {
    match name {
        "TRIlong" => hill(798.52, 0.134, 0.143, 0.20943951),
        "TRIlat" => hill(624.3, 0.1138, 0.098, 0.15707963),
        "BIClong" => hill(624.3, 0.1157, 0.2723, 0.0),
        _ => hill(987.26, 0.0858, 0.0535, 0.0),
    }
}

fn geometry(m: &Model, out: &mut Vec<Check>) -> Result<()> {
    let elbow = need(m.coordinate_index("r_elbow_flex"), "coordinate r_elbow_flex")?;
    let shoulder = need(m.coordinate_index("r_shoulder_elev"), "coordinate r_shoulder_elev")?;
    for (sh_deg, text) in GEOMETRY {
        let t = Fixture::parse(text, "geometry fixture")?;
        let angles: Vec<f64> = t.col("elbow_deg")?.iter().map(|d| d.to_radians()).collect();
        let mut q = m.default_pose();
        q[shoulder] = sh_deg.to_radians();
        let consistent = sweep(m, &q, elbow, &angles, LengthConvention::Consistent);
        let opensim = sweep(m, &q, elbow, &angles, LengthConvention::OpenSim46);
        let (mut dl, mut dr): (f64, f64) = (0.0, 0.0);
        for name in ARM26_MTCS {
            let mi = need(m.mtc_index(name), &format!("MTC {name}"))?;
            let l: Vec<f64> = opensim.iter().map(|r| r[mi].0).collect();
            let r: Vec<f64> = consistent.iter().map(|r| r[mi].1).collect();
            dl = dl.max(max_diff(&l, &t.col(&format!("{name}_length_m"))?));
            dr = dr.max(max_diff(&r, &t.col(&format!("{name}_elbow_moment_arm_m"))?));
        }
        let src = "OpenSim 4.6 GeometryPath (tools/opensim/geometry_fixtures.py); bound 0.5 mm";
        out.push(Check::new(R, format!("arm26 + BRD, shoulder {sh_deg}°: max |ΔL| over 7 MTCs × elbow 0–130°"), src, 0.5e-3, dl, "m", Tolerance::AtMost));
        out.push(Check::new(R, format!("arm26 + BRD, shoulder {sh_deg}°: max |Δr| elbow lever arm over 7 MTCs × 0–130°"), src, 0.5e-3, dr, "m", Tolerance::AtMost));
    }
    Ok(())
}

fn thelen(out: &mut Vec<Check>) -> Result<()> {
    let curves = Thelen2003Curves::arm26();
    let t = Fixture::parse(THELEN_STATES, "thelen2003_states.csv")?;
    let (mut worst_f, mut worst_v): (f64, f64) = (0.0, 0.0);
    for row in &t.rows {
        let v = Fixture::numbers(row, "thelen2003_states.csv")?;
        let (length, speed, act, ft, lce, vce) = (v[0], v[1], v[2], v[3], v[4], v[5]);
        let m = Thelen2003::new(arm26_hill(&row[0]), curves, 0.01);
        let input = MtcInput { length, speed, activation: act };
        let x = m.equilibrium(&input)?;
        let (_, o) = m.evaluate(&input, x);
        worst_f = worst_f.max((o.force - ft).abs() / ft.abs().max(0.01 * m.hill.max_isometric_force));
        let (dlce, _) = m.evaluate(&input, lce);
        worst_v = worst_v.max((dlce - vce).abs());
    }
    let src = "OpenSim 4.6 Thelen2003Muscle.equilibrateMuscles (tools/opensim/thelen_fixtures.py)";
    let n = t.rows.len();
    out.push(Check::new(R, format!("Thelen 2003: max relative tendon-force error at equilibrium, {n} states"), src, 1e-3, worst_f, "", Tolerance::AtMost).with_note("relative to max(|F|, 1 % F_max)"));
    out.push(Check::new(R, format!("Thelen 2003: max fibre-velocity error at OpenSim's state, {n} states"), src, 1e-6, worst_v, "m/s", Tolerance::AtMost));
    Ok(())
}

fn degroote(out: &mut Vec<Check>) -> Result<()> {
    // Published curve values (DeGroote et al. 2016 supplement; OpenSim testDeGrooteFregly2016Muscle).
    let m = DeGroote2016::new(hill(1.0, 0.1, 0.1, 0.0), DeGroote2016Params::default(), 0.01);
    let src = "DeGroote 2016 eqs 1–6 (values as in OpenSim 4.6 testDeGrooteFregly2016Muscle)";
    for (what, published, value) in [
        ("active force–length at l̃ = 0.5", 0.0541, m.active_force_length(0.5)),
        ("active force–length at l̃ = 1.5", 0.2261, m.active_force_length(1.5)),
        ("force–velocity at ṽ = −0.5", 0.2340, DeGroote2016::force_velocity(-0.5)),
        ("force–velocity at ṽ = 1", 1.7943, DeGroote2016::force_velocity(1.0)),
        ("passive force–length at l̃ = 1", 0.0182, m.passive_force_length(1.0)),
    ] {
        out.push(Check::new(R, format!("DeGroote 2016 {what}"), src, published, value, "", Tolerance::Absolute(5e-5)));
    }
    let t = Fixture::parse(DEGROOTE_STATES, "degroote2016_states.csv")?;
    let (mut worst_f, mut worst_v): (f64, f64) = (0.0, 0.0);
    for row in &t.rows {
        let v = Fixture::numbers(row, "degroote2016_states.csv")?;
        let (damping, length, speed, act, ftn, vm) = (v[0], v[1], v[2], v[3], v[4], v[7]);
        let h = arm26_hill(&row[0]);
        let m = DeGroote2016::new(h, DeGroote2016Params { fiber_damping: damping, ..Default::default() }, 0.0);
        let input = MtcInput { length, speed, activation: act };
        worst_f = worst_f.max((m.equilibrium(&input)? - ftn).abs() / ftn.abs().max(0.1));
        // OpenSim's explicit fibre velocity leaves the damping out of the solve (calcFiberVelocityInfoHelper).
        let undamped = DeGroote2016::new(h, DeGroote2016Params::default(), 0.0);
        let (_, o) = undamped.evaluate(&input, ftn);
        worst_v = worst_v.max((o.fiber_velocity - vm).abs());
    }
    let src = "OpenSim 4.6 DeGrooteFregly2016Muscle (tools/opensim/degroote_fixtures.py)";
    let n = t.rows.len();
    out.push(
        Check::new(R, format!("DeGroote 2016: max error of the equilibrium normalised tendon force, {n} states"), src, 1e-3, worst_f, "", Tolerance::AtMost).with_note("relative to max(f̃_T, 0.1)"),
    );
    out.push(Check::new(R, format!("DeGroote 2016: max fibre-velocity error at OpenSim's state, {n} states"), src, 1e-6, worst_v, "m/s", Tolerance::AtMost));
    Ok(())
}

/// The closed loop as the OpenSim fixtures ran it: six Thelen MTCs (no BRD), OpenSim's activation dynamics.
fn closed_loop_options() -> SimOptions {
    SimOptions { muscle_model: Some(ContractionModel::Thelen2003), exclude: vec!["BRD".into()], ..Default::default() }
}

fn closed_loop(m: &Model, out: &mut Vec<Check>) -> Result<()> {
    let t = Fixture::parse(ISOMETRIC, "isometric_torque.csv")?;
    let mut worst: f64 = 0.0;
    for row in &t.rows {
        let (group, deg, reference): (&str, f64, f64) =
            (&row[0], row[1].parse().map_err(|e| Error::parse("isometric_torque.csv", e))?, row[2].parse().map_err(|e| Error::parse("isometric_torque.csv", e))?);
        let values = session::levels(m, &format!("{group}=1"), 0.0)?;
        let rows = session::isometric(m, &[deg.to_radians()], &values, false, 0.05, &closed_loop_options(), DynamometerSettings::default())?;
        worst = worst.max((rows[0].mtc_torque - reference).abs() / reference.abs());
    }
    let src = "OpenSim 4.6 arm26 isometric (tools/opensim/closed_loop_fixtures.py); bound 2 %";
    out.push(Check::new(R, format!("isometric net MTC torque, full flexors / extensors: worst relative difference over {} holds", t.rows.len()), src, 0.02, worst, "", Tolerance::AtMost));
    let t = Fixture::parse(ISOKINETIC, "isokinetic_torque.csv")?;
    let mut reference: HashMap<(u32, String), Vec<(f64, f64)>> = HashMap::new();
    for row in &t.rows {
        let p = |k: usize| row[k].parse::<f64>().map_err(|e| Error::parse("isokinetic_torque.csv", e));
        reference.entry((p(0)? as u32, row[1].clone())).or_default().push((p(3)?, p(5)?));
    }
    for v in [60.0, 120.0, 180.0] {
        for (dir, group, from, to) in [("flexion", "flexors", 10.0_f64, 130.0_f64), ("extension", "extensors", 130.0, 10.0)] {
            let samples = need(reference.get(&(v as u32, dir.to_string())), &format!("isokinetic fixture {v} °/s {dir}"))?;
            let mut o = closed_loop_options();
            o.initial_speed = (to - from).signum() * f64::to_radians(v);
            let mut ctl = Constant { values: session::levels(m, &format!("{group}=1"), 0.0)?, as_activation: false };
            let mode = Mode::Isokinetic { from_deg: from, to_deg: to, velocity_dps: v, ramp_s: 0.0, preactivate_s: 0.0, free_when_slower: false };
            let res = session::trial(m, "isokinetic", mode, DynamometerSettings::default(), (to - from).abs() / v, &o, &mut ctl)?;
            let (mut se, mut sr) = (0.0, 0.0);
            for (t, tr) in samples {
                let k = need(res.time.iter().position(|x| (x - t).abs() < 1e-9), &format!("a simulated sample at {t} s"))?;
                se += (res.mtc_torque[k] - tr).powi(2);
                sr += tr * tr;
            }
            let src = "OpenSim 4.6 arm26 prescribed isokinetic (tools/opensim/closed_loop_fixtures.py); bound 3 %";
            out.push(Check::new(R, format!("isokinetic {dir} at {v} °/s, full {group}: RMS torque difference / OpenSim's RMS torque"), src, 0.03, (se / sr).sqrt(), "", Tolerance::AtMost));
        }
    }
    Ok(())
}

/// The OpenSim parity checks on the shipped arm26 model in `arm26`.
pub fn checks(arm26: &Path) -> Result<Vec<Check>> {
    let m = Model::load(arm26)?;
    let mut out = Vec::new();
    geometry(&m, &mut out)?;
    thelen(&mut out)?;
    degroote(&mut out)?;
    closed_loop(&m, &mut out)?;
    Ok(out)
}
