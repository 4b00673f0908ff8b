//! Bone meshes: read VTK XML PolyData (`.vtp`, ASCII) as OpenSim ships them and
//! write Wavefront OBJ, which rerun's `Asset3D` loads.

use std::fmt::Write as _;
use std::path::Path;

use crate::error::{Error, Result};

/// A triangle mesh.
#[derive(Debug, Clone, Default)]
pub struct TriMesh {
    /// Vertex positions (m).
    pub vertices: Vec<[f64; 3]>,
    /// Triangles as vertex indices.
    pub triangles: Vec<[u32; 3]>,
}

fn numbers<T: std::str::FromStr>(node: roxmltree::Node, file: &str, what: &str) -> Result<Vec<T>> {
    if let Some(fmt) = node.attribute("format")
        && fmt != "ascii"
    {
        return Err(Error::parse(file, format!("{what}: DataArray format `{fmt}` is not supported (only ascii); re-save the mesh as ASCII VTP")));
    }
    node.text().unwrap_or("").split_ascii_whitespace().map(|t| t.parse::<T>().map_err(|_| Error::parse(file, format!("{what}: `{t}` is not a number")))).collect()
}

/// Parse a `.vtp` file into a triangle mesh (polygons are fan-triangulated,
/// triangle strips unrolled).
pub fn read_vtp(path: &Path) -> Result<TriMesh> {
    let file = path.display().to_string();
    let text = crate::error::read_to_string(path)?;
    let doc = roxmltree::Document::parse(&text).map_err(|e| Error::parse(&file, e))?;
    let piece = doc.descendants().find(|n| n.has_tag_name("Piece")).ok_or_else(|| Error::parse(&file, "no <PolyData><Piece> element"))?;
    let points = piece.children().find(|n| n.has_tag_name("Points")).and_then(|p| p.children().find(|n| n.has_tag_name("DataArray"))).ok_or_else(|| Error::parse(&file, "no <Points><DataArray>"))?;
    let coords: Vec<f64> = numbers(points, &file, "Points")?;
    if !coords.len().is_multiple_of(3) {
        return Err(Error::parse(&file, "Points: number of coordinates is not a multiple of 3"));
    }
    let vertices: Vec<[f64; 3]> = coords.chunks(3).map(|c| [c[0], c[1], c[2]]).collect();
    let mut triangles = Vec::new();
    let nv = vertices.len() as i64;
    for (cell_kind, strip) in [("Polys", false), ("Strips", true)] {
        let Some(cells) = piece.children().find(|n| n.has_tag_name(cell_kind)) else { continue };
        let arr = |name: &str| cells.children().find(|n| n.has_tag_name("DataArray") && n.attribute("Name") == Some(name));
        let (Some(conn), Some(offs)) = (arr("connectivity"), arr("offsets")) else {
            return Err(Error::parse(&file, format!("{cell_kind}: needs connectivity and offsets arrays")));
        };
        let conn: Vec<i64> = numbers(conn, &file, "connectivity")?;
        let offs: Vec<i64> = numbers(offs, &file, "offsets")?;
        let mut start = 0usize;
        for &end in &offs {
            let end = end as usize;
            if end > conn.len() || end < start {
                return Err(Error::parse(&file, format!("{cell_kind}: offset {end} out of range")));
            }
            let cell = &conn[start..end];
            if cell.iter().any(|&i| i < 0 || i >= nv) {
                return Err(Error::parse(&file, format!("{cell_kind}: vertex index out of range")));
            }
            if cell.len() >= 3 {
                if strip {
                    for k in 0..cell.len() - 2 {
                        let (a, b, c) = if k % 2 == 0 { (cell[k], cell[k + 1], cell[k + 2]) } else { (cell[k + 1], cell[k], cell[k + 2]) };
                        triangles.push([a as u32, b as u32, c as u32]);
                    }
                } else {
                    for k in 1..cell.len() - 1 {
                        triangles.push([cell[0] as u32, cell[k] as u32, cell[k + 1] as u32]);
                    }
                }
            }
            start = end;
        }
    }
    if triangles.is_empty() {
        return Err(Error::parse(&file, "the mesh has no polygons"));
    }
    Ok(TriMesh { vertices, triangles })
}

impl TriMesh {
    /// Area-weighted vertex normals.
    pub fn vertex_normals(&self) -> Vec<[f64; 3]> {
        let mut n = vec![[0.0f64; 3]; self.vertices.len()];
        for t in &self.triangles {
            let p = |i: u32| nalgebra::Vector3::from(self.vertices[i as usize]);
            let f = (p(t[1]) - p(t[0])).cross(&(p(t[2]) - p(t[0])));
            for &i in t {
                for k in 0..3 {
                    n[i as usize][k] += f[k];
                }
            }
        }
        for v in &mut n {
            let l = (v[0] * v[0] + v[1] * v[1] + v[2] * v[2]).sqrt();
            if l > 0.0 {
                v.iter_mut().for_each(|c| *c /= l);
            }
        }
        n
    }

    /// Wavefront OBJ text with vertex normals; `header` lines become comments.
    pub fn to_obj(&self, header: &[String]) -> String {
        let mut s = String::new();
        for h in header {
            let _ = writeln!(s, "# {h}");
        }
        for v in &self.vertices {
            let _ = writeln!(s, "v {} {} {}", v[0], v[1], v[2]);
        }
        for n in self.vertex_normals() {
            let _ = writeln!(s, "vn {:.6} {:.6} {:.6}", n[0], n[1], n[2]);
        }
        for t in &self.triangles {
            let _ = writeln!(s, "f {a}//{a} {b}//{b} {c}//{c}", a = t[0] + 1, b = t[1] + 1, c = t[2] + 1);
        }
        s
    }

    /// Read back an OBJ written by [`TriMesh::to_obj`] (vertices and triangles).
    pub fn from_obj(text: &str) -> TriMesh {
        let mut m = TriMesh::default();
        for line in text.lines() {
            let mut it = line.split_ascii_whitespace();
            match it.next() {
                Some("v") => {
                    let c: Vec<f64> = it.filter_map(|t| t.parse().ok()).collect();
                    if c.len() >= 3 {
                        m.vertices.push([c[0], c[1], c[2]]);
                    }
                }
                Some("f") => {
                    let idx: Vec<u32> = it.filter_map(|t| t.split('/').next().and_then(|i| i.parse::<u32>().ok())).map(|i| i - 1).collect();
                    for k in 1..idx.len().saturating_sub(1) {
                        m.triangles.push([idx[0], idx[k], idx[k + 1]]);
                    }
                }
                _ => {}
            }
        }
        m
    }
}
