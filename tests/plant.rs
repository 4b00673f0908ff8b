//! The rapier plant: generalised forces from MTC point forces, free swing
//! against the exact joint-space equation, energy.

mod common;
use common::root;

use brachium::geometry::GeometryState;
use brachium::model::Model;
use brachium::plant::{Plant, PlantOptions};

fn arm26() -> Model {
    Model::load(root("models/arm26")).unwrap()
}

#[test]
fn generalised_force_from_point_forces_equals_sum_of_lever_arm_times_force() {
    // 20 poses (shoulder locked at 0/45/90°, elbow across its range); gravity
    // off, rest, every MTC pulling; one 1 ms step; Q = I·ω₁/dt is the
    // generalised force rapier saw. Expected: Σ rᵢFᵢ with rᵢ = −∂Lᵢ/∂q.
    let m = arm26();
    let (sh, el) = (m.coordinate_index("r_shoulder_elev").unwrap(), m.coordinate_index("r_elbow_flex").unwrap());
    let mut worst: f64 = 0.0;
    let mut n = 0;
    for (k, sh_deg) in [0.0f64, 45.0, 90.0].iter().enumerate() {
        for i in 0..7 {
            if n == 20 {
                break;
            }
            n += 1;
            let el_deg = 3.0 + 18.0 * i as f64 + 4.0 * k as f64;
            let mut q = m.default_pose();
            q[sh] = sh_deg.to_radians();
            q[el] = el_deg.to_radians();
            let mut opts = PlantOptions::new(&m);
            opts.gravity = false;
            opts.stops = None;
            opts.locked[sh] = Some(q[sh]);
            let mut plant = Plant::new(&m, &opts, &q, &[0.0; 2]).unwrap();
            let mut geo = GeometryState::new(&m);
            geo.update(&m, plant.q(), plant.qdot(), &[]);
            let forces: Vec<f64> = (0..m.mtcs.len()).map(|j| 50.0 + 37.0 * j as f64).collect();
            plant.clear_loads();
            for (j, f) in forces.iter().enumerate() {
                plant.apply_path_tension(&geo.paths[j], *f);
            }
            let expected: f64 = forces.iter().zip(&geo.mtcs).map(|(f, g)| f * g.lever_arms[el]).sum();
            let inertia = plant.hinge(el).unwrap().inertia;
            // rapier's own joint-space inertia agrees with the analytic one.
            let rapier_inertia = 1.0 / plant.rapier_inverse_inertia(el).unwrap();
            assert!((rapier_inertia / inertia - 1.0).abs() < 1e-9, "inertia {inertia} vs rapier {rapier_inertia}");
            plant.step();
            let seen = inertia * plant.qdot()[el] / plant.dt();
            let rel = (seen - expected).abs() / expected.abs();
            println!("shoulder {sh_deg:4.0}° elbow {el_deg:5.1}°: Q = {seen:10.6} N m, Σ rF = {expected:10.6} N m, rel {rel:.2e}");
            worst = worst.max(rel);
        }
    }
    assert_eq!(n, 20);
    assert!(worst <= 1e-6, "worst relative difference {worst}");
}

#[test]
fn free_swing_matches_exact_joint_space_equation() {
    // Elbow released from rest at 30° with the shoulder locked at 0 and gravity
    // on (no stops: the exact equation has none). Reference: RK4 with
    // h = 10 µs of I·q̈ = τ_g(q), I the arm26 forearm inertia about the elbow
    // axis. rapier: dt = 0.25 ms, 1 substep (symplectic Euler, h = 0.25 ms).
    let m = arm26();
    let (sh, el) = (m.coordinate_index("r_shoulder_elev").unwrap(), m.coordinate_index("r_elbow_flex").unwrap());
    let mut opts = PlantOptions::new(&m);
    opts.dt = 0.25e-3;
    opts.substeps = 1;
    opts.stops = None;
    opts.locked[sh] = Some(0.0);
    let mut q = m.default_pose();
    q[el] = 30f64.to_radians();
    let mut plant = Plant::new(&m, &opts, &q, &[0.0, 0.0]).unwrap();
    let hinge = plant.hinge(el).unwrap();
    println!("forearm inertia about the elbow axis: {:.6} kg m², mass {:.6} kg", hinge.inertia, hinge.mass);
    let mut reference = Vec::new();
    hinge.integrate_rk4(q[el], 0.0, 1.0, 1e-5, |t, q, w| reference.push((t, q, w)));
    let energy = |q: f64, w: f64| 0.5 * hinge.inertia * w * w + hinge.potential(q);
    let e0 = energy(q[el], 0.0);
    let scale = hinge.mass * hinge.gravity.norm() * (hinge.com(0.0) - hinge.origin).norm();
    let (mut worst, mut drift): (f64, f64) = (0.0, 0.0);
    for k in 1..=4000 {
        plant.clear_loads();
        plant.step();
        let (qs, ws) = (plant.q()[el], plant.qdot()[el]);
        let (_, qr, _) = reference[k * 25];
        worst = worst.max((qs - qr).abs());
        drift = drift.max((energy(qs, ws) - e0).abs() / scale);
    }
    println!("free swing 1 s: max |Δq| = {:.4}°, max |ΔE|/(m g d) = {:.2e}", worst.to_degrees(), drift);
    assert!(worst.to_degrees() <= 0.05, "max |Δq| {}°", worst.to_degrees());
    // Symplectic Euler keeps the energy error bounded, O(h).
    assert!(drift < 2e-3, "energy drift {drift}");
}

/// Issue 11 item 4: an inertia no body can have is refused, naming the link
/// and the field. Expected: the principal moments of a rigid body are ≥ 0 and
/// each is at most the sum of the other two (I₁ = ∫(y² + z²) dm ≤ I₂ + I₃).
#[test]
fn impossible_inertia_is_refused_with_the_link_named() {
    let urdf = std::fs::read_to_string(root("models/arm26/arm26.urdf")).unwrap();
    let toml = std::fs::read_to_string(root("models/arm26/model.toml")).unwrap();
    let assets = root("assets/arm26");
    let good = r#"<inertia ixx="0.01481" ixy="0" ixz="0" iyy="0.004551" iyz="0" izz="0.013193"/>"#;
    assert!(urdf.contains(good));
    for (bad, why) in [
        (r#"<inertia ixx="0.05" ixy="0" ixz="0" iyy="0.004551" iyz="0" izz="0.013193"/>"#, "triangle inequality"),
        (r#"<inertia ixx="0.01481" ixy="0.02" ixz="0" iyy="0.004551" iyz="0" izz="0.013193"/>"#, "indefinite"),
    ] {
        let dir = std::env::temp_dir().join(format!("brachium-inertia-{}-{}", std::process::id(), why.replace(' ', "_")));
        std::fs::create_dir_all(&dir).unwrap();
        let text = urdf.replace(good, bad).replace("../../assets/arm26", assets.to_str().unwrap());
        std::fs::write(dir.join("arm26.urdf"), text).unwrap();
        std::fs::write(dir.join("model.toml"), &toml).unwrap();
        let err = Model::load(&dir).err().map(|e| e.to_string()).unwrap_or_default();
        std::fs::remove_dir_all(&dir).ok();
        println!("{why}: {err}");
        assert!(err.contains("arm26.urdf") && err.contains("inertia") && err.contains("principal moments"), "{why}: {err}");
    }
}
