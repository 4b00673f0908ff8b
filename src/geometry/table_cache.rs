//! Geometry tables kept on disk between runs, so a CLI run does not rebuild
//! them: building one means ~10⁴ exact path evaluations (the ellipsoid
//! geodesics most of it), reading one a few hundred kilobytes.
//!
//! Safe against stale and corrupt entries: the file name is the SHA-256 of
//! everything the table depends on — the joints, coordinates, wrap objects
//! and every MTC's path (their `Debug` text, which prints every f64 exactly),
//! the coordinates it was built at, its range and step, and the identity of
//! the running executable, or of the library [`set_code_file`] names (path,
//! size, modification time: a rebuilt binary with changed geometry code
//! never reads an old table). The file repeats
//! that key and ends with the SHA-256 of its payload; an entry that fails
//! either check, or does not parse, is rebuilt and replaced (written to a
//! temporary file and renamed, so a reader never sees half a table). A
//! table read back is bit for bit the one built.
//!
//! Location: `$BRACHIUM_CACHE_DIR`, else the user's cache directory
//! (`~/.cache/brachium/tables` on Linux); `BRACHIUM_NO_CACHE=1` turns it off.
//! The cache is brachium's own: nothing the user wrote lives there; it
//! keeps the 64 most recently written tables.

use std::collections::BTreeMap;
use std::path::{Path, PathBuf};
use std::sync::Arc;

use nalgebra::{Unit, Vector3};
use sha2::{Digest, Sha256};

use super::table::{ForceLine, JointTable, MtcTable};
use crate::error::Result;
use crate::model::Model;

const MAGIC: &[u8; 8] = b"BRTABLE1";

/// The cache directory from the environment (`None`: caching off).
pub fn cache_dir() -> Option<PathBuf> {
    if std::env::var_os("BRACHIUM_NO_CACHE").is_some_and(|v| !v.is_empty() && v != "0") {
        return None;
    }
    if let Some(d) = std::env::var_os("BRACHIUM_CACHE_DIR").filter(|d| !d.is_empty()) {
        return Some(PathBuf::from(d));
    }
    directories::ProjectDirs::from("", "", "brachium").map(|p| p.cache_dir().join("tables"))
}

/// The file holding brachium's code when it is not the running executable
/// (the Python extension module inside a Python interpreter): see [`set_code_file`].
static CODE_FILE: std::sync::OnceLock<PathBuf> = std::sync::OnceLock::new();

/// Key cached tables on `path` — the shared library that holds brachium's
/// code, such as the Python extension module — instead of the running
/// executable (the interpreter, which does not change when brachium is
/// rebuilt). The first call wins.
pub fn set_code_file(path: PathBuf) {
    let _ = CODE_FILE.set(path);
}

/// The key of a table: SHA-256 of what it depends on (see the module docs).
pub fn key(model: &Model, base: &[f64], coordinate: usize, range: [f64; 2], step: f64) -> [u8; 32] {
    let mut h = Sha256::new();
    h.update(MAGIC);
    h.update(env!("CARGO_PKG_VERSION").as_bytes());
    if let Some(exe) = CODE_FILE.get().cloned().or_else(|| std::env::current_exe().ok()) {
        h.update(exe.to_string_lossy().as_bytes());
        if let Ok(meta) = std::fs::metadata(&exe) {
            h.update(meta.len().to_le_bytes());
            if let Ok(t) = meta.modified().map(|t| t.duration_since(std::time::UNIX_EPOCH).unwrap_or_default()) {
                h.update(t.as_nanos().to_le_bytes());
            }
        }
    }
    let paths: Vec<(&String, &crate::model::PathDef)> = model.mtcs.iter().map(|m| (&m.name, &m.path)).collect();
    h.update(format!("{:?}|{:?}|{:?}|{:?}", model.joints, model.coordinates, model.wrap_objects, paths).as_bytes());
    for v in base.iter().chain(&range).chain([&step]) {
        h.update(v.to_bits().to_le_bytes());
    }
    h.update((coordinate as u64).to_le_bytes());
    h.finalize().into()
}

/// [`JointTable::build`], through the cache in [`cache_dir`].
pub fn build_cached(model: &Model, base: &[f64], coordinate: usize, range: [f64; 2], step: f64) -> Result<JointTable> {
    match cache_dir() {
        Some(dir) => build_cached_in(&dir, model, base, coordinate, range, step),
        None => JointTable::build(model, base, coordinate, range, step),
    }
}

/// [`JointTable::build`], through a cache in `dir`. A cache that cannot be
/// read or written only costs the build; the table is the same either way.
pub fn build_cached_in(dir: &Path, model: &Model, base: &[f64], coordinate: usize, range: [f64; 2], step: f64) -> Result<JointTable> {
    let k = key(model, base, coordinate, range, step);
    let hex: String = k.iter().map(|b| format!("{b:02x}")).collect();
    let path = dir.join(format!("{hex}.table"));
    if let Some(t) = std::fs::read(&path).ok().and_then(|bytes| decode(&bytes, &k)) {
        return Ok(t);
    }
    let table = JointTable::build(model, base, coordinate, range, step)?;
    if std::fs::create_dir_all(dir).is_ok() {
        static WRITER: std::sync::atomic::AtomicU64 = std::sync::atomic::AtomicU64::new(0);
        let n = WRITER.fetch_add(1, std::sync::atomic::Ordering::Relaxed);
        let tmp = dir.join(format!("{hex}.{}-{n}.tmp", std::process::id()));
        if std::fs::write(&tmp, encode(&table, &k)).is_ok() && std::fs::rename(&tmp, &path).is_err() {
            let _ = std::fs::remove_file(&tmp);
        }
        prune(dir, MAX_ENTRIES);
    }
    Ok(table)
}

/// Entries kept: each rebuilt executable keys new ones, so the oldest go.
const MAX_ENTRIES: usize = 64;

/// Remove the least recently written `.table` files beyond `keep`.
fn prune(dir: &Path, keep: usize) {
    let Ok(entries) = std::fs::read_dir(dir) else { return };
    let mut tables: Vec<(std::time::SystemTime, PathBuf)> =
        entries.filter_map(|e| e.ok()).map(|e| e.path()).filter(|p| p.extension().is_some_and(|x| x == "table")).filter_map(|p| Some((std::fs::metadata(&p).ok()?.modified().ok()?, p))).collect();
    if tables.len() <= keep {
        return;
    }
    tables.sort();
    for (_, p) in &tables[..tables.len() - keep] {
        let _ = std::fs::remove_file(p);
    }
}

fn put_f64s(out: &mut Vec<u8>, v: &[f64]) {
    out.extend((v.len() as u64).to_le_bytes());
    for x in v {
        out.extend(x.to_bits().to_le_bytes());
    }
}

/// The file: magic, key, payload, SHA-256 of the payload.
fn encode(t: &JointTable, key: &[u8; 32]) -> Vec<u8> {
    let mut p = Vec::new();
    for v in [t.coordinate as u64, t.child() as u64, t.mtcs.len() as u64] {
        p.extend(v.to_le_bytes());
    }
    put_f64s(&mut p, &t.base);
    put_f64s(&mut p, &[t.q0, t.step]);
    put_f64s(&mut p, t.axis_child().as_slice());
    for m in &t.mtcs {
        put_f64s(&mut p, m.lengths());
        put_f64s(&mut p, m.slopes());
        match &m.line {
            None => p.push(0),
            Some(l) => {
                p.push(1);
                p.extend((l.distal as u64).to_le_bytes());
                p.extend((l.proximal as u64).to_le_bytes());
                put_f64s(&mut p, l.point.as_slice());
                let flat: Vec<f64> = l.dirs().iter().flat_map(|d| [d.x, d.y, d.z]).collect();
                put_f64s(&mut p, &flat);
            }
        }
    }
    let mut out = Vec::with_capacity(p.len() + 72);
    out.extend(MAGIC);
    out.extend(key);
    out.extend(&p);
    out.extend(Sha256::digest(&p));
    out
}

struct Reader<'a> {
    b: &'a [u8],
}

impl Reader<'_> {
    fn take(&mut self, n: usize) -> Option<&[u8]> {
        if self.b.len() < n {
            return None;
        }
        let (a, rest) = self.b.split_at(n);
        self.b = rest;
        Some(a)
    }
    fn u64(&mut self) -> Option<u64> {
        Some(u64::from_le_bytes(self.take(8)?.try_into().ok()?))
    }
    fn usize(&mut self) -> Option<usize> {
        usize::try_from(self.u64()?).ok()
    }
    fn f64s(&mut self) -> Option<Vec<f64>> {
        let n = self.usize()?;
        let bytes = self.take(n.checked_mul(8)?)?;
        Some(bytes.chunks_exact(8).map(|c| f64::from_bits(u64::from_le_bytes(c.try_into().expect("8 bytes")))).collect())
    }
    fn vector3(&mut self) -> Option<Vector3<f64>> {
        let v = self.f64s()?;
        (v.len() == 3).then(|| Vector3::new(v[0], v[1], v[2]))
    }
}

/// The table in `bytes`, if magic, key and checksum hold and it parses.
fn decode(bytes: &[u8], key: &[u8; 32]) -> Option<JointTable> {
    if bytes.len() < MAGIC.len() + 64 || &bytes[..8] != MAGIC || &bytes[8..40] != key {
        return None;
    }
    let (payload, sum) = bytes[40..].split_at(bytes.len() - 40 - 32);
    if Sha256::digest(payload).as_slice() != sum {
        return None;
    }
    let mut r = Reader { b: payload };
    let (coordinate, child, n) = (r.usize()?, r.usize()?, r.usize()?);
    let base = r.f64s()?;
    let qs = r.f64s()?;
    if qs.len() != 2 {
        return None;
    }
    let axis = Unit::new_normalize(r.vector3()?);
    let mut mtcs = Vec::with_capacity(n.min(1024));
    for _ in 0..n {
        let (length, slope) = (r.f64s()?, r.f64s()?);
        let line = match r.take(1)?[0] {
            0 => None,
            1 => {
                let (distal, proximal) = (r.usize()?, r.usize()?);
                let point = r.vector3()?;
                let flat = r.f64s()?;
                if flat.len() % 3 != 0 {
                    return None;
                }
                Some(ForceLine::from_parts(distal, proximal, point, flat.chunks_exact(3).map(|c| Vector3::new(c[0], c[1], c[2])).collect()))
            }
            _ => return None,
        };
        mtcs.push(MtcTable::from_parts(length, slope, line));
    }
    if !r.b.is_empty() {
        return None;
    }
    JointTable::from_parts(coordinate, base, qs[0], qs[1], mtcs, axis, child)
}

/// Geometry tables shared by the trials of a run (one per shoulder angle).
#[derive(Default)]
pub struct TableCache {
    tables: BTreeMap<u64, Arc<JointTable>>,
}

impl TableCache {
    /// The table for `model` with the shoulder at `shoulder` (rad).
    pub fn get(&mut self, model: &Model, shoulder: f64) -> Result<Arc<JointTable>> {
        if let Some(t) = self.tables.get(&shoulder.to_bits()) {
            return Ok(t.clone());
        }
        let e = model.elbow_coordinate();
        let mut q = model.default_pose();
        if let Some(s) = model.shoulder_coordinate() {
            q[s] = shoulder;
        }
        let t = Arc::new(build_cached(model, &q, e, model.coordinates[e].range, crate::geometry::table::TABLE_STEP)?);
        self.tables.insert(shoulder.to_bits(), t.clone());
        Ok(t)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn arm26() -> Model {
        Model::load(concat!(env!("CARGO_MANIFEST_DIR"), "/models/arm26")).unwrap()
    }

    /// A table read back from the cache is bit for bit the one built; a
    /// corrupted entry (one payload byte flipped) and a truncated one are
    /// detected, rebuilt and replaced.
    #[test]
    fn round_trip_and_corruption() {
        let m = arm26();
        let e = m.elbow_coordinate();
        let q = m.default_pose();
        let range = [0.5, 1.0];
        let step = crate::geometry::table::TABLE_STEP;
        let dir = std::env::temp_dir().join(format!("brachium_table_cache_{}", std::process::id()));
        let _ = std::fs::remove_dir_all(&dir);
        let built = JointTable::build(&m, &q, e, range, step).unwrap();
        let first = build_cached_in(&dir, &m, &q, e, range, step).unwrap();
        let files: Vec<_> = std::fs::read_dir(&dir).unwrap().map(|f| f.unwrap().path()).collect();
        assert_eq!(files.len(), 1);
        let again = build_cached_in(&dir, &m, &q, e, range, step).unwrap();
        assert_eq!(encode(&first, &[0; 32]), encode(&built, &[0; 32]));
        assert_eq!(encode(&again, &[0; 32]), encode(&built, &[0; 32]));
        // Corrupt: flip a byte in the middle of the payload.
        let mut bytes = std::fs::read(&files[0]).unwrap();
        let k: [u8; 32] = bytes[8..40].try_into().unwrap();
        let mid = bytes.len() / 2;
        bytes[mid] ^= 0x40;
        assert!(decode(&bytes, &k).is_none());
        std::fs::write(&files[0], &bytes).unwrap();
        let rebuilt = build_cached_in(&dir, &m, &q, e, range, step).unwrap();
        assert_eq!(encode(&rebuilt, &[0; 32]), encode(&built, &[0; 32]));
        assert!(decode(&std::fs::read(&files[0]).unwrap(), &k).is_some(), "the corrupt entry was replaced");
        // Truncated.
        let bytes = std::fs::read(&files[0]).unwrap();
        assert!(decode(&bytes[..bytes.len() - 5], &k).is_none());
        // Another range is another key.
        assert_ne!(key(&m, &q, e, range, step), key(&m, &q, e, [0.5, 1.1], step));
        let _ = std::fs::remove_dir_all(&dir);
    }
}
