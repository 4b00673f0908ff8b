//! Bodies of an OpenSim model (mass, centre of mass, inertia, meshes, offset
//! frames) and the resolution of OpenSim frame paths to a body and a pose.

use std::collections::HashMap;

use nalgebra::{Isometry3, Matrix3, Vector3};
use roxmltree::Node;

use super::xml::Ctx;
use crate::error::Result;

/// A frame resolved to a body and the frame's pose in the body.
#[derive(Debug, Clone, Copy)]
pub(super) struct FrameRef {
    pub body: usize,
    pub in_body: Isometry3<f64>,
}

/// One body as OpenSim gives it (body frame, inertia about the centre of mass).
pub(super) struct BodyData {
    pub name: String,
    pub mass: f64,
    pub com: Vector3<f64>,
    pub inertia: Matrix3<f64>,
    /// Mesh file, scale factors, line in the file.
    pub meshes: Vec<(String, [f64; 3], u32)>,
    /// Named offset frames owned by the body (`components`).
    pub frames: HashMap<String, Isometry3<f64>>,
}

/// A joint's own offset frames: name → (socket_parent, pose in the parent).
pub(super) type JointFrames = HashMap<String, (String, Isometry3<f64>)>;

/// The bodies, ground first, with their XML elements.
pub(super) struct Bodies<'a> {
    pub data: Vec<BodyData>,
    pub nodes: Vec<Node<'a, 'a>>,
    pub ground_name: String,
    pub index: HashMap<String, usize>,
}

/// Read `<Ground>` and the `<BodySet>`; display geometry other than meshes is noted in `warnings`.
pub(super) fn read_bodies<'a>(ctx: &Ctx<'a>, m: Node<'a, 'a>, source_name: &str, warnings: &mut Vec<String>) -> Result<Bodies<'a>> {
    let ground = ctx.child(m, "Ground").ok_or_else(|| ctx.err(m, "no <Ground>"))?;
    let ground_name = ground.attribute("name").unwrap_or("ground").to_string();
    let mut nodes = vec![ground];
    if let Some(bs) = ctx.child(m, "BodySet") {
        for b in ctx.objects(bs) {
            if !b.has_tag_name("Body") {
                return Err(ctx.err(b, "only <Body> is supported in the BodySet"));
            }
            nodes.push(b);
        }
    }
    let data = nodes.iter().enumerate().map(|(k, b)| read_body(ctx, *b, k == 0, source_name, warnings)).collect::<Result<Vec<_>>>()?;
    let index = data.iter().enumerate().map(|(i, b)| (b.name.clone(), i)).collect();
    Ok(Bodies { data, nodes, ground_name, index })
}

/// One body (`is_ground`: massless, no inertia).
fn read_body<'a>(ctx: &Ctx<'a>, b: Node<'a, 'a>, is_ground: bool, source_name: &str, warnings: &mut Vec<String>) -> Result<BodyData> {
    let name = b.attribute("name").ok_or_else(|| ctx.err(b, "body without a name"))?.to_string();
    let (mass, com, inertia) = if is_ground {
        (0.0, Vector3::zeros(), Matrix3::zeros())
    } else {
        let mass = ctx.f64_or(b, "mass", 0.0)?;
        if mass < 0.0 {
            return Err(ctx.err(b, "negative mass"));
        }
        let com = Vector3::from(ctx.vec3_or(b, "mass_center", [0.0; 3])?);
        let i = ctx.numbers(b, "inertia")?.unwrap_or(vec![0.0; 6]);
        if i.len() != 6 {
            return Err(ctx.err(ctx.child(b, "inertia").unwrap(), "inertia needs six numbers [Ixx Iyy Izz Ixy Ixz Iyz]"));
        }
        let inertia = Matrix3::new(i[0], i[3], i[4], i[3], i[1], i[5], i[4], i[5], i[2]);
        (mass, com, inertia)
    };
    let mut meshes = Vec::new();
    for c in b.children().filter(|c| c.is_element()) {
        match c.tag_name().name() {
            "mass" | "mass_center" | "inertia" | "FrameGeometry" | "WrapObjectSet" | "components" | "Joint" | "VisibleObject" => {}
            "attached_geometry" => {
                for g in c.children().filter(|g| g.is_element()) {
                    if g.has_tag_name("Mesh") {
                        let f = ctx.text(g, "mesh_file").unwrap_or_default();
                        let s = ctx.vec3_or(g, "scale_factors", [1.0; 3])?;
                        meshes.push((f, s, ctx.line(g)));
                    } else {
                        warnings.push(format!("{}:{}: <{}> display geometry on body `{name}` is not carried over (only meshes are)", source_name, ctx.line(g), g.tag_name().name()));
                    }
                }
            }
            other => return Err(ctx.err(c, format!("unsupported element <{other}> in a body"))),
        }
    }
    let mut frames = HashMap::new();
    if let Some(comps) = ctx.child(b, "components") {
        for c in comps.children().filter(|c| c.is_element()) {
            if !c.has_tag_name("PhysicalOffsetFrame") {
                return Err(ctx.err(c, "only PhysicalOffsetFrame components are supported in a body"));
            }
            let (fname, parent, pose) = ctx.offset_frame(c)?;
            if parent != ".." && !parent.ends_with(&format!("/{name}")) {
                return Err(ctx.err(c, "body offset frames must be offset from their own body (socket_parent `..`)"));
            }
            frames.insert(fname, pose);
        }
    }
    Ok(BodyData { name, mass, com, inertia, meshes, frames })
}

impl Bodies<'_> {
    /// Whether a one-part path names the ground.
    fn is_ground(&self, part: &str) -> bool {
        part == self.ground_name || part == "ground"
    }

    /// Resolve a frame path (`/ground`, `/bodyset/B`, `/bodyset/B/F`, or a
    /// name among `joint_frames` or the bodies) to (body, pose in body).
    pub fn resolve(&self, p: &str, joint_frames: &JointFrames) -> Option<FrameRef> {
        let parts: Vec<&str> = p.trim().trim_start_matches('/').split('/').filter(|s| !s.is_empty()).collect();
        let body = |b: &str| self.index.get(b).copied();
        match parts.as_slice() {
            [g] if self.is_ground(g) => Some(FrameRef { body: 0, in_body: Isometry3::identity() }),
            ["bodyset", b] => body(b).map(|i| FrameRef { body: i, in_body: Isometry3::identity() }),
            ["bodyset", b, f] | ["bodyset", b, "components", f] => body(b).and_then(|i| self.data[i].frames.get(*f).map(|pose| FrameRef { body: i, in_body: *pose })),
            [name] => match joint_frames.get(*name) {
                Some((parent, pose)) => {
                    let parts: Vec<&str> = parent.trim_start_matches('/').split('/').collect();
                    let b = match parts.as_slice() {
                        ["bodyset", b] => body(b),
                        [g] if self.is_ground(g) => Some(0),
                        _ => None,
                    }?;
                    Some(FrameRef { body: b, in_body: *pose })
                }
                None => body(name).map(|i| FrameRef { body: i, in_body: Isometry3::identity() }),
            },
            _ => None,
        }
    }
}
