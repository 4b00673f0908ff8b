//! URDF side of a model: links (mass, centre of mass, inertia, meshes) and
//! joints, read and written with `urdf-rs`.

use std::collections::HashMap;
use std::path::{Path, PathBuf};

use nalgebra::{Isometry3, Matrix3, Rotation3, Translation3, Unit, UnitQuaternion, Vector3};

use super::{Joint, JointKind, Link, Visual};
use crate::error::{Error, Result};

/// Read and parse a URDF file.
pub fn read(path: &Path) -> Result<urdf_rs::Robot> {
    let text = crate::error::read_to_string(path)?;
    urdf_rs::read_from_string(&text).map_err(|e| Error::parse(path.display().to_string(), e))
}

/// Convert a URDF pose to an isometry (rpy: fixed-axis roll, pitch, yaw).
pub fn pose_to_isometry(p: &urdf_rs::Pose) -> Isometry3<f64> {
    let r = Rotation3::from_euler_angles(p.rpy[0], p.rpy[1], p.rpy[2]);
    Isometry3::from_parts(Translation3::new(p.xyz[0], p.xyz[1], p.xyz[2]), UnitQuaternion::from_rotation_matrix(&r))
}

/// A URDF pose checked: finite, and within [`MAX_OFFSET_M`] of its frame's
/// origin (no offset on a human arm is metres long), `what` naming it.
fn checked_pose(p: &urdf_rs::Pose, file: &str, what: String) -> Result<Isometry3<f64>> {
    let finite = p.xyz.iter().all(|v| v.is_finite()) && p.rpy.iter().all(|v| v.abs() <= 4.0 * std::f64::consts::PI);
    let offset = Vector3::new(p.xyz[0], p.xyz[1], p.xyz[2]).norm();
    if !finite || offset > MAX_OFFSET_M {
        return Err(Error::invalid(
            file,
            what,
            format!("xyz = {:?}, rpy = {:?}", p.xyz.0, p.rpy.0),
            format!("give finite offsets in metres (within {MAX_OFFSET_M} m) and angles in radians (within ±4π)"),
        ));
    }
    Ok(pose_to_isometry(p))
}

/// Masses a body with mass may have (kg).
pub const MASS_RANGE_KG: [f64; 2] = [1e-3, 500.0];

/// Largest offset of a URDF origin (m).
pub const MAX_OFFSET_M: f64 = 2.0;

/// Convert an isometry to a URDF pose.
pub fn isometry_to_pose(iso: &Isometry3<f64>) -> urdf_rs::Pose {
    let (r, p, y) = iso.rotation.euler_angles();
    let t = iso.translation.vector;
    urdf_rs::Pose { xyz: urdf_rs::Vec3([t.x, t.y, t.z]), rpy: urdf_rs::Vec3([clean(r), clean(p), clean(y)]) }
}

fn clean(v: f64) -> f64 {
    if v.abs() < 1e-15 { 0.0 } else { v }
}

/// Resolve a mesh filename relative to the URDF's directory.
fn resolve_mesh(filename: &str, urdf_path: &Path) -> Result<PathBuf> {
    if filename.starts_with("package://") {
        return Err(Error::invalid(
            urdf_path.display().to_string(),
            format!("mesh filename `{filename}`"),
            "package:// URIs need a ROS package path, which brachium does not resolve",
            "give the mesh path relative to the URDF file",
        ));
    }
    let f = filename.strip_prefix("file://").unwrap_or(filename);
    let p = Path::new(f);
    Ok(if p.is_absolute() { p.to_path_buf() } else { urdf_path.parent().unwrap_or(Path::new(".")).join(p) })
}

/// The links and joints of a URDF in brachium's order.
pub struct KinematicTree {
    /// Links in topological order (root first).
    pub links: Vec<Link>,
    /// Joints, each after its parent's (in the order of their child links).
    pub joints: Vec<Joint>,
    /// Joint name → index into `joints`.
    pub joint_index: HashMap<String, usize>,
}

/// The tree of a parsed URDF: checked (one root, no cycle, supported joint
/// types), links in topological order, joints after their parents.
pub fn links_and_joints(robot: &urdf_rs::Robot, urdf_path: &Path) -> Result<KinematicTree> {
    let file = urdf_path.display().to_string();
    let mut by_name: HashMap<&str, usize> = HashMap::new();
    for (i, l) in robot.links.iter().enumerate() {
        if by_name.insert(l.name.as_str(), i).is_some() {
            return Err(Error::invalid(&file, format!("link `{}`", l.name), "duplicate link name", "give every link a unique name"));
        }
    }
    let parent_of = parent_joints(robot, &by_name, &file)?;
    let order = topological_order(robot, &by_name, &parent_of, &file)?;
    let new_index: HashMap<usize, usize> = order.iter().enumerate().map(|(n, o)| (*o, n)).collect();
    let links = order.iter().map(|&o| convert_link(&robot.links[o], urdf_path, &file)).collect::<Result<Vec<_>>>()?;
    let mut joints = Vec::new();
    let mut joint_index = HashMap::new();
    for &o in order.iter().skip(1) {
        let j = &robot.joints[parent_of[&o]];
        joint_index.insert(j.name.clone(), joints.len());
        joints.push(Joint {
            name: j.name.clone(),
            parent: new_index[&by_name[j.parent.link.as_str()]],
            child: new_index[&o],
            origin: checked_pose(&j.origin, &file, format!("joint `{}` origin", j.name))?,
            kind: joint_kind(j, &file)?,
        });
    }
    Ok(KinematicTree { links, joints, joint_index })
}

/// Child link → the joint that has it as its child, after checking that both
/// ends exist, no link has two parents and every joint type is supported.
fn parent_joints(robot: &urdf_rs::Robot, by_name: &HashMap<&str, usize>, file: &str) -> Result<HashMap<usize, usize>> {
    let mut parent_of: HashMap<usize, usize> = HashMap::new();
    for (ji, j) in robot.joints.iter().enumerate() {
        let field = format!("joint `{}`", j.name);
        let child = *by_name.get(j.child.link.as_str()).ok_or_else(|| Error::invalid(file, field.clone(), format!("child link `{}` does not exist", j.child.link), "add the link or fix the name"))?;
        by_name.get(j.parent.link.as_str()).ok_or_else(|| Error::invalid(file, field.clone(), format!("parent link `{}` does not exist", j.parent.link), "add the link or fix the name"))?;
        if parent_of.insert(child, ji).is_some() {
            return Err(Error::invalid(file, field, format!("link `{}` is the child of two joints", j.child.link), "a URDF must be a tree"));
        }
        match j.joint_type {
            urdf_rs::JointType::Revolute | urdf_rs::JointType::Continuous | urdf_rs::JointType::Fixed => {}
            ref other => return Err(Error::invalid(file, format!("joint `{}` type", j.name), format!("{other:?} joints are not supported"), "use revolute, continuous or fixed joints")),
        }
    }
    Ok(parent_of)
}

/// URDF link indices breadth-first from the single root.
fn topological_order(robot: &urdf_rs::Robot, by_name: &HashMap<&str, usize>, parent_of: &HashMap<usize, usize>, file: &str) -> Result<Vec<usize>> {
    let roots: Vec<usize> = (0..robot.links.len()).filter(|i| !parent_of.contains_key(i)).collect();
    if roots.len() != 1 {
        return Err(Error::invalid(
            file,
            "links",
            format!("expected exactly one root link, found {}: {}", roots.len(), roots.iter().map(|i| robot.links[*i].name.as_str()).collect::<Vec<_>>().join(", ")),
            "connect every link to the tree by a joint",
        ));
    }
    let mut order = vec![roots[0]];
    let mut k = 0;
    while k < order.len() {
        let parent = order[k];
        for j in &robot.joints {
            if by_name[j.parent.link.as_str()] == parent {
                order.push(by_name[j.child.link.as_str()]);
            }
        }
        k += 1;
    }
    if order.len() != robot.links.len() {
        return Err(Error::invalid(file, "joints", "the joints form a cycle", "a URDF must be a tree"));
    }
    Ok(order)
}

/// One URDF link: mass, centre of mass, inertia about it in the link frame, meshes.
fn convert_link(l: &urdf_rs::Link, urdf_path: &Path, file: &str) -> Result<Link> {
    let field = |f: &str| format!("link `{}` {f}", l.name);
    let mass = l.inertial.mass.value;
    if !(mass.is_finite() && mass >= 0.0) {
        return Err(Error::invalid(file, field("mass"), format!("{mass} is not a non-negative number"), "give the mass in kg"));
    }
    // 0 is a massless frame; otherwise a body of a human arm (or a dynamometer attachment) weighs grams to kilograms.
    if mass != 0.0 && !(MASS_RANGE_KG[0]..=MASS_RANGE_KG[1]).contains(&mass) {
        return Err(Error::invalid(
            file,
            field("mass"),
            format!("{mass:e} kg is no body of an arm"),
            format!("give the mass in kg, 0 for a massless frame or within {}–{} kg (the forearm and hand: about 1.5 kg)", MASS_RANGE_KG[0], MASS_RANGE_KG[1]),
        ));
    }
    let i = &l.inertial.inertia;
    let ic = Matrix3::new(i.ixx, i.ixy, i.ixz, i.ixy, i.iyy, i.iyz, i.ixz, i.iyz, i.izz);
    if !ic.iter().all(|v| v.is_finite()) || i.ixx < 0.0 || i.iyy < 0.0 || i.izz < 0.0 {
        return Err(Error::invalid(file, field("inertia"), "inertia must be finite with non-negative diagonal", "give the inertia about the centre of mass in kg m²"));
    }
    // A physical inertia is positive semi-definite and its principal moments obey the
    // triangle inequality I₁ ≤ I₂ + I₃ (each moment is a sum of two of the three second moments).
    let principal = ic.symmetric_eigenvalues();
    let scale = principal.amax().max(f64::MIN_POSITIVE);
    let (lo, sum) = (principal.min(), principal.sum());
    if lo < -1e-9 * scale || principal.iter().any(|p| *p > sum - p + 1e-9 * scale) {
        return Err(Error::invalid(
            file,
            field("inertia"),
            format!("principal moments {:.4e}, {:.4e}, {:.4e} kg m² are not those of a body (negative, or one exceeds the sum of the other two)", principal[0], principal[1], principal[2]),
            "give the inertia tensor about the centre of mass (ixy, ixz, iyz are products of inertia, usually small); check signs and units (kg m²)",
        ));
    }
    let inertial = checked_pose(&l.inertial.origin, file, field("inertial origin"))?;
    let r = inertial.rotation.to_rotation_matrix();
    let inertia = r.matrix() * ic * r.matrix().transpose();
    let mut visuals = Vec::new();
    for v in &l.visual {
        if let urdf_rs::Geometry::Mesh { filename, scale } = &v.geometry {
            visuals.push(Visual {
                mesh: resolve_mesh(filename, urdf_path)?,
                origin: checked_pose(&v.origin, file, field("visual origin"))?,
                scale: match scale.as_ref().map(|s| Vector3::new(s[0], s[1], s[2])) {
                    Some(s) if !s.iter().all(|v| (1e-6..=1e3).contains(&v.abs())) => {
                        return Err(Error::invalid(file, field("visual scale"), format!("{:?}", s.as_slice()), "give non-zero mesh scale factors of ordinary size (1 = metres, −1 mirrors)"));
                    }
                    Some(s) => s,
                    None => Vector3::repeat(1.0),
                },
            });
        }
    }
    Ok(Link { name: l.name.clone(), mass, com: inertial.translation.vector, inertia, visuals })
}

/// A joint's kind: fixed, or revolute about a checked axis (its coordinate is assigned later).
fn joint_kind(j: &urdf_rs::Joint, file: &str) -> Result<JointKind> {
    Ok(match j.joint_type {
        urdf_rs::JointType::Fixed => JointKind::Fixed,
        _ => {
            let a = Vector3::new(j.axis.xyz[0], j.axis.xyz[1], j.axis.xyz[2]);
            if !(a.norm() > 1e-9) || !a.iter().all(|v| v.is_finite()) {
                return Err(Error::invalid(file, format!("joint `{}` axis", j.name), "axis is zero or not finite", "give a non-zero axis xyz"));
            }
            // Two turns either way bound any joint; beyond is a degrees-for-radians or typing mistake.
            let turns = 4.0 * std::f64::consts::PI;
            if matches!(j.joint_type, urdf_rs::JointType::Revolute) && !(j.limit.lower <= j.limit.upper && j.limit.lower >= -turns && j.limit.upper <= turns) {
                return Err(Error::invalid(
                    file,
                    format!("joint `{}` limit", j.name),
                    format!("lower {} rad, upper {} rad", j.limit.lower, j.limit.upper),
                    "give lower ≤ upper in radians, within ±4π",
                ));
            }
            JointKind::Revolute { axis: Unit::new_normalize(a), coordinate: usize::MAX }
        }
    })
}
