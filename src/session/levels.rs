//! Which MTCs a command-line or protocol spec selects, and the levels it gives them.

use crate::error::{Error, Result};
use crate::model::Model;

/// Which MTCs a spec selects (`GROUP`, MTC names, `all`, comma separated).
pub fn select(model: &Model, spec: &str, field: &str) -> Result<Vec<bool>> {
    let mut v = vec![false; model.mtcs.len()];
    for g in spec.split(',').map(str::trim).filter(|s| !s.is_empty()) {
        let m = model.members(g);
        if !m.iter().any(|x| *x) {
            return Err(Error::invalid(field, g, "no MTC or group of that name", "use all, an MTC name or a group of the model (flexors, extensors, …)"));
        }
        for (a, b) in v.iter_mut().zip(m) {
            *a |= b;
        }
    }
    Ok(v)
}

/// Activation or excitation level per MTC from `GROUP=VALUE` items
/// (GROUP: an MTC name, a group of the model such as `flexors`, or `all`).
pub fn levels(model: &Model, spec: &str, default: f64) -> Result<Vec<f64>> {
    let mut v = vec![default; model.mtcs.len()];
    for item in spec.split(',').map(str::trim).filter(|s| !s.is_empty()) {
        let (g, val) = item.split_once('=').ok_or_else(|| Error::invalid("<levels>", item, "expected GROUP=VALUE", "e.g. flexors=1,extensors=0"))?;
        let val: f64 = val.trim().parse().map_err(|_| Error::invalid("<levels>", item, "value is not a number", "give a value in [0, 1]"))?;
        if !(0.0..=1.0).contains(&val) {
            return Err(Error::invalid("<levels>", item, "value outside [0, 1]", "give a value in [0, 1]"));
        }
        for (k, on) in select(model, g.trim(), "<levels>")?.iter().enumerate() {
            if *on {
                v[k] = val;
            }
        }
    }
    Ok(v)
}
