//! MTC lengths and lever arms against OpenSim 4.6 (fixtures written by
//! `tools/opensim/geometry_fixtures.py` and `tools/opensim/wrap_test_model.py`).

mod common;
use common::{Table, root};

use brachium::geometry::{LengthConvention, LeverArmScratch, sweep};
use brachium::model::{self, Model};

const ARM26_MTCS: [&str; 7] = ["TRIlong", "TRIlat", "TRImed", "BIClong", "BICshort", "BRA", "BRD"];

fn arm26() -> Model {
    Model::load(root("models/arm26")).expect("shipped model loads")
}

/// Max |a − b| over a column pair.
fn max_diff(a: &[f64], b: &[f64]) -> f64 {
    a.iter().zip(b).map(|(x, y)| (x - y).abs()).fold(0.0, f64::max)
}

#[test]
fn arm26_lengths_and_lever_arms_match_opensim() {
    let m = arm26();
    let elbow = m.coordinate_index("r_elbow_flex").unwrap();
    let shoulder = m.coordinate_index("r_shoulder_elev").unwrap();
    for sh_deg in [0, 45, 90] {
        let t = Table::read(&format!("tests/fixtures/opensim/geometry_shoulder{sh_deg}.csv"));
        let angles: Vec<f64> = t.col("elbow_deg").iter().map(|d| d.to_radians()).collect();
        assert_eq!(angles.len(), 131, "elbow 0..130° in 1° steps");
        let mut q = m.default_pose();
        q[shoulder] = (sh_deg as f64).to_radians();
        let consistent = sweep(&m, &q, elbow, &angles, LengthConvention::Consistent);
        let opensim = sweep(&m, &q, elbow, &angles, LengthConvention::OpenSim46);
        for (k, name) in ARM26_MTCS.iter().enumerate() {
            let mi = m.mtc_index(name).unwrap();
            let l_c: Vec<f64> = consistent.iter().map(|r| r[mi].0).collect();
            let l_o: Vec<f64> = opensim.iter().map(|r| r[mi].0).collect();
            let r: Vec<f64> = consistent.iter().map(|r| r[mi].1).collect();
            let dl_get = max_diff(&l_o, t.col(&format!("{name}_length_m")));
            let dl_pts = max_diff(&l_c, t.col(&format!("{name}_points_length_m")));
            let dr = max_diff(&r, t.col(&format!("{name}_elbow_moment_arm_m")));
            println!("shoulder {sh_deg:2}° {name:9}: |ΔL| getLength {:.4} mm, path points {:.4} mm; |Δr| {:.4} mm", dl_get * 1e3, dl_pts * 1e3, dr * 1e3);
            let _ = k;
            // Issue #2 acceptance: |ΔL| ≤ 0.5 mm and |Δr| ≤ 0.5 mm.
            assert!(dl_get <= 0.5e-3, "{name} at shoulder {sh_deg}°: |ΔL| vs getLength {dl_get}");
            assert!(dl_pts <= 0.5e-3, "{name} at shoulder {sh_deg}°: |ΔL| vs OpenSim's path points {dl_pts}");
            assert!(dr <= 0.5e-3, "{name} at shoulder {sh_deg}°: |Δr| {dr}");
        }
    }
}

#[test]
fn arm26_shoulder_lever_arms_match_opensim() {
    // About the shoulder, TRIlong's path has three wraps whose tangent points
    // OpenSim does not make stationary, so its force-based computeMomentArm
    // differs from −dL/dq (its own length differentiated). Our r is −dL/dq:
    // it is compared with OpenSim's −dL/dq of its path-point length (≤ 0.5 mm),
    // and the difference to computeMomentArm is reported and bounded.
    let m = arm26();
    let elbow = m.coordinate_index("r_elbow_flex").unwrap();
    let shoulder = m.coordinate_index("r_shoulder_elev").unwrap();
    for sh_deg in [0, 45, 90] {
        let t = Table::read(&format!("tests/fixtures/opensim/geometry_shoulder{sh_deg}.csv"));
        for name in ARM26_MTCS {
            let mtc = &m.mtcs[m.mtc_index(name).unwrap()];
            let mut s = LeverArmScratch::new(&m, &mtc.path);
            let (mut vs_dldq, mut vs_force): (f64, f64) = (0.0, 0.0);
            for (i, e) in t.col("elbow_deg").iter().enumerate().step_by(5) {
                let mut q = m.default_pose();
                q[shoulder] = (sh_deg as f64).to_radians();
                q[elbow] = e.to_radians();
                let r = s.lever_arm(&m, &mtc.path, &q, shoulder);
                vs_dldq = vs_dldq.max((r - t.col(&format!("{name}_shoulder_dldq_moment_arm_m"))[i]).abs());
                vs_force = vs_force.max((r - t.col(&format!("{name}_shoulder_moment_arm_m"))[i]).abs());
            }
            println!("shoulder {sh_deg:2}° {name:9}: shoulder |Δr| vs −dL/dq {:.4} mm, vs computeMomentArm {:.4} mm", vs_dldq * 1e3, vs_force * 1e3);
            assert!(vs_dldq <= 0.5e-3, "{name}: shoulder lever arm off OpenSim's −dL/dq by {vs_dldq}");
            assert!(vs_force <= if name == "TRIlong" { 1.5e-3 } else { 0.5e-3 }, "{name}: vs computeMomentArm {vs_force}");
        }
    }
}

#[test]
fn opensim_length_differs_from_its_own_path_only_for_trilong_at_90() {
    // Documents the OpenSim 4.6 behaviour LengthConvention::OpenSim46 reproduces.
    let t = Table::read("tests/fixtures/opensim/geometry_shoulder90.csv");
    let d = max_diff(t.col("TRIlong_length_m"), t.col("TRIlong_points_length_m"));
    assert!(d > 3e-3 && d < 4e-3, "OpenSim getLength vs its own points: {d}");
    let d0 =
        max_diff(Table::read("tests/fixtures/opensim/geometry_shoulder0.csv").col("TRIlong_length_m"), Table::read("tests/fixtures/opensim/geometry_shoulder0.csv").col("TRIlong_points_length_m"));
    assert!(d0 < 1e-7);
}

#[test]
fn brachioradialis_lever_arm_is_positive_and_in_published_range() {
    let m = arm26();
    let elbow = m.coordinate_index("r_elbow_flex").unwrap();
    let brd = m.mtc_index("BRD").unwrap();
    let angles: Vec<f64> = (0..=130).map(|d| (d as f64).to_radians()).collect();
    let rows = sweep(&m, &m.default_pose(), elbow, &angles, LengthConvention::Consistent);
    for (d, row) in rows.iter().enumerate() {
        assert!(row[brd].1 > 0.0, "BRD lever arm at {d}° = {}", row[brd].1);
    }
    let r90 = rows[90][brd].1;
    println!("BRD lever arm at 90°: {:.2} mm; peak {:.2} mm", r90 * 1e3, rows.iter().map(|r| r[brd].1).fold(0.0, f64::max) * 1e3);
    // Murray et al. 2000: about 50–80 mm at 90°, peak near 77 mm.
    assert!((0.050..=0.080).contains(&r90), "BRD lever arm at 90° = {r90}");
}

#[test]
fn lever_arm_converges_with_step() {
    // Central differences: halving h four-fold changes r by far less than 1e-6 m.
    let m = arm26();
    let elbow = m.coordinate_index("r_elbow_flex").unwrap();
    for mtc in &m.mtcs {
        let mut s = LeverArmScratch::new(&m, &mtc.path);
        for deg in [5.0f64, 47.0, 91.0, 125.0] {
            let mut q = m.default_pose();
            q[elbow] = deg.to_radians();
            let r1 = s.lever_arm_with_step(&m, &mtc.path, &q, elbow, 1e-4);
            let r2 = s.lever_arm_with_step(&m, &mtc.path, &q, elbow, 2.5e-5);
            assert!((r1 - r2).abs() < 1e-6, "{} at {deg}°: {r1} vs {r2}", mtc.name);
        }
    }
}

#[test]
fn sphere_cylinder_ellipsoid_and_conditional_points_match_opensim() {
    let dir = std::env::temp_dir().join(format!("brachium-wraptest-{}", std::process::id()));
    let src = root("tests/fixtures/opensim/wrap_test.osim");
    let imported = model::osim::import(&src, &[]).expect("import");
    model::write::write_imported(&imported, &src, &dir, &dir.join("meshes"), &[], true).unwrap();
    let m = Model::load(&dir).unwrap();
    let q0 = m.coordinate_index("hinge_q").unwrap();
    let t = Table::read("tests/fixtures/opensim/wrap_test_geometry.csv");
    let angles: Vec<f64> = t.col("q_deg").iter().map(|d| d.to_radians()).collect();
    let consistent = sweep(&m, &m.default_pose(), q0, &angles, LengthConvention::Consistent);
    let opensim = sweep(&m, &m.default_pose(), q0, &angles, LengthConvention::OpenSim46);
    for name in ["front_ball", "back_ball_px", "drum", "egg", "via"] {
        let mi = m.mtc_index(name).unwrap();
        let col = |rows: &Vec<Vec<(f64, f64)>>, k: usize| -> Vec<f64> { rows.iter().map(|r| if k == 0 { r[mi].0 } else { r[mi].1 }).collect() };
        let dl = max_diff(&col(&consistent, 0), t.col(&format!("{name}_length_m")));
        let dl46 = max_diff(&col(&opensim, 0), t.col(&format!("{name}_length_m")));
        let dr = max_diff(&col(&consistent, 1), t.col(&format!("{name}_moment_arm_m")));
        let fd = t.col(&format!("{name}_dldq_moment_arm_m"));
        let dfd46 = col(&opensim, 1).iter().zip(fd).filter(|(_, f)| f.is_finite()).map(|(a, b)| (a - b).abs()).fold(0.0, f64::max);
        println!(
            "{name:12}: |ΔL| {:.4} mm (OpenSim46 mode {:.4} mm), |Δr| vs computeMomentArm {:.4} mm; OpenSim46 r vs −dL/dq of OpenSim's length {:.5} mm",
            dl * 1e3,
            dl46 * 1e3,
            dr * 1e3,
            dfd46 * 1e3
        );
        assert!(dl <= 0.5e-3 && dl46 <= 0.5e-3, "{name}: |ΔL| {dl} / {dl46}");
        // With OpenSim's own algorithms our −dL/dq is OpenSim's length
        // differentiated the same way, to 1e-5 mm, except where OpenSim sums
        // 1 mm chords on an ellipsoid (we integrate the arc).
        assert!(dfd46 <= if name == "egg" { 0.02e-3 } else { 1e-8 }, "{name}: vs OpenSim −dL/dq {dfd46}");
        // computeMomentArm is the lever arm of OpenSim's path force directions;
        // our default (exact-geodesic cylinder) lever arm stays within 0.5 mm of it.
        assert!(dr <= 0.5e-3, "{name}: |Δr| {dr}");
    }
    let _ = std::fs::remove_dir_all(&dir);
}
