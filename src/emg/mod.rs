//! EMG: reading (CSV, C3D), processing chains (filters, rectification,
//! normalisation, resampling) and synthetic EMG for demos and tests.

pub mod bayes;
pub mod c3d;
pub mod chain;
pub mod filter;
pub mod synthetic;

pub use chain::{Chain, ChainPreset, Normalisation, Step};

use crate::error::{Error, Result};

/// One EMG channel.
#[derive(Debug, Clone, PartialEq)]
pub struct Channel {
    /// Channel name.
    pub name: String,
    /// Sample rate (Hz).
    pub rate: f64,
    /// Samples (V, or normalised units after processing).
    pub samples: Vec<f64>,
}

impl Channel {
    /// Duration (s).
    pub fn duration(&self) -> f64 {
        self.samples.len() as f64 / self.rate
    }

    /// Check the channel: positive rate, enough samples, no NaN or infinity
    /// (reported with the first bad sample's time).
    pub fn validate(&self, source: &str) -> Result<()> {
        if !(self.rate.is_finite() && self.rate > 0.0) {
            return Err(Error::invalid(source, format!("channel `{}` rate", self.name), format!("{} Hz", self.rate), "give the sample rate in Hz"));
        }
        if self.samples.is_empty() {
            return Err(Error::invalid(source, format!("channel `{}`", self.name), "no samples", "check the file"));
        }
        if let Some(i) = self.samples.iter().position(|v| !v.is_finite()) {
            return Err(Error::invalid(
                source,
                format!("channel `{}`", self.name),
                format!("sample {i} (t = {:.4} s) is {}", i as f64 / self.rate, self.samples[i]),
                "fill or cut the gap before processing (brachium does not interpolate over missing EMG)",
            ));
        }
        Ok(())
    }

    /// Value at time `t` (s) by linear interpolation (clamped at the ends).
    pub fn at(&self, t: f64) -> f64 {
        crate::numerics::sample_at(&self.samples, self.rate, t)
    }

    /// Resample to `rate` (Hz) by linear interpolation.
    pub fn resampled(&self, rate: f64) -> Channel {
        let n = (self.duration() * rate).floor() as usize;
        Channel { name: self.name.clone(), rate, samples: (0..n).map(|k| self.at(k as f64 / rate)).collect() }
    }
}

/// Check that all channels share one sample rate and length.
pub fn check_same_rate(channels: &[Channel], source: &str) -> Result<()> {
    if let Some(first) = channels.first() {
        for c in channels {
            if (c.rate - first.rate).abs() > 1e-9 * first.rate {
                return Err(Error::invalid(
                    source,
                    format!("channel `{}` rate", c.name),
                    format!("{} Hz differs from channel `{}` at {} Hz", c.rate, first.name, first.rate),
                    "resample the channels to one rate before combining them",
                ));
            }
            if c.samples.len() != first.samples.len() {
                return Err(Error::invalid(
                    source,
                    format!("channel `{}`", c.name),
                    format!("{} samples, channel `{}` has {}", c.samples.len(), first.name, first.samples.len()),
                    "give every channel the same number of samples",
                ));
            }
        }
    }
    Ok(())
}

/// Read EMG channels from a CSV file with a time column (s) and one column
/// per channel; the sample rate comes from the time column, which must be
/// evenly spaced (gaps are reported, not filled).
pub fn read_csv(path: &std::path::Path, time_column: &str) -> Result<Vec<Channel>> {
    let label = path.display().to_string();
    let mut rdr = csv::ReaderBuilder::new().comment(Some(b'#')).from_path(path).map_err(|e| Error::parse(&label, e))?;
    let headers: Vec<String> = rdr.headers().map_err(|e| Error::parse(&label, e))?.iter().map(|s| s.trim().to_string()).collect();
    if headers.iter().all(|h| h.is_empty()) {
        return Err(Error::invalid(&label, "header", "the file is empty or has no header row", format!("the first line names the columns, `{time_column}` among them")));
    }
    let ti = headers.iter().position(|h| h == time_column).ok_or_else(|| Error::invalid(&label, time_column, "no such column", format!("columns are: {}", headers.join(", "))))?;
    let mut cols: Vec<Vec<f64>> = vec![Vec::new(); headers.len()];
    for (row, rec) in rdr.records().enumerate() {
        let rec = rec.map_err(|e| Error::parse(&label, e))?;
        for (c, v) in rec.iter().enumerate().take(headers.len()) {
            let v = v.trim();
            let x = if v.is_empty() { f64::NAN } else { v.parse::<f64>().map_err(|_| Error::parse(&label, format!("row {}: column `{}`: `{v}` is not a number", row + 2, headers[c])))? };
            cols[c].push(x);
        }
    }
    evenly_sampled(&label, time_column, &headers, &cols, ti)
}

/// Channels from columns with a time column `ti`, whose sampling must be even.
fn evenly_sampled(label: &str, time_column: &str, headers: &[String], cols: &[Vec<f64>], ti: usize) -> Result<Vec<Channel>> {
    let label = label.to_string();
    // Two columns of one name: which one a trial means is a guess, so neither is taken.
    if let Some((i, h)) = headers.iter().enumerate().find(|(i, h)| headers[..*i].contains(h)) {
        return Err(Error::invalid(
            &label,
            format!("column `{h}`"),
            format!("the name appears twice (columns {} and {})", headers.iter().position(|x| x == h).unwrap_or(0) + 1, i + 1),
            "give every column a distinct name",
        ));
    }
    let t = &cols[ti];
    if t.len() < 2 {
        return Err(Error::invalid(&label, time_column, "fewer than two samples", "give at least two rows"));
    }
    let dt = (t[t.len() - 1] - t[0]) / (t.len() - 1) as f64;
    if !(dt.is_finite() && dt > 0.0) {
        return Err(Error::invalid(&label, time_column, format!("time runs from {} to {} s: not increasing", t[0], t[t.len() - 1]), "give times in seconds, increasing row by row"));
    }
    for k in 1..t.len() {
        // (Written so that a NaN time fails too.)
        if !(((t[k] - t[k - 1]) - dt).abs() <= 1e-3 * dt) {
            return Err(Error::invalid(
                &label,
                time_column,
                format!("uneven sampling at row {} (t = {} s, step {} s, expected {dt} s): a gap or a rate change", k + 2, t[k], t[k] - t[k - 1]),
                "resample to a constant rate or split the file",
            ));
        }
    }
    let channels: Vec<Channel> = headers.iter().enumerate().filter(|(i, _)| *i != ti).map(|(i, h)| Channel { name: h.clone(), rate: 1.0 / dt, samples: cols[i].clone() }).collect();
    for c in &channels {
        c.validate(&label)?;
    }
    Ok(channels)
}

/// An OpenSim Storage file (`.sto`, `.mot`): its channels (every column but
/// `time_column`, evenly sampled) and its header's `inDegrees` (`None` when
/// the header does not say). The header is the lines before `endheader`;
/// columns are tab- or space-separated, as OpenSim 4.6's `STOFileAdapter`
/// writes them.
pub fn read_storage(path: &std::path::Path, time_column: &str) -> Result<(Vec<Channel>, Option<bool>)> {
    let label = path.display().to_string();
    let text = crate::error::read_to_string(path)?;
    let mut lines = text.lines().enumerate();
    let mut in_degrees = None;
    loop {
        let Some((_, line)) = lines.next() else {
            return Err(Error::invalid(&label, "endheader", "no `endheader` line", "an OpenSim Storage file has a header closed by a line `endheader`"));
        };
        let line = line.trim();
        if line == "endheader" {
            break;
        }
        if let Some(v) = line.strip_prefix("inDegrees=") {
            in_degrees = match v.trim() {
                "yes" => Some(true),
                "no" => Some(false),
                other => return Err(Error::invalid(&label, "inDegrees", format!("`{other}`"), "write inDegrees=yes or inDegrees=no")),
            };
        }
    }
    let headers: Vec<String> = lines.next().map(|(_, l)| l.split(['\t', ' ']).filter(|s| !s.is_empty()).map(str::to_string).collect()).unwrap_or_default();
    if headers.is_empty() {
        return Err(Error::invalid(&label, "column labels", "no column labels after `endheader`", "the line after endheader names the columns, `time` first"));
    }
    let ti = headers.iter().position(|h| h == time_column).ok_or_else(|| {
        let hint = if headers.iter().any(|h| h == "time") { " (OpenSim files call it `time`: set columns.time = \"time\")" } else { "" };
        Error::invalid(&label, time_column, format!("no such column{hint}"), format!("columns are: {}", headers.join(", ")))
    })?;
    let mut cols: Vec<Vec<f64>> = vec![Vec::new(); headers.len()];
    for (n, line) in lines.filter(|(_, l)| !l.trim().is_empty()) {
        let values: Vec<&str> = line.split(['\t', ' ']).filter(|s| !s.is_empty()).collect();
        if values.len() != headers.len() {
            return Err(Error::parse(&label, format!("line {}: {} values for {} columns", n + 1, values.len(), headers.len())));
        }
        for (c, v) in values.iter().enumerate() {
            cols[c].push(v.parse::<f64>().map_err(|_| Error::parse(&label, format!("line {}: column `{}`: `{v}` is not a number", n + 1, headers[c])))?);
        }
    }
    Ok((evenly_sampled(&label, time_column, &headers, &cols, ti)?, in_degrees))
}
