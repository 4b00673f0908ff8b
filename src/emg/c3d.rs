//! Analog (EMG) channels from C3D files, read with `c3dio`.
//!
//! c3dio 0.8 refuses files with zero-length parameter arrays (dimensions
//! such as [32, 0], written by Vicon Nexus for empty EVENT, ANALYSIS and
//! FORCE_PLATFORM entries, e.g. pyomeca's `markers_analogs.c3d`). Such
//! parameters carry no data, so before parsing, an in-memory copy of the
//! parameter section is rebuilt without them; the file itself is untouched.

use std::path::Path;

use super::Channel;
use crate::error::{Error, Result};

/// Remove zero-length parameters from the parameter section of C3D `bytes`
/// (returns how many were removed).
pub fn drop_empty_parameters(bytes: &mut [u8]) -> Result<usize> {
    let bad = |m: &str| Error::parse("<c3d>", m.to_string());
    if bytes.len() < 512 || bytes[0] == 0 {
        return Err(bad("not a C3D file (no parameter block)"));
    }
    let start = (bytes[0] as usize - 1) * 512;
    if start + 4 > bytes.len() {
        return Err(bad("parameter section beyond the end of the file"));
    }
    let nblocks = bytes[start + 2] as usize;
    let end = (start + nblocks * 512).min(bytes.len());
    let mut p = start + 4;
    let mut records: Vec<(bool, Vec<u8>, Vec<u8>)> = Vec::new();
    while p + 4 < end {
        let nlen = bytes[p] as i8;
        if nlen == 0 {
            break;
        }
        let gid = bytes[p + 1] as i8;
        let n = nlen.unsigned_abs() as usize;
        let off_at = p + 2 + n;
        if off_at + 2 > end {
            return Err(bad("truncated parameter record"));
        }
        let off = i16::from_le_bytes([bytes[off_at], bytes[off_at + 1]]);
        let q = off_at + 2;
        // Every index is checked: a truncated file is an error, never a panic.
        let at = |i: usize| bytes[..end].get(i).copied().ok_or_else(|| bad("truncated parameter record"));
        let (keep, rec_end) = if gid > 0 {
            let t = (at(q)? as i8).unsigned_abs() as usize;
            let nd = at(q + 1)? as usize;
            let dims = bytes[..end].get(q + 2..q + 2 + nd).ok_or_else(|| bad("truncated parameter dimensions"))?;
            let count: usize = dims.iter().map(|d| *d as usize).product();
            let data_end = q + 2 + nd + t * count;
            let dl = *bytes[..end].get(data_end).ok_or_else(|| bad("truncated parameter data"))? as usize;
            (!(nd > 0 && dims.contains(&0)), data_end + 1 + dl)
        } else {
            let dl = at(q)? as usize;
            (true, q + 1 + dl)
        };
        if rec_end > end {
            return Err(bad("parameter record beyond the parameter section"));
        }
        records.push((keep, bytes[p..off_at].to_vec(), bytes[q..rec_end].to_vec()));
        if off <= 0 {
            break;
        }
        p = off_at + off as usize;
    }
    let kept: Vec<&(bool, Vec<u8>, Vec<u8>)> = records.iter().filter(|r| r.0).collect();
    let removed = records.len() - kept.len();
    if removed == 0 {
        return Ok(0);
    }
    let mut out = bytes[start..start + 4].to_vec();
    for (i, (_, head, body)) in kept.iter().enumerate() {
        out.extend_from_slice(head);
        let off: i16 = if i + 1 == kept.len() { 0 } else { (2 + body.len()) as i16 };
        out.extend_from_slice(&off.to_le_bytes());
        out.extend_from_slice(body);
    }
    out.resize(end - start, 0);
    bytes[start..end].copy_from_slice(&out);
    Ok(removed)
}

/// Check the header's section pointers (C3D User Guide, ch. 2: word 1 byte 1
/// is the parameter section's first 512-byte block, word 9 the data
/// section's, in the processor's byte order) before c3dio reads them: c3dio
/// 0.8 slices with them unchecked, so a zeroed or flipped pointer would
/// panic inside it. The reason is given in words.
pub fn check_header(bytes: &[u8]) -> std::result::Result<(), String> {
    if bytes.len() < 1024 {
        return Err(format!("{} bytes: shorter than a C3D header and one parameter block (1024 bytes)", bytes.len()));
    }
    let param_block = bytes[0] as usize;
    if param_block == 0 {
        return Err("the header's parameter-section pointer (byte 1) is 0".into());
    }
    let param_start = (param_block - 1) * 512;
    if param_start + 512 > bytes.len() {
        return Err(format!("the parameter section starts at block {param_block}, beyond the end of the file"));
    }
    // Processor type, the parameter section's 4th byte: 84 Intel, 85 DEC (little-endian words), 86 MIPS (big-endian).
    let word = |i: usize| -> std::result::Result<usize, String> {
        match bytes[param_start + 3] {
            84 | 85 => Ok(u16::from_le_bytes([bytes[i], bytes[i + 1]]) as usize),
            86 => Ok(u16::from_be_bytes([bytes[i], bytes[i + 1]]) as usize),
            p => Err(format!("unknown processor type {p} in the parameter section (84 Intel, 85 DEC, 86 MIPS)")),
        }
    };
    let data_block = word(16)?;
    if data_block <= param_block {
        return Err(format!("the data section (block {data_block}) does not start after the parameter section (block {param_block})"));
    }
    if (data_block - 1) * 512 > bytes.len() {
        return Err(format!("the data section starts at block {data_block}, beyond the end of the file ({} blocks)", bytes.len().div_ceil(512)));
    }
    Ok(())
}

thread_local! {
    /// Set while c3dio parses on this thread: its panics are reported as errors, not printed.
    static IN_C3DIO: std::cell::Cell<bool> = const { std::cell::Cell::new(false) };
}

/// Run c3dio's parser with its panics caught and kept off stderr (only on
/// this thread and only while it runs; any other panic prints as usual).
fn quietly<T>(f: impl FnOnce() -> T + std::panic::UnwindSafe) -> std::thread::Result<T> {
    static HOOK: std::sync::Once = std::sync::Once::new();
    HOOK.call_once(|| {
        let previous = std::panic::take_hook();
        std::panic::set_hook(Box::new(move |info| {
            if !IN_C3DIO.with(|c| c.get()) {
                previous(info);
            }
        }));
    });
    IN_C3DIO.with(|c| c.set(true));
    let r = std::panic::catch_unwind(f);
    IN_C3DIO.with(|c| c.set(false));
    r
}

/// Read the analog channels of a C3D file.
pub fn read(path: &Path) -> Result<Vec<Channel>> {
    let bytes = std::fs::read(path).map_err(|e| Error::io(path, e))?;
    from_bytes(&path.display().to_string(), bytes)
}

/// The analog channels of C3D `bytes` (`label` names the file in errors).
pub fn from_bytes(label: &str, mut bytes: Vec<u8>) -> Result<Vec<Channel>> {
    let fix = "check that the file is a complete C3D (export it again from the capture software)";
    check_header(&bytes).map_err(|e| Error::invalid(label, "c3d header", e, fix))?;
    drop_empty_parameters(&mut bytes).map_err(|e| Error::invalid(label, "c3d", e.to_string(), fix))?;
    // c3dio is a third-party parser: a panic inside it on a hostile file is reported as an error.
    // c3dio's own error type is large; it is converted to ours at once.
    #[allow(clippy::result_large_err)]
    let parsed = quietly(|| c3dio::C3d::from_bytes(&bytes)).map_err(|_| Error::invalid(label, "c3d", "the C3D parser failed on this file (its header or parameters do not hold together)", fix))?;
    let c3d = parsed.map_err(|e| Error::invalid(label, "c3d", format!("not a readable C3D file (c3dio: {e:?})"), fix))?;
    let a = &c3d.analog;
    let rate = a.rate as f64;
    if !(rate.is_finite() && rate > 0.0) {
        return Err(Error::invalid(label, "c3d analog rate", format!("{rate} Hz"), fix));
    }
    let rows = a.analog.rows();
    if a.labels.len() > a.analog.cols() {
        return Err(Error::invalid(label, "c3d analog labels", format!("{} labels for {} analog columns", a.labels.len(), a.analog.cols()), fix));
    }
    let channels: Vec<Channel> = a.labels.iter().enumerate().map(|(c, name)| Channel { name: name.trim().to_string(), rate, samples: (0..rows).map(|r| a.analog[(r, c)]).collect() }).collect();
    if let Some(c) = channels.iter().find(|c| !c.samples.iter().all(|v| v.is_finite())) {
        return Err(Error::invalid(label, format!("c3d analog channel `{}`", c.name), "holds non-finite samples (NaN or infinite): the file is corrupt", fix));
    }
    Ok(channels)
}
