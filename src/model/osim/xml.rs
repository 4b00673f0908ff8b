//! Reading OpenSim XML: child elements, numbers, vectors and flags, with
//! errors that name the file, the line and the element.

use nalgebra::Isometry3;
use roxmltree::{Document, Node};

use crate::error::{Error, Result};
use crate::model::isometry_xyz;

/// The document being imported and its file name, for error messages.
pub(super) struct Ctx<'a> {
    pub file: String,
    pub doc: &'a Document<'a>,
}

impl<'a> Ctx<'a> {
    /// The line of `n` in the file (1-based).
    pub fn line(&self, n: Node) -> u32 {
        self.doc.text_pos_at(n.range().start).row
    }
    /// An import error at `n`.
    pub fn err(&self, n: Node, message: impl Into<String>) -> Error {
        let tag = n.tag_name().name();
        let element = match n.attribute("name") {
            Some(name) => format!("{tag} name=\"{name}\""),
            None => tag.to_string(),
        };
        Error::Osim { file: self.file.clone(), line: self.line(n), element, message: message.into() }
    }
    /// The first child element of `n` with this tag.
    pub fn child(&self, n: Node<'a, 'a>, tag: &str) -> Option<Node<'a, 'a>> {
        n.children().find(|c| c.is_element() && c.has_tag_name(tag))
    }
    /// The trimmed text of a child element.
    pub fn text(&self, n: Node<'a, 'a>, tag: &str) -> Option<String> {
        self.child(n, tag).map(|c| c.text().unwrap_or("").trim().to_string())
    }
    /// A child element's whitespace-separated numbers.
    pub fn numbers(&self, n: Node<'a, 'a>, tag: &str) -> Result<Option<Vec<f64>>> {
        let Some(c) = self.child(n, tag) else { return Ok(None) };
        let t = c.text().unwrap_or("");
        let v: std::result::Result<Vec<f64>, _> = t.split_ascii_whitespace().map(|s| s.parse::<f64>()).collect();
        v.map(Some).map_err(|_| self.err(c, format!("`{}` is not a list of numbers", t.trim())))
    }
    /// One finite number, `default` when the element is absent.
    pub fn f64_or(&self, n: Node<'a, 'a>, tag: &str, default: f64) -> Result<f64> {
        match self.numbers(n, tag)? {
            None => Ok(default),
            Some(v) if v.len() == 1 && v[0].is_finite() => Ok(v[0]),
            Some(_) => Err(self.err(self.child(n, tag).unwrap(), "expected one finite number")),
        }
    }
    /// One finite number that must be present.
    pub fn f64_req(&self, n: Node<'a, 'a>, tag: &str) -> Result<f64> {
        match self.numbers(n, tag)? {
            None => Err(self.err(n, format!("missing <{tag}>"))),
            Some(v) if v.len() == 1 && v[0].is_finite() => Ok(v[0]),
            Some(_) => Err(self.err(self.child(n, tag).unwrap(), "expected one finite number")),
        }
    }
    /// Three finite numbers, `default` when the element is absent.
    pub fn vec3_or(&self, n: Node<'a, 'a>, tag: &str, default: [f64; 3]) -> Result<[f64; 3]> {
        match self.numbers(n, tag)? {
            None => Ok(default),
            Some(v) if v.len() == 3 && v.iter().all(|x| x.is_finite()) => Ok([v[0], v[1], v[2]]),
            Some(_) => Err(self.err(self.child(n, tag).unwrap(), "expected three finite numbers")),
        }
    }
    /// A `true`/`false` (or 1/0) flag, `default` when absent.
    pub fn bool_or(&self, n: Node<'a, 'a>, tag: &str, default: bool) -> Result<bool> {
        match self.text(n, tag).as_deref() {
            None => Ok(default),
            Some("true") | Some("1") => Ok(true),
            Some("false") | Some("0") => Ok(false),
            Some(o) => Err(self.err(self.child(n, tag).unwrap(), format!("`{o}` is not true/false"))),
        }
    }
    /// The elements of a set's `<objects>`.
    pub fn objects(&self, set: Node<'a, 'a>) -> Vec<Node<'a, 'a>> {
        match self.child(set, "objects") {
            Some(o) => o.children().filter(|c| c.is_element()).collect(),
            None => Vec::new(),
        }
    }
    /// A `PhysicalOffsetFrame`: (name, socket_parent, pose in the parent).
    pub fn offset_frame(&self, n: Node<'a, 'a>) -> Result<(String, String, Isometry3<f64>)> {
        let name = n.attribute("name").unwrap_or("").to_string();
        let parent = self.text(n, "socket_parent").ok_or_else(|| self.err(n, "missing <socket_parent>"))?;
        let t = self.vec3_or(n, "translation", [0.0; 3])?;
        let o = self.vec3_or(n, "orientation", [0.0; 3])?;
        Ok((name, parent, isometry_xyz(t, o)))
    }
}
