//! Additions to an imported model: MTCs, wrap objects and frames taken from
//! another model (e.g. brachioradialis from MoBL-ARMS), stated in a small TOML
//! file with their source, and mapped into the links of the imported model.

use std::collections::HashMap;
use std::path::Path;

use nalgebra::{Isometry3, Point3, Rotation3, Translation3, Unit, UnitQuaternion, Vector3};
use serde::{Deserialize, Serialize};

use super::file::{ModelFile, MtcFile, WrapObjectFile};
use super::{body_fixed_xyz_angles, rotation_body_fixed_xyz};
use crate::error::{Error, Result};

/// Version tag of addition files.
pub const ADDITION_FORMAT: &str = "brachium-addition/1";

/// A frame of the source model that is rigidly fixed to a link of the target
/// model once its coordinate is frozen.
#[derive(Debug, Clone, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct FrozenFrame {
    /// Frame (source body) name, used by the points below.
    pub name: String,
    /// Target-model link the frame is fixed to.
    pub link: String,
    /// Joint location in the link (m).
    pub translation: [f64; 3],
    /// Joint frame orientation (body-fixed X-Y-Z, rad).
    #[serde(default)]
    pub xyz_body_rotation: [f64; 3],
    /// Axis of the frozen coordinate, in the joint frame.
    pub axis: [f64; 3],
    /// Name of the frozen coordinate (documentation).
    pub coordinate: String,
    /// Value the coordinate is frozen at (rad).
    pub angle: f64,
}

/// The addition file.
#[derive(Debug, Clone, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct AdditionFile {
    /// Always [`ADDITION_FORMAT`].
    pub format: String,
    /// Credits and licence lines appended to the model's credits.
    #[serde(default)]
    pub credits: Vec<String>,
    /// Source frames frozen onto target links.
    #[serde(default)]
    pub frames: Vec<FrozenFrame>,
    /// Wrap objects to add (bodies may name frames).
    #[serde(default)]
    pub wrap_objects: Vec<WrapObjectFile>,
    /// MTCs to add (path bodies may name frames).
    #[serde(default)]
    pub mtcs: Vec<MtcFile>,
    /// Group memberships to set: group name → MTC names (existing or added).
    #[serde(default)]
    pub groups: HashMap<String, Vec<String>>,
}

impl FrozenFrame {
    /// Pose of the frame in its link.
    pub fn in_link(&self) -> Isometry3<f64> {
        let joint = Isometry3::from_parts(Translation3::from(Vector3::from(self.translation)), UnitQuaternion::from_rotation_matrix(&rotation_body_fixed_xyz(self.xyz_body_rotation)));
        let axis = Unit::new_normalize(Vector3::from(self.axis));
        joint * UnitQuaternion::from_rotation_matrix(&Rotation3::from_axis_angle(&axis, self.angle))
    }
}

/// Merge an addition file into a model file. Returns notes describing what was mapped.
pub fn apply(model: &mut ModelFile, path: &Path) -> Result<Vec<String>> {
    let label = path.display().to_string();
    let text = crate::error::read_to_string(path)?;
    let add: AdditionFile = toml::from_str(&text).map_err(|e| Error::parse(&label, e))?;
    if add.format != ADDITION_FORMAT {
        return Err(Error::invalid(&label, "format", format!("unknown format `{}`", add.format), format!("set format = \"{ADDITION_FORMAT}\"")));
    }
    let mut notes = Vec::new();
    let links: Vec<String> = {
        let mut v: Vec<String> = model.mtcs.iter().flat_map(|m| m.path.iter().map(|p| p.body.clone())).collect();
        v.extend(model.wrap_objects.iter().map(|w| w.body.clone()));
        v.sort();
        v.dedup();
        v
    };
    let mut frames: HashMap<String, (String, Isometry3<f64>)> = HashMap::new();
    for f in &add.frames {
        if !links.contains(&f.link) {
            return Err(Error::invalid(&label, format!("frames[{}].link", f.name), format!("`{}` is not a link of the model", f.link), format!("use one of {}", links.join(", "))));
        }
        frames.insert(f.name.clone(), (f.link.clone(), f.in_link()));
        notes.push(format!("frame `{}` frozen on `{}` at {} = {} rad", f.name, f.link, f.coordinate, f.angle));
    }
    let map = |body: &str, loc: [f64; 3]| -> (String, [f64; 3]) {
        match frames.get(body) {
            Some((link, x)) => {
                let p = x * Point3::from(loc);
                (link.clone(), [p.x, p.y, p.z])
            }
            None => (body.to_string(), loc),
        }
    };
    for w in &add.wrap_objects {
        let mut w = w.clone();
        if let Some((link, x)) = frames.get(&w.body) {
            let pose = x * Isometry3::from_parts(Translation3::from(Vector3::from(w.translation)), UnitQuaternion::from_rotation_matrix(&rotation_body_fixed_xyz(w.xyz_body_rotation)));
            let t = pose.translation.vector;
            w.translation = [t.x, t.y, t.z];
            w.xyz_body_rotation = body_fixed_xyz_angles(&pose.rotation.to_rotation_matrix());
            w.body = link.clone();
        }
        if model.wrap_objects.iter().any(|o| o.name == w.name) {
            return Err(Error::invalid(&label, format!("wrap_objects[{}]", w.name), "a wrap object of that name already exists", "rename it"));
        }
        notes.push(format!("wrap object `{}` added on `{}`", w.name, w.body));
        model.wrap_objects.push(w);
    }
    for m in &add.mtcs {
        let mut m = m.clone();
        for p in &mut m.path {
            let (b, l) = map(&p.body, p.location);
            p.body = b;
            p.location = l;
        }
        if model.mtcs.iter().any(|o| o.name == m.name) {
            return Err(Error::invalid(&label, format!("mtcs[{}]", m.name), "an MTC of that name already exists", "rename it"));
        }
        notes.push(format!("MTC `{}` added with {} path points", m.name, m.path.len()));
        model.mtcs.push(m);
    }
    let mut groups: Vec<_> = add.groups.iter().collect();
    groups.sort();
    for (g, names) in groups {
        for n in names {
            let m = model.mtcs.iter_mut().find(|m| &m.name == n).ok_or_else(|| Error::invalid(&label, format!("groups.{g}"), format!("no MTC `{n}`"), "name MTCs of the model or of this file"))?;
            if !m.groups.contains(g) {
                m.groups.push(g.clone());
            }
        }
    }
    model.credits.extend(add.credits.iter().cloned());
    Ok(notes)
}
