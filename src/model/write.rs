//! Writing a model directory (URDF, `model.toml`, OBJ meshes) without ever
//! overwriting a file the user wrote.

use std::path::{Path, PathBuf};

use super::file::ModelFile;
use super::osim::{GENERATED_MARK, Imported};
use super::vtp;
use crate::error::{Error, Result};
use crate::safe_write::{relative_path, write_checked};

/// Serialise a model file to TOML with a header of comment lines.
pub fn model_toml(model: &ModelFile, header: &[String]) -> Result<String> {
    let body = toml::to_string(model).map_err(|e| Error::parse("model.toml", e))?;
    let mut s = String::new();
    for h in header {
        s.push_str("# ");
        s.push_str(h);
        s.push('\n');
    }
    s.push('\n');
    s.push_str(&body);
    Ok(s)
}

/// Write an imported model: `out/model.toml`, `out/<name>.urdf` and the meshes
/// as OBJ into `mesh_dir`. Returns the files written.
pub fn write_imported(imported: &Imported, source: &Path, out: &Path, mesh_dir: &Path, extra_notes: &[String], force: bool) -> Result<Vec<PathBuf>> {
    let mut written = Vec::new();
    let mut robot = imported.robot.clone();
    let credit_lines: Vec<String> = imported.model.credits.clone();
    for (link, job, origin, scale) in &imported.meshes {
        let mesh = vtp::read_vtp(&job.source)?;
        let dst = mesh_dir.join(&job.obj_name);
        let mut header = vec![format!("{GENERATED_MARK} from {}", job.source.file_name().map(|f| f.to_string_lossy().to_string()).unwrap_or_default())];
        header.extend(credit_lines.iter().cloned());
        write_checked(&dst, &mesh.to_obj(&header), force)?;
        written.push(dst.clone());
        let l = robot.links.iter_mut().find(|l| &l.name == link).expect("mesh link exists");
        l.visual.push(urdf_rs::Visual {
            name: Some(job.obj_name.trim_end_matches(".obj").to_string()),
            origin: super::urdf::isometry_to_pose(origin),
            geometry: urdf_rs::Geometry::Mesh { filename: relative_path(out, &dst), scale: (*scale != [1.0; 3]).then_some(urdf_rs::Vec3(*scale)) },
            material: None,
        });
    }
    let urdf_text = urdf_rs::write_to_string(&robot).map_err(|e| Error::parse("urdf", e))?;
    let mut urdf = format!("<?xml version=\"1.0\"?>\n<!-- {GENERATED_MARK} from {} -->\n", source.file_name().map(|f| f.to_string_lossy().to_string()).unwrap_or_default());
    for c in &credit_lines {
        urdf.push_str(&format!("<!-- {} -->\n", c.replace("--", "-")));
    }
    for w in &imported.warnings {
        urdf.push_str(&format!("<!-- import note: {} -->\n", w.replace("--", "-")));
    }
    urdf.push_str(&urdf_text);
    urdf.push('\n');
    let urdf_path = out.join(&imported.model.urdf);
    write_checked(&urdf_path, &urdf, force)?;
    written.push(urdf_path);

    let mut header = vec![
        format!("{GENERATED_MARK} from {}", source.file_name().map(|f| f.to_string_lossy().to_string()).unwrap_or_default()),
        "SI units throughout: m, N, s, rad. Edit freely; re-importing only overwrites files carrying this header.".into(),
    ];
    header.extend(extra_notes.iter().map(|n| format!("note: {n}")));
    header.extend(imported.warnings.iter().map(|w| format!("import note: {w}")));
    let toml_path = out.join(super::MODEL_FILE_NAME);
    write_checked(&toml_path, &model_toml(&imported.model, &header)?, force)?;
    written.push(toml_path);
    Ok(written)
}
