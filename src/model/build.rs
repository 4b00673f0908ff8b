//! From a parsed model file to the model's runtime form: coordinates from
//! the URDF's revolute joints, and every name the file uses (links,
//! coordinates, wrap objects) resolved to an index, with the error naming
//! the file, the field and the fix.

use std::collections::HashMap;
use std::path::Path;

use nalgebra::Vector3;

use super::file::{self, ModelFile, MtcFile};
use super::{Coordinate, Joint, JointKind, Link, Mtc, PathDef, PathPoint, PathWrap, PointCondition, Quadrant, WrapMethod, WrapObject, isometry_xyz};
use crate::error::{Error, Result};

/// One coordinate per revolute joint, named by the model file where it says
/// so; the joints get their coordinate index. Every `[[coordinates]]` entry
/// must name a revolute joint and a default inside its range.
pub(super) fn coordinates(file: &ModelFile, robot: &urdf_rs::Robot, joints: &mut [Joint], joint_index: &HashMap<String, usize>, urdf_path: &Path, file_label: &str) -> Result<Vec<Coordinate>> {
    let mut coordinates = Vec::new();
    for j in &robot.joints {
        if !matches!(j.joint_type, urdf_rs::JointType::Revolute | urdf_rs::JointType::Continuous) {
            continue;
        }
        let settings = file.coordinates.iter().find(|c| c.joint == j.name);
        let name = settings.map(|c| c.name.clone()).unwrap_or_else(|| j.name.clone());
        let range = if matches!(j.joint_type, urdf_rs::JointType::Continuous) { [f64::NEG_INFINITY, f64::INFINITY] } else { [j.limit.lower, j.limit.upper] };
        let jdx = joint_index[&j.name];
        let cidx = coordinates.len();
        if let JointKind::Revolute { coordinate, .. } = &mut joints[jdx].kind {
            *coordinate = cidx;
        }
        coordinates.push(Coordinate { name, joint: jdx, range, default_value: settings.map(|c| c.default_value).unwrap_or(0.0), locked: settings.map(|c| c.locked).unwrap_or(false) });
    }
    for c in &file.coordinates {
        if !joint_index.contains_key(&c.joint) {
            return Err(Error::invalid(file_label, format!("coordinates[{}].joint", c.name), format!("no joint `{}` in {}", c.joint, urdf_path.display()), "name a revolute joint of the URDF"));
        }
        match coordinates.iter().find(|k| k.name == c.name) {
            Some(k) if (c.default_value < k.range[0] - 1e-12) || (c.default_value > k.range[1] + 1e-12) => {
                return Err(Error::invalid(
                    file_label,
                    format!("coordinates[{}].default_value", c.name),
                    format!("{} rad lies outside the joint range [{}, {}]", c.default_value, k.range[0], k.range[1]),
                    "choose a default inside the URDF limits",
                ));
            }
            Some(_) => {}
            None => return Err(Error::invalid(file_label, format!("coordinates[{}]", c.name), format!("joint `{}` is not revolute", c.joint), "coordinates can only name revolute joints")),
        }
    }
    Ok(coordinates)
}

/// The names a model file may use, for resolving and checking its entries.
pub(super) struct Names<'a> {
    file_label: &'a str,
    urdf_path: &'a Path,
    links: &'a [Link],
    link_index: HashMap<String, usize>,
    coord_index: HashMap<String, usize>,
}

/// A path point this far from its link's origin (m) is not on a human arm.
pub const MAX_POINT_DISTANCE_M: f64 = 1.0;

impl<'a> Names<'a> {
    /// The links and coordinates of the model being built.
    pub fn new(file_label: &'a str, urdf_path: &'a Path, links: &'a [Link], coordinates: &[Coordinate]) -> Self {
        Names {
            file_label,
            urdf_path,
            links,
            link_index: links.iter().enumerate().map(|(i, l)| (l.name.clone(), i)).collect(),
            coord_index: coordinates.iter().enumerate().map(|(i, c)| (c.name.clone(), i)).collect(),
        }
    }

    fn invalid(&self, field: String, problem: impl Into<String>, fix: impl Into<String>) -> Error {
        Error::invalid(self.file_label, field, problem, fix)
    }

    /// A link by name (`field` names the entry in errors).
    pub fn link(&self, name: &str, field: String) -> Result<usize> {
        self.link_index.get(name).copied().ok_or_else(|| {
            self.invalid(field, format!("no link `{name}` in {}", self.urdf_path.display()), format!("use one of: {}", self.links.iter().map(|l| l.name.as_str()).collect::<Vec<_>>().join(", ")))
        })
    }

    /// A `[[wrap_objects]]` entry: positive dimensions, finite pose, a known quadrant.
    pub fn wrap_object(&self, w: &file::WrapObjectFile) -> Result<WrapObject> {
        let body = self.link(&w.body, format!("wrap_objects[{}].body", w.name))?;
        let shape = w.shape;
        if !shape.is_valid() || !w.translation.iter().chain(w.xyz_body_rotation.iter()).all(|v| v.is_finite()) {
            return Err(self.invalid(format!("wrap_objects[{}].shape", w.name), "dimensions must lie within 0.1 mm–1 m and the pose be finite", "give radii and lengths in metres"));
        }
        let quadrant =
            Quadrant::parse(&w.quadrant).ok_or_else(|| self.invalid(format!("wrap_objects[{}].quadrant", w.name), format!("unknown quadrant `{}`", w.quadrant), "use all, x, -x, y, -y, z or -z"))?;
        Ok(WrapObject { name: w.name.clone(), body, shape, pose: isometry_xyz(w.translation, w.xyz_body_rotation), quadrant, active: w.active })
    }

    /// An `[[mtcs]]` entry: Hill parameters and activation checked, path and wraps resolved.
    pub fn mtc(&self, m: &MtcFile, file: &ModelFile, wrap_objects: &[WrapObject]) -> Result<Mtc> {
        let hill = m.hill();
        hill.validate(self.file_label, &format!("mtcs[{}]", m.name))?;
        super::params::check_blocks(&m.contraction_params(), &m.thelen2003, &m.millard2012, self.file_label, &format!("mtcs[{}]", m.name))?;
        if let Some(e) = &m.effects {
            super::params::check_numbers(e, self.file_label, &format!("mtcs[{}].effects", m.name))?;
        }
        m.activation.validate(self.file_label, &format!("mtcs[{}].activation", m.name))?;
        let points = self.path_points(m)?;
        let wraps = self.path_wraps(m, wrap_objects)?;
        Ok(Mtc {
            name: m.name.clone(),
            groups: m.groups.clone(),
            contraction: m.contraction.unwrap_or(file.default_contraction),
            hill,
            thelen2003: m.thelen2003.unwrap_or_default(),
            millard2012: m.millard2012,
            contraction_params: m.contraction_params(),
            activation_model: m.activation_dynamics.unwrap_or_default(),
            effects: m.effects.or(file.effects).unwrap_or_default(),
            activation: m.activation,
            path: PathDef { points, wraps },
        })
    }

    /// An MTC's path points (at least two of them unconditional).
    fn path_points(&self, m: &MtcFile) -> Result<Vec<PathPoint>> {
        let field = |f: &str| format!("mtcs[{}].{f}", m.name);
        if m.path.len() < 2 {
            return Err(self.invalid(field("path"), "a path needs at least two points", "give an origin and an insertion"));
        }
        let mut points = Vec::new();
        for p in &m.path {
            let body = self.link(&p.body, field(&format!("path[{}].body", p.name)))?;
            if !p.location.iter().all(|v| v.is_finite()) {
                return Err(self.invalid(field(&format!("path[{}].location", p.name)), "not finite", "give finite coordinates in metres"));
            }
            let distance = Vector3::from(p.location).norm();
            if distance >= MAX_POINT_DISTANCE_M {
                return Err(self.invalid(
                    field(&format!("path[{}].location", p.name)),
                    format!("{distance:.3} m from the origin of link `{}`", p.body),
                    "give the point in metres in its link's frame (no arm segment is a metre long; millimetres divide by 1000)",
                ));
            }
            let condition = match &p.conditional {
                None => None,
                Some(c) => {
                    let coordinate = *self
                        .coord_index
                        .get(&c.coordinate)
                        .ok_or_else(|| self.invalid(field(&format!("path[{}].conditional.coordinate", p.name)), format!("no coordinate `{}`", c.coordinate), "name a coordinate of the model"))?;
                    if !(c.range[0] <= c.range[1]) {
                        return Err(self.invalid(field(&format!("path[{}].conditional.range", p.name)), "min exceeds max", "give [min, max] in radians"));
                    }
                    Some(PointCondition { coordinate, range: c.range })
                }
            };
            points.push(PathPoint { name: p.name.clone(), body, location: Vector3::from(p.location), condition });
        }
        if points.iter().filter(|p| p.condition.is_none()).count() < 2 {
            return Err(self.invalid(field("path"), "a path needs at least two unconditional points", "make the origin and insertion fixed points"));
        }
        Ok(points)
    }

    /// An MTC's wraps over the model's wrap objects.
    fn path_wraps(&self, m: &MtcFile, wrap_objects: &[WrapObject]) -> Result<Vec<PathWrap>> {
        let field = |f: &str| format!("mtcs[{}].{f}", m.name);
        let mut wraps = Vec::new();
        for w in &m.wraps {
            let object = wrap_objects
                .iter()
                .position(|o| o.name == w.object)
                .ok_or_else(|| self.invalid(field(&format!("wraps[{}].object", w.object)), format!("no wrap object `{}`", w.object), "define it under [[wrap_objects]]"))?;
            let method =
                WrapMethod::parse(&w.method).ok_or_else(|| self.invalid(field(&format!("wraps[{}].method", w.object)), format!("unknown method `{}`", w.method), "use hybrid, midpoint or axial"))?;
            let n = m.path.len() as i32;
            let [a, b] = w.range;
            let ok = |i: i32| i == -1 || (1..=n).contains(&i);
            if !(ok(a) && ok(b) && (a == -1 || b == -1 || a <= b)) {
                return Err(self.invalid(
                    field(&format!("wraps[{}].range", w.object)),
                    format!("[{a}, {b}] for a path of {n} points"),
                    format!("give 1-based path point numbers within 1–{n}, first ≤ last, or -1 for the path's end (OpenSim's range)"),
                ));
            }
            wraps.push(PathWrap { object, method, range: w.range });
        }
        Ok(wraps)
    }
}
