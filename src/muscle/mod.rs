//! Muscle stage: excitation → activation → contraction, with named effects.
//! Knows nothing of the rigid-body plant or of protocols.

pub mod activation;
pub mod contraction;

pub use activation::ActivationDynamics;
pub use contraction::{Contraction, Integrator, MtcInput, MtcOutput};

use crate::error::{Error, Result};
use crate::model::{Model, Mtc};

/// Names of the contraction models brachium implements.
pub const CONTRACTION_MODELS: &[&str] = &["thelen2003"];

/// The runtime muscle of one MTC: its contraction model and activation dynamics.
#[derive(Debug)]
pub struct MtcUnit {
    /// Contraction dynamics.
    pub contraction: Box<dyn Contraction>,
    /// Activation dynamics.
    pub activation: ActivationDynamics,
}

/// Build the contraction model `name` for MTC `mtc`.
pub fn build_contraction(mtc: &Mtc, name: &str, file: &str) -> Result<Box<dyn Contraction>> {
    match name {
        "thelen2003" => Ok(Box::new(contraction::thelen2003::Thelen2003::new(mtc.hill, mtc.thelen2003, mtc.activation.a_min))),
        other => Err(Error::invalid(
            file,
            format!("mtcs[{}].contraction", mtc.name),
            format!("unknown contraction model `{other}`"),
            format!("use one of: {}", CONTRACTION_MODELS.join(", ")),
        )),
    }
}

/// Build every MTC's muscle; `override_model` replaces each MTC's contraction model.
pub fn build(model: &Model, override_model: Option<&str>) -> Result<Vec<MtcUnit>> {
    model
        .mtcs
        .iter()
        .map(|m| {
            let name = override_model.unwrap_or(&m.contraction);
            let file = if override_model.is_some() { "<cli --muscle-model>" } else { "model.toml" };
            Ok(MtcUnit {
                contraction: build_contraction(m, name, file)?,
                activation: ActivationDynamics::FirstOrder(activation::FirstOrder { params: m.activation }),
            })
        })
        .collect()
}
