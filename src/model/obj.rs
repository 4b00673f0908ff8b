//! Wavefront OBJ meshes (the bone meshes `import-osim` writes): vertices and
//! faces, polygons split into triangle fans. Only `v` and `f` lines are read.

use std::path::Path;

use nalgebra::Vector3;

use crate::error::{Error, Result};

/// A triangle mesh in its file's frame (m).
#[derive(Debug, Clone, PartialEq)]
pub struct ObjMesh {
    /// Vertices.
    pub vertices: Vec<Vector3<f64>>,
    /// Triangles (indices into `vertices`).
    pub triangles: Vec<[u32; 3]>,
}

/// Read the OBJ file at `path`.
pub fn read(path: &Path) -> Result<ObjMesh> {
    let text = std::fs::read_to_string(path).map_err(|e| Error::io(path, e))?;
    parse(&text, &path.display().to_string())
}

/// Parse OBJ text (`file` names it in errors).
pub fn parse(text: &str, file: &str) -> Result<ObjMesh> {
    let mut mesh = ObjMesh { vertices: Vec::new(), triangles: Vec::new() };
    for (n, line) in text.lines().enumerate() {
        let mut words = line.split_whitespace();
        let bad = |what: &str| Error::parse(file, format!("line {}: {what}: `{line}`", n + 1));
        match words.next() {
            Some("v") => {
                let xyz: Vec<f64> = words.take(3).map(|w| w.parse::<f64>()).collect::<std::result::Result<_, _>>().map_err(|_| bad("a vertex needs three numbers"))?;
                if xyz.len() != 3 || !xyz.iter().all(|v| v.is_finite()) {
                    return Err(bad("a vertex needs three finite numbers"));
                }
                mesh.vertices.push(Vector3::new(xyz[0], xyz[1], xyz[2]));
            }
            Some("f") => {
                let ids: Vec<u32> = words
                    .map(|w| w.split('/').next().unwrap_or("").parse::<u32>().ok().filter(|i| *i >= 1 && (*i as usize) <= mesh.vertices.len()).map(|i| i - 1))
                    .collect::<Option<_>>()
                    .ok_or_else(|| bad("a face refers to a vertex that is not defined before it (1-based, positive)"))?;
                if ids.len() < 3 {
                    return Err(bad("a face needs three vertices"));
                }
                for k in 1..ids.len() - 1 {
                    mesh.triangles.push([ids[0], ids[k], ids[k + 1]]);
                }
            }
            _ => {}
        }
    }
    if mesh.triangles.is_empty() {
        return Err(Error::parse(file, "no faces: not a triangle mesh"));
    }
    Ok(mesh)
}
