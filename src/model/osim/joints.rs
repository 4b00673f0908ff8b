//! Joints of an OpenSim model: WeldJoint, PinJoint and CustomJoint with one
//! rotational coordinate, their offset frames and coordinates, and the check
//! that the joints make a tree.

use std::collections::HashMap;

use nalgebra::{Isometry3, Vector3};
use roxmltree::Node;

use super::bodies::{Bodies, FrameRef, JointFrames};
use super::xml::Ctx;
use crate::error::{Error, Result};

/// A joint: its parent and child frames and, unless welded, its axis (in the
/// child frame) and coordinate.
pub(super) struct JointData {
    pub name: String,
    pub parent: FrameRef,
    pub child: FrameRef,
    pub axis: Option<(Vector3<f64>, CoordData)>,
}

/// A rotational coordinate.
#[derive(Clone)]
pub(super) struct CoordData {
    pub name: String,
    pub default_value: f64,
    pub range: [f64; 2],
    pub locked: bool,
}

/// The joints and each joint's own offset frames (by joint name).
pub(super) struct Joints {
    pub list: Vec<JointData>,
    pub frames: HashMap<String, JointFrames>,
}

/// Read the `<JointSet>`.
pub(super) fn read_joints<'a>(ctx: &Ctx<'a>, m: Node<'a, 'a>, bodies: &Bodies) -> Result<Joints> {
    let mut joints = Joints { list: Vec::new(), frames: HashMap::new() };
    let Some(js) = ctx.child(m, "JointSet") else { return Ok(joints) };
    for j in ctx.objects(js) {
        let (joint, frames) = read_joint(ctx, j, bodies)?;
        joints.frames.insert(joint.name.clone(), frames);
        joints.list.push(joint);
    }
    Ok(joints)
}

fn read_joint<'a>(ctx: &Ctx<'a>, j: Node<'a, 'a>, bodies: &Bodies) -> Result<(JointData, JointFrames)> {
    let jname = j.attribute("name").unwrap_or("").to_string();
    let kind = j.tag_name().name();
    if !matches!(kind, "WeldJoint" | "PinJoint" | "CustomJoint") {
        return Err(ctx.err(j, format!("{kind} is not supported (supported: WeldJoint, PinJoint, CustomJoint with one rotational coordinate)")));
    }
    let mut jframes = JointFrames::new();
    if let Some(fr) = ctx.child(j, "frames") {
        for f in fr.children().filter(|c| c.is_element()) {
            if !f.has_tag_name("PhysicalOffsetFrame") {
                return Err(ctx.err(f, "only PhysicalOffsetFrame is supported in joint frames"));
            }
            let (name, parent, pose) = ctx.offset_frame(f)?;
            jframes.insert(name, (parent, pose));
        }
    }
    let pf = ctx.text(j, "socket_parent_frame").ok_or_else(|| ctx.err(j, "missing <socket_parent_frame>"))?;
    let cf = ctx.text(j, "socket_child_frame").ok_or_else(|| ctx.err(j, "missing <socket_child_frame>"))?;
    let parent = bodies.resolve(&pf, &jframes).ok_or_else(|| ctx.err(j, format!("cannot resolve parent frame `{pf}`")))?;
    let child = bodies.resolve(&cf, &jframes).ok_or_else(|| ctx.err(j, format!("cannot resolve child frame `{cf}`")))?;
    if child.body == 0 {
        return Err(ctx.err(j, "joints whose child is ground are not supported"));
    }
    let coords = read_coordinates(ctx, j)?;
    let axis = match kind {
        "WeldJoint" => {
            if !coords.is_empty() {
                return Err(ctx.err(j, "a WeldJoint cannot have coordinates"));
            }
            None
        }
        "PinJoint" => {
            if coords.len() != 1 {
                return Err(ctx.err(j, "a PinJoint needs exactly one coordinate"));
            }
            Some((Vector3::z(), coords[0].clone()))
        }
        _ => custom_joint_axis(ctx, j, &coords)?,
    };
    for c in j.children().filter(|c| c.is_element()) {
        match c.tag_name().name() {
            "socket_parent_frame" | "socket_child_frame" | "coordinates" | "frames" | "SpatialTransform" | "reverse" => {}
            other => return Err(ctx.err(c, format!("unsupported element <{other}> in a joint"))),
        }
    }
    Ok((JointData { name: jname, parent, child, axis }, jframes))
}

/// A joint's `<coordinates>`: rotational, not prescribed, min ≤ max.
fn read_coordinates<'a>(ctx: &Ctx<'a>, j: Node<'a, 'a>) -> Result<Vec<CoordData>> {
    let mut coords = Vec::new();
    let Some(cs) = ctx.child(j, "coordinates") else { return Ok(coords) };
    for c in cs.children().filter(|c| c.is_element()) {
        if !c.has_tag_name("Coordinate") {
            return Err(ctx.err(c, "expected <Coordinate>"));
        }
        if let Some(pfun) = ctx.child(c, "prescribed_function")
            && pfun.children().any(|x| x.is_element())
            && ctx.bool_or(c, "prescribed", false)?
        {
            return Err(ctx.err(c, "prescribed coordinates are not supported"));
        }
        let range = ctx.numbers(c, "range")?.unwrap_or(vec![-std::f64::consts::PI, std::f64::consts::PI]);
        if range.len() != 2 || !(range[0] <= range[1]) {
            return Err(ctx.err(c, "range must be two numbers, min ≤ max"));
        }
        if let Some(mt) = ctx.text(c, "motion_type")
            && mt != "rotational"
        {
            return Err(ctx.err(c, format!("motion_type `{mt}` is not supported (rotational only)")));
        }
        coords.push(CoordData {
            name: c.attribute("name").unwrap_or("").to_string(),
            default_value: ctx.f64_or(c, "default_value", 0.0)?,
            range: [range[0], range[1]],
            locked: ctx.bool_or(c, "locked", false)?,
        });
    }
    Ok(coords)
}

/// The one coordinate-driven rotation axis of a CustomJoint's
/// `<SpatialTransform>` (LinearFunction 1·q + 0; other axes constant 0).
fn custom_joint_axis<'a>(ctx: &Ctx<'a>, j: Node<'a, 'a>, coords: &[CoordData]) -> Result<Option<(Vector3<f64>, CoordData)>> {
    let st = ctx.child(j, "SpatialTransform").ok_or_else(|| ctx.err(j, "CustomJoint without <SpatialTransform>"))?;
    let mut found: Option<(Vector3<f64>, CoordData)> = None;
    for ta in st.children().filter(|c| c.is_element()) {
        if !ta.has_tag_name("TransformAxis") {
            return Err(ctx.err(ta, "expected <TransformAxis>"));
        }
        let taname = ta.attribute("name").unwrap_or("");
        let cnames = ctx.text(ta, "coordinates").unwrap_or_default();
        let cnames: Vec<&str> = cnames.split_ascii_whitespace().collect();
        let axis = Vector3::from(ctx.vec3_or(ta, "axis", [0.0; 3])?);
        let fun = ta.children().find(|c| c.is_element() && !c.has_tag_name("coordinates") && !c.has_tag_name("axis"));
        if cnames.is_empty() {
            match fun {
                None => {}
                Some(f) if f.has_tag_name("Constant") => {
                    let v = ctx.f64_or(f, "value", 0.0)?;
                    if v != 0.0 {
                        return Err(ctx.err(f, format!("constant {taname} offset {v} is not supported; move it into the joint's offset frames")));
                    }
                }
                Some(f) => return Err(ctx.err(f, format!("{taname} has a {} without a coordinate; only Constant 0 is supported", f.tag_name().name()))),
            }
            continue;
        }
        if cnames.len() > 1 {
            return Err(ctx.err(ta, "coupled coordinates (several coordinates on one axis) are not supported"));
        }
        if !taname.starts_with("rotation") {
            return Err(ctx.err(ta, format!("translational axis `{taname}` driven by a coordinate is not supported")));
        }
        let f = fun.ok_or_else(|| ctx.err(ta, "TransformAxis without a function"))?;
        let linear_ok = f.has_tag_name("LinearFunction") && ctx.numbers(f, "coefficients")?.map(|c| c.len() == 2 && c[0] == 1.0 && c[1] == 0.0).unwrap_or(false);
        if !linear_ok {
            return Err(ctx.err(f, format!("{taname} maps its coordinate through a {}; only LinearFunction 1·q + 0 is supported (coupled or nonlinear joints are not)", f.tag_name().name())));
        }
        if found.is_some() {
            return Err(ctx.err(ta, "more than one coordinate-driven axis; brachium supports one rotational coordinate per CustomJoint"));
        }
        if axis.norm() < 1e-12 {
            return Err(ctx.err(ta, "zero rotation axis"));
        }
        let c = coords.iter().find(|c| c.name == cnames[0]).ok_or_else(|| ctx.err(ta, format!("coordinate `{}` is not one of the joint's coordinates", cnames[0])))?;
        found = Some((axis, c.clone()));
    }
    if found.is_none() && !coords.is_empty() {
        return Err(ctx.err(j, "the joint's coordinate drives no TransformAxis"));
    }
    if coords.len() > 1 {
        return Err(ctx.err(j, "more than one coordinate in a CustomJoint is not supported"));
    }
    Ok(found)
}

/// Check that every non-ground body is the child of exactly one joint, and
/// return each body's link frame from its OpenSim body frame (identity unless
/// the parent joint's child frame is offset from the body).
pub(super) fn link_frames(file: &str, bodies: &Bodies, joints: &[JointData]) -> Result<Vec<Isometry3<f64>>> {
    let mut parent_joint: HashMap<usize, usize> = HashMap::new();
    for (k, j) in joints.iter().enumerate() {
        if parent_joint.insert(j.child.body, k).is_some() {
            return Err(Error::Osim {
                file: file.to_string(),
                line: 0,
                element: format!("JointSet (body {})", bodies.data[j.child.body].name),
                message: "body is the child of two joints (closed chains are not supported)".into(),
            });
        }
    }
    for (k, b) in bodies.data.iter().enumerate().skip(1) {
        if !parent_joint.contains_key(&k) {
            return Err(Error::Osim { file: file.to_string(), line: 0, element: format!("Body name=\"{}\"", b.name), message: "body is not connected to the model by any joint".into() });
        }
    }
    let mut link_from_body = vec![Isometry3::identity(); bodies.data.len()];
    for j in joints {
        link_from_body[j.child.body] = j.child.in_body.inverse();
    }
    Ok(link_from_body)
}
