//! The contraction models brachium implements, by the names model files,
//! muscle files and `--muscle-model` use.

use serde::{Deserialize, Serialize};

/// A contraction model (the paper and its variant).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Serialize, Deserialize)]
pub enum ContractionModel {
    /// Thelen 2003 as in OpenSim's `Thelen2003Muscle` (rigid-tendon start, elastic tendon).
    #[serde(rename = "thelen2003")]
    Thelen2003,
    /// De Groote et al. 2016's smooth curves, tendon force as the state.
    #[serde(rename = "degroote2016")]
    DeGroote2016,
    /// Lloyd & Besier 2003, elastic tendon solved for equilibrium each step.
    #[serde(rename = "lloyd2003")]
    Lloyd2003,
    /// Lloyd & Besier 2003, the fibre length integrated (CEINMS's "integrated" solver).
    #[serde(rename = "lloyd2003_integrated")]
    Lloyd2003Integrated,
    /// Lloyd & Besier 2003 with a stiff tendon (CEINMS's "stiff" solver).
    #[serde(rename = "lloyd2003_stiff")]
    Lloyd2003Stiff,
    /// Haeufle et al. 2014 (CE, PEE, SEE, SDE; Hatze's activation).
    #[serde(rename = "haeufle2014")]
    Haeufle2014,
    /// van Soest & Bobbert 1993.
    #[serde(rename = "vansoest1993")]
    VanSoest1993,
    /// Siebert et al. 2008, CE ∥ PE in series with SE.
    #[serde(rename = "siebert2008")]
    Siebert2008,
    /// Siebert et al. 2008, PE in parallel with CE + SE.
    #[serde(rename = "siebert2008_cese")]
    Siebert2008Cese,
    /// Siebert et al. 2008 with the linearised passive element.
    #[serde(rename = "siebert2008_linear")]
    Siebert2008Linear,
    /// Hof & van den Berg 1981's joint-level model.
    #[serde(rename = "hof1981")]
    Hof1981,
    /// MuJoCo's muscle actuator (rigid tendon, piecewise-quadratic curves).
    #[serde(rename = "mujoco")]
    Mujoco,
}

impl ContractionModel {
    /// Every model, in a fixed order.
    pub const ALL: [ContractionModel; 12] = [
        ContractionModel::Thelen2003,
        ContractionModel::DeGroote2016,
        ContractionModel::Lloyd2003,
        ContractionModel::Lloyd2003Integrated,
        ContractionModel::Lloyd2003Stiff,
        ContractionModel::Haeufle2014,
        ContractionModel::VanSoest1993,
        ContractionModel::Siebert2008,
        ContractionModel::Siebert2008Cese,
        ContractionModel::Siebert2008Linear,
        ContractionModel::Hof1981,
        ContractionModel::Mujoco,
    ];

    /// The name files use.
    pub fn name(self) -> &'static str {
        match self {
            ContractionModel::Thelen2003 => "thelen2003",
            ContractionModel::DeGroote2016 => "degroote2016",
            ContractionModel::Lloyd2003 => "lloyd2003",
            ContractionModel::Lloyd2003Integrated => "lloyd2003_integrated",
            ContractionModel::Lloyd2003Stiff => "lloyd2003_stiff",
            ContractionModel::Haeufle2014 => "haeufle2014",
            ContractionModel::VanSoest1993 => "vansoest1993",
            ContractionModel::Siebert2008 => "siebert2008",
            ContractionModel::Siebert2008Cese => "siebert2008_cese",
            ContractionModel::Siebert2008Linear => "siebert2008_linear",
            ContractionModel::Hof1981 => "hof1981",
            ContractionModel::Mujoco => "mujoco",
        }
    }

    /// The names, comma separated (for error messages and help).
    pub fn names() -> String {
        Self::ALL.iter().map(|m| m.name()).collect::<Vec<_>>().join(", ")
    }
}

impl std::fmt::Display for ContractionModel {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(self.name())
    }
}

impl std::str::FromStr for ContractionModel {
    type Err = String;
    /// A model by its file name; the error lists the names.
    fn from_str(s: &str) -> Result<Self, String> {
        Self::ALL.iter().copied().find(|m| m.name() == s.trim()).ok_or_else(|| format!("unknown contraction model `{s}`: use one of {}", Self::names()))
    }
}
