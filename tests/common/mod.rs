//! Helpers shared by the integration tests.
#![allow(dead_code)]

use std::collections::HashMap;
use std::path::{Path, PathBuf};

/// Path relative to the crate root.
pub fn root(p: &str) -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join(p)
}

/// A CSV fixture (comment lines starting with `#` skipped) as named columns.
pub struct Table {
    pub columns: HashMap<String, Vec<f64>>,
    pub rows: usize,
}

impl Table {
    pub fn read(p: &str) -> Table {
        let text = std::fs::read_to_string(root(p)).unwrap_or_else(|e| panic!("{p}: {e}"));
        let mut lines = text.lines().filter(|l| !l.starts_with('#'));
        let header: Vec<String> = lines.next().unwrap().split(',').map(|s| s.trim().to_string()).collect();
        let mut columns: HashMap<String, Vec<f64>> = header.iter().map(|h| (h.clone(), Vec::new())).collect();
        let mut rows = 0;
        for l in lines.filter(|l| !l.trim().is_empty()) {
            for (h, v) in header.iter().zip(l.split(',')) {
                columns.get_mut(h).unwrap().push(v.trim().parse::<f64>().unwrap_or(f64::NAN));
            }
            rows += 1;
        }
        Table { columns, rows }
    }

    pub fn col(&self, name: &str) -> &[f64] {
        self.columns.get(name).unwrap_or_else(|| panic!("no column {name}"))
    }
}
