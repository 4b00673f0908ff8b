//! The URDF side of an import: a link per body (inertia moved into the link
//! frame), a joint per OpenSim joint, the coordinates, and the meshes to
//! convert.

use std::path::Path;

use super::bodies::BodyData;
use super::{MeshJob, Skeleton};
use crate::model::file::CoordinateFile;
use crate::model::urdf as murdf;

/// What the URDF side produced.
pub(super) struct RobotParts {
    pub robot: urdf_rs::Robot,
    pub meshes: Vec<(String, MeshJob, nalgebra::Isometry3<f64>, [f64; 3])>,
    pub coordinates: Vec<CoordinateFile>,
}

/// Build the URDF robot named `name`; meshes are searched in `mesh_dirs`, the
/// ones not found are noted in `warnings`.
pub(super) fn build(name: &str, sk: &Skeleton, path: &Path, mesh_dirs: &[std::path::PathBuf], source_name: &str, warnings: &mut Vec<String>) -> RobotParts {
    let mut robot = urdf_rs::Robot { name: name.to_string(), version: None, links: Vec::new(), joints: Vec::new(), materials: Vec::new() };
    let mut meshes = Vec::new();
    for (bi, b) in sk.bodies.data.iter().enumerate() {
        let lb = sk.link_from_body[bi];
        robot.links.push(link(b, &lb));
        let mut missing: Vec<(String, u32)> = Vec::new();
        for (mesh, scale, line) in &b.meshes {
            match mesh_dirs.iter().map(|d| d.join(mesh)).find(|p| p.is_file()) {
                None => missing.push((mesh.clone(), *line)),
                Some(src) => {
                    let stem = Path::new(mesh).file_stem().and_then(|s| s.to_str()).unwrap_or("mesh");
                    meshes.push((b.name.clone(), MeshJob { source: src, obj_name: format!("{stem}.obj") }, lb, *scale));
                }
            }
        }
        if let Some((_, first)) = missing.first() {
            let osim_dir = path.parent().unwrap_or(Path::new("."));
            warnings.push(format!(
                "{source_name}:{first}: {} mesh file(s) of body `{}` were not found (searched {}) and are left out of the URDF: {}",
                missing.len(),
                b.name,
                mesh_dirs
                    .iter()
                    .map(|d| match crate::safe_write::relative_path(osim_dir, d).as_str() {
                        "" => "the model's folder".to_string(),
                        r => format!("{r}/"),
                    })
                    .collect::<Vec<_>>()
                    .join(", "),
                missing.iter().map(|(m, _)| m.as_str()).collect::<Vec<_>>().join(", ")
            ));
        }
    }
    let mut coordinates = Vec::new();
    for j in &sk.joints.list {
        let origin = sk.link_from_body[j.parent.body] * j.parent.in_body;
        let (joint_type, axis, limit) = match &j.axis {
            None => (urdf_rs::JointType::Fixed, [1.0, 0.0, 0.0], urdf_rs::JointLimit::default()),
            Some((a, c)) => {
                coordinates.push(CoordinateFile { name: c.name.clone(), joint: j.name.clone(), default_value: c.default_value, locked: c.locked });
                (urdf_rs::JointType::Revolute, [a.x, a.y, a.z], urdf_rs::JointLimit { lower: c.range[0], upper: c.range[1], effort: 0.0, velocity: 0.0, ..Default::default() })
            }
        };
        robot.joints.push(urdf_rs::Joint {
            name: j.name.clone(),
            joint_type,
            origin: murdf::isometry_to_pose(&origin),
            parent: urdf_rs::LinkName { link: sk.bodies.data[j.parent.body].name.clone() },
            child: urdf_rs::LinkName { link: sk.bodies.data[j.child.body].name.clone() },
            axis: urdf_rs::Axis { xyz: urdf_rs::Vec3(axis) },
            limit,
            calibration: None,
            dynamics: None,
            mimic: None,
            safety_controller: None,
        });
    }
    RobotParts { robot, meshes, coordinates }
}

/// A body as a URDF link whose frame is `link_from_body` applied to the body frame.
fn link(b: &BodyData, link_from_body: &nalgebra::Isometry3<f64>) -> urdf_rs::Link {
    let r = link_from_body.rotation.to_rotation_matrix();
    let inertia = r.matrix() * b.inertia * r.matrix().transpose();
    let com = link_from_body * nalgebra::Point3::from(b.com);
    urdf_rs::Link {
        name: b.name.clone(),
        inertial: urdf_rs::Inertial {
            origin: urdf_rs::Pose { xyz: urdf_rs::Vec3([com.x, com.y, com.z]), rpy: urdf_rs::Vec3([0.0; 3]) },
            mass: urdf_rs::Mass { value: b.mass },
            inertia: urdf_rs::Inertia { ixx: inertia[(0, 0)], ixy: inertia[(0, 1)], ixz: inertia[(0, 2)], iyy: inertia[(1, 1)], iyz: inertia[(1, 2)], izz: inertia[(2, 2)] },
        },
        visual: Vec::new(),
        collision: Vec::new(),
    }
}
