//! Bone clearance: the smallest distance between the bone meshes of two
//! parts of the model (each a set of links) as one coordinate sweeps its
//! range, by parry3d's triangle-mesh distance queries. A model whose bones
//! interpenetrate inside its joint range has a misplaced joint or mesh; the
//! first contact beyond the range says where bone would stop the joint.
//!
//! brachium's end of range is not a collider: at the elbow, flexion ends on
//! soft tissue (forearm on biceps) and the Biodex's range-of-motion stops,
//! both well before bone meets bone, so the plant keeps its compliant range
//! stops and this query checks the bones instead.

use nalgebra::{Isometry3, Vector3};
use parry3d_f64::math::{Pose, Rot3, Vector};
use parry3d_f64::query;
use parry3d_f64::shape::TriMesh;

use crate::error::{Error, Result};
use crate::geometry::LinkPoses;
use crate::model::{Model, obj};

/// The bone meshes of one link, built in the link's frame.
pub struct LinkMeshes {
    /// Link index.
    pub link: usize,
    /// Meshes (parry3d triangle meshes in link coordinates).
    pub meshes: Vec<TriMesh>,
}

/// Load the visual meshes of `links` (scale and origin applied, link frame).
fn link_meshes(model: &Model, links: &[usize]) -> Result<Vec<LinkMeshes>> {
    let mut out = Vec::new();
    for &l in links {
        let link = model.links.get(l).ok_or_else(|| Error::invalid("clearance", "link", format!("index {l}"), "give links of the model"))?;
        let mut meshes = Vec::new();
        for v in &link.visuals {
            let m = obj::read(&v.mesh)?;
            let vertices: Vec<Vector> = m
                .vertices
                .iter()
                .map(|p| {
                    let s = v.origin.transform_point(&p.component_mul(&v.scale).into());
                    Vector::new(s.x, s.y, s.z)
                })
                .collect();
            let mesh = TriMesh::new(vertices, m.triangles).map_err(|e| Error::parse(v.mesh.display().to_string(), format!("not a usable triangle mesh: {e}")))?;
            meshes.push(mesh);
        }
        out.push(LinkMeshes { link: l, meshes });
    }
    Ok(out)
}

fn pose(iso: &Isometry3<f64>) -> Pose {
    let t: Vector3<f64> = iso.translation.vector;
    let q = iso.rotation.coords;
    Pose::from_parts(Vector::new(t.x, t.y, t.z), Rot3::from_xyzw(q.x, q.y, q.z, q.w))
}

/// Two parts of a model whose bones are compared (each a set of links with their meshes).
pub struct BonePair {
    /// First part.
    pub a: Vec<LinkMeshes>,
    /// Second part.
    pub b: Vec<LinkMeshes>,
}

impl BonePair {
    /// Load the meshes of links `a` and `b` of `model`.
    pub fn new(model: &Model, a: &[usize], b: &[usize]) -> Result<BonePair> {
        Ok(BonePair { a: link_meshes(model, a)?, b: link_meshes(model, b)? })
    }

    /// Smallest distance (m) between the two parts' bones at each value of coordinate `coord`
    /// in `values` (rad), the other coordinates at `base`; 0 where they touch or cross.
    pub fn clearance(&self, model: &Model, base: &[f64], coord: usize, values: &[f64]) -> Result<Vec<f64>> {
        let mut poses = LinkPoses::new(model);
        let mut q = base.to_vec();
        let mut out = Vec::with_capacity(values.len());
        for &v in values {
            q[coord] = v;
            poses.update(model, &q);
            let mut d = f64::INFINITY;
            for la in &self.a {
                for lb in &self.b {
                    let (pa, pb) = (pose(&poses.world[la.link]), pose(&poses.world[lb.link]));
                    for ma in &la.meshes {
                        for mb in &lb.meshes {
                            let dist = query::distance(&pa, ma, &pb, mb).map_err(|_| Error::Numerical { context: "clearance".into(), message: "parry3d has no mesh–mesh distance".into() })?;
                            d = d.min(dist.distance);
                        }
                    }
                }
            }
            out.push(d);
        }
        Ok(out)
    }

    /// The first value of `coord` from `range.0` towards `range.1` (rad) at which the bones touch, within `tol`
    /// (a scan in steps of `step`, then bisection); `None` if they never do.
    pub fn first_contact(&self, model: &Model, base: &[f64], coord: usize, (from, to): (f64, f64), step: f64, tol: f64) -> Result<Option<f64>> {
        let touches = |v: f64| -> Result<bool> { Ok(self.clearance(model, base, coord, &[v])?[0] <= 0.0) };
        let n = ((to - from).abs() / step).ceil().max(1.0) as usize;
        let mut prev = from;
        if touches(from)? {
            return Ok(Some(from));
        }
        for k in 1..=n {
            let v = from + (to - from) * k as f64 / n as f64;
            if touches(v)? {
                let (mut lo, mut hi) = (prev, v);
                while (hi - lo).abs() > tol {
                    let mid = 0.5 * (lo + hi);
                    if touches(mid)? { hi = mid } else { lo = mid }
                }
                return Ok(Some(hi));
            }
            prev = v;
        }
        Ok(None)
    }
}
