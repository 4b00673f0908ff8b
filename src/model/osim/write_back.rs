//! Calibrated parameters written back into a copy of an OpenSim model: the
//! `.osim` text is kept byte for byte except the values of
//! `max_isometric_force`, `optimal_fiber_length` and `tendon_slack_length` of
//! the muscles the calibration changed, so everything brachium does not
//! model (controllers, markers, display properties) survives. A comment
//! after the XML declaration records what was written.

use roxmltree::{Document, Node};

use crate::error::{Error, Result};
use crate::model::HillParameters;

/// What [`write_back`] changed.
#[derive(Debug, Clone, PartialEq)]
pub struct WriteBack {
    /// The new `.osim` text.
    pub text: String,
    /// Muscles whose values were written.
    pub written: Vec<String>,
    /// Calibrated MTCs the `.osim` has no muscle for (left out).
    pub missing: Vec<String>,
}

/// Reads one Hill parameter.
type HillGetter = fn(&HillParameters) -> f64;

/// The muscle properties written back, with the Hill parameter each holds.
const PROPERTIES: [(&str, HillGetter); 3] =
    [("max_isometric_force", |h| h.max_isometric_force), ("optimal_fiber_length", |h| h.optimal_fiber_length), ("tendon_slack_length", |h| h.tendon_slack_length)];

/// Write `values` (MTC name → calibrated Hill parameters) into the muscles
/// of the same name in `osim` (the text of `label`). `note` goes into the
/// comment (e.g. which calibration produced the values).
pub fn write_back(osim: &str, label: &str, values: &[(String, HillParameters)], note: &str) -> Result<WriteBack> {
    let doc = Document::parse(osim).map_err(|e| Error::parse(label, e))?;
    let forceset = doc
        .descendants()
        .find(|n| n.has_tag_name("ForceSet"))
        .ok_or_else(|| Error::invalid(label, "ForceSet", "the model has no ForceSet", "write back into the .osim the model was imported from"))?;
    let muscles: Vec<Node> = forceset.descendants().filter(|n| n.is_element() && n.attribute("name").is_some() && n.tag_name().name().ends_with("Muscle")).collect();
    let mut edits: Vec<(std::ops::Range<usize>, String)> = Vec::new();
    let (mut written, mut missing) = (Vec::new(), Vec::new());
    for (name, hill) in values {
        let Some(muscle) = muscles.iter().find(|m| m.attribute("name") == Some(name.as_str())) else {
            missing.push(name.clone());
            continue;
        };
        for (property, value) in PROPERTIES {
            let v = value(hill);
            if !v.is_finite() {
                return Err(Error::invalid(label, format!("{name}.{property}"), format!("calibrated value {v}"), "calibrate again: the value is not finite"));
            }
            let el = muscle
                .children()
                .find(|c| c.has_tag_name(property))
                .ok_or_else(|| Error::invalid(label, format!("{name}.{property}"), "the muscle has no such element", "write back into the .osim the model was imported from"))?;
            let text = el.first_child().filter(|c| c.is_text()).ok_or_else(|| Error::invalid(label, format!("{name}.{property}"), "the element holds no value", "give it a number"))?;
            edits.push((text.range(), format!("{v:?}")));
        }
        written.push(name.clone());
    }
    edits.sort_by_key(|(r, _)| std::cmp::Reverse(r.start));
    let mut text = osim.to_string();
    for (range, value) in edits {
        text.replace_range(range, &value);
    }
    let comment = format!(
        "<!-- {} {}: {} of {} written back ({}); delay, activation and effect parameters have no counterpart in this model's muscles and are in brachium's model.toml -->\n",
        crate::safe_write::MARK,
        env!("CARGO_PKG_VERSION"),
        PROPERTIES.map(|p| p.0).join(", "),
        if written.is_empty() { "no muscle".to_string() } else { written.join(", ") },
        note.replace("--", "- -"),
    );
    let at = if text.starts_with("<?xml") { text.find("?>").map(|i| i + 2).unwrap_or(0) } else { 0 };
    let at = if at > 0 && text[at..].starts_with('\n') { at + 1 } else { at };
    text.insert_str(at, &comment);
    Ok(WriteBack { text, written, missing })
}
