//! What OpenSim attaches to bodies besides mass: wrap objects and markers.

use nalgebra::Isometry3;
use roxmltree::Node;

use super::Skeleton;
use super::xml::Ctx;
use crate::error::Result;
use crate::model::file::{MarkerFile, WrapObjectFile, WrapShape};
use crate::model::{Quadrant, body_fixed_xyz_angles, isometry_xyz};

/// The wrap objects of every body's `<WrapObjectSet>`, posed in the link frames.
pub(super) fn read_wrap_objects(ctx: &Ctx, sk: &Skeleton) -> Result<Vec<WrapObjectFile>> {
    let mut wrap_objects = Vec::new();
    for (k, b) in sk.bodies.nodes.iter().enumerate() {
        let Some(ws) = ctx.child(*b, "WrapObjectSet") else { continue };
        for w in ctx.objects(ws) {
            wrap_objects.push(read_wrap_object(ctx, w, &sk.bodies.data[k].name, &sk.link_from_body[k])?);
        }
    }
    Ok(wrap_objects)
}

fn read_wrap_object<'a>(ctx: &Ctx<'a>, w: Node<'a, 'a>, body: &str, link_from_body: &Isometry3<f64>) -> Result<WrapObjectFile> {
    let name = w.attribute("name").unwrap_or("").to_string();
    let shape = match w.tag_name().name() {
        "WrapCylinder" => WrapShape::Cylinder { radius: ctx.f64_req(w, "radius")?, length: ctx.f64_req(w, "length")? },
        "WrapSphere" => WrapShape::Sphere { radius: ctx.f64_req(w, "radius")? },
        "WrapEllipsoid" => WrapShape::Ellipsoid { radii: ctx.vec3_or(w, "dimensions", [-1.0; 3])?.into() },
        other => return Err(ctx.err(w, format!("{other} is not supported (supported: WrapCylinder, WrapSphere, WrapEllipsoid)"))),
    };
    if !shape.is_valid() {
        return Err(ctx.err(w, "wrap object dimensions must be positive"));
    }
    let (translation, rotation) = (ctx.vec3_or(w, "translation", [0.0; 3])?, ctx.vec3_or(w, "xyz_body_rotation", [0.0; 3])?);
    let (translation, xyz_body_rotation) = if *link_from_body == Isometry3::identity() {
        (translation, rotation)
    } else {
        let pose = link_from_body * isometry_xyz(translation, rotation);
        let t = pose.translation.vector;
        ([t.x, t.y, t.z], body_fixed_xyz_angles(&pose.rotation.to_rotation_matrix()))
    };
    let quadrant = ctx.text(w, "quadrant").unwrap_or_else(|| "all".into());
    if Quadrant::parse(&quadrant).is_none() {
        return Err(ctx.err(w, format!("unknown quadrant `{quadrant}`")));
    }
    Ok(WrapObjectFile { name, body: body.to_string(), shape, translation, xyz_body_rotation, quadrant, active: ctx.bool_or(w, "active", true)? })
}

/// The `<MarkerSet>`.
pub(super) fn read_markers<'a>(ctx: &Ctx<'a>, m: Node<'a, 'a>, sk: &Skeleton) -> Result<Vec<MarkerFile>> {
    let mut markers = Vec::new();
    let Some(ms) = ctx.child(m, "MarkerSet") else { return Ok(markers) };
    for mk in ctx.objects(ms) {
        if !mk.has_tag_name("Marker") {
            return Err(ctx.err(mk, "expected <Marker>"));
        }
        let frame = ctx.text(mk, "socket_parent_frame").ok_or_else(|| ctx.err(mk, "missing <socket_parent_frame>"))?;
        let (body, location) = sk.locate(ctx, &frame, ctx.vec3_or(mk, "location", [0.0; 3])?, mk)?;
        markers.push(MarkerFile { name: mk.attribute("name").unwrap_or("").to_string(), body, location });
    }
    Ok(markers)
}
