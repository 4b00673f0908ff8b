//! Bone clearance of the shipped arm26 model by parry3d's triangle-mesh
//! distance (`geometry::clearance`): humerus against the ulna–radius–hand
//! over the elbow's flexion. Expected from anatomy: at full extension the
//! olecranon sits in its fossa (extension ends on bone, 0°); inside the
//! model's 0–130° range the joint surfaces stay apart (the articular gap);
//! flexion would end on bone (coronoid in its fossa) only beyond the
//! 150° of normal elbow flexion (AAOS range of motion), so soft tissue and
//! the dynamometer's stops, not bone, end flexion, and the plant's
//! compliant range stops stand for them rather than bone colliders.

mod common;
use common::root;

use brachium::geometry::clearance::BonePair;
use brachium::model::Model;

#[test]
fn arm26_bones_clear_inside_the_elbow_range_and_touch_at_its_bony_ends() {
    let m = Model::load(root("models/arm26")).unwrap();
    let (hum, fore) = (m.link_index("r_humerus").unwrap(), m.link_index("r_ulna_radius_hand").unwrap());
    let el = m.coordinate_index("r_elbow_flex").unwrap();
    let bones = BonePair::new(&m, &[hum], &[fore]).unwrap();
    let inside: Vec<f64> = (5..=130).map(|d| (d as f64).to_radians()).collect();
    let gap = bones.clearance(&m, &m.default_pose(), el, &inside).unwrap();
    let (lo, hi) = (gap.iter().cloned().fold(f64::MAX, f64::min), gap.iter().cloned().fold(0.0, f64::max));
    let at0 = bones.clearance(&m, &m.default_pose(), el, &[0.0]).unwrap()[0];
    let tol = 0.05f64.to_radians();
    let flexion = bones.first_contact(&m, &m.default_pose(), el, (130f64.to_radians(), 180f64.to_radians()), 2f64.to_radians(), tol).unwrap().unwrap();
    let extension = bones.first_contact(&m, &m.default_pose(), el, (20f64.to_radians(), -20f64.to_radians()), 2f64.to_radians(), tol).unwrap().unwrap();
    println!("gap 5–130°: {:.2}–{:.2} mm; at 0°: {:.3} mm; bone contact in flexion at {:.1}°, in extension at {:.1}°", lo * 1e3, hi * 1e3, at0 * 1e3, flexion.to_degrees(), extension.to_degrees());
    assert!(lo > 0.2e-3, "bones closer than 0.2 mm inside the range: {lo}");
    assert!(flexion.to_degrees() > 150.0 && flexion.to_degrees() < 170.0, "flexion contact {}", flexion.to_degrees());
    assert!(extension.to_degrees().abs() < 5.0, "extension contact {}", extension.to_degrees());
}

#[test]
fn obj_faces_are_triangulated_and_bad_references_refused() {
    use brachium::model::obj::parse;
    // A quad becomes a two-triangle fan; a face naming vertex 5 of 4 is refused with its line.
    let quad = parse("v 0 0 0\nv 1 0 0\nv 1 1 0\nv 0 1 0\nf 1/1 2/2 3/3 4/4\n", "quad.obj").unwrap();
    assert_eq!(quad.triangles, vec![[0, 1, 2], [0, 2, 3]]);
    let err = parse("v 0 0 0\nv 1 0 0\nv 1 1 0\nv 0 1 0\nf 1 2 5\n", "bad.obj").unwrap_err().to_string();
    assert!(err.contains("bad.obj") && err.contains("line 5"), "{err}");
    assert!(parse("v 0 0 0\n", "empty.obj").unwrap_err().to_string().contains("no faces"));
}
