//! The model file (`model.toml`): everything about a model that a URDF cannot
//! hold — gravity, coordinate defaults, wrap objects, markers and the MTCs with
//! their path points, wraps and muscle parameters. Read and written with serde;
//! unknown fields are errors, so a typo never passes silently.

use serde::{Deserialize, Serialize};

use super::params::{ContractionModel, EffectsConfig, MeasurementParams, Millard2012Params};

/// Fixed-length number arrays read strictly: serde's `[f64; N]` takes the
/// first N entries of a longer TOML array and drops the rest silently (a
/// `1,5` typed for `1.5` becomes two numbers), so these refuse any other length.
pub mod exact {
    use serde::{Deserialize, Deserializer, de::Error};

    /// `[f64; N]` from an array of exactly N numbers.
    pub fn array<'de, D: Deserializer<'de>, const N: usize>(d: D) -> Result<[f64; N], D::Error> {
        let v = Vec::<f64>::deserialize(d)?;
        let n = v.len();
        v.try_into().map_err(|_| D::Error::custom(format!("expected {N} numbers, found {n}")))
    }

    /// `Option<[f64; N]>`: absent, or an array of exactly N numbers.
    pub fn optional<'de, D: Deserializer<'de>, const N: usize>(d: D) -> Result<Option<[f64; N]>, D::Error> {
        let v = Option::<Vec<f64>>::deserialize(d)?;
        match v {
            None => Ok(None),
            Some(v) => {
                let n = v.len();
                v.try_into().map(Some).map_err(|_| D::Error::custom(format!("expected {N} numbers, found {n}")))
            }
        }
    }
}

/// Version tag written into every model file.
pub const MODEL_FORMAT: &str = "brachium-model/1";

/// Top level of `model.toml`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ModelFile {
    /// Always [`MODEL_FORMAT`].
    pub format: String,
    /// Model name.
    pub name: String,
    /// The URDF holding links (mass, centre of mass, inertia, meshes) and
    /// joints, relative to this file.
    pub urdf: String,
    /// Gravity in the ground frame (m/s²).
    #[serde(deserialize_with = "exact::array")]
    pub gravity: [f64; 3],
    /// Where the model came from, with its licence and credit.
    #[serde(default)]
    pub credits: Vec<String>,
    /// Contraction model used by every MTC that does not name its own
    /// (`thelen2003`, `degroote2016`, …).
    pub default_contraction: ContractionModel,
    /// Physiological effects switched on for every MTC that has no `effects` of its own.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub effects: Option<EffectsConfig>,
    /// Dynamometer-side errors of the measurement (angle offset, torque offset and drift, gravity-correction error).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub measurement: Option<MeasurementParams>,
    /// Per-coordinate settings the URDF cannot express.
    #[serde(default)]
    pub coordinates: Vec<CoordinateFile>,
    /// Wrap surfaces fixed to links.
    #[serde(default)]
    pub wrap_objects: Vec<WrapObjectFile>,
    /// Named landmarks fixed to links.
    #[serde(default)]
    pub markers: Vec<MarkerFile>,
    /// The muscle–tendon complexes, in model order.
    pub mtcs: Vec<MtcFile>,
}

/// Settings of one generalised coordinate (a URDF revolute joint).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct CoordinateFile {
    /// Coordinate name (the URDF joint's name is the coordinate's joint).
    pub name: String,
    /// URDF joint carrying this coordinate.
    pub joint: String,
    /// Default value (rad).
    #[serde(default)]
    pub default_value: f64,
    /// Whether protocols should keep it locked at `default_value` unless told otherwise.
    #[serde(default)]
    pub locked: bool,
}

/// Shape and size of a wrap surface (OpenSim semantics; the cylinder's axis is
/// its local z, centred on z = 0), as the model file gives it and the
/// geometry uses it.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(tag = "type", rename_all = "snake_case", deny_unknown_fields)]
pub enum WrapShape {
    /// Cylinder of `radius` and `length` along local z.
    Cylinder {
        /// Radius (m).
        radius: f64,
        /// Length (m); tangent points beyond ±length/2 on both ends mean no wrap.
        length: f64,
    },
    /// Sphere at the origin.
    Sphere {
        /// Radius (m).
        radius: f64,
    },
    /// Ellipsoid with semi-axes along local x, y, z.
    Ellipsoid {
        /// Semi-axes (m); `dimensions` in the file, as OpenSim names them.
        #[serde(rename = "dimensions")]
        radii: nalgebra::Vector3<f64>,
    },
}

impl WrapShape {
    /// Every dimension positive and finite.
    pub fn is_valid(&self) -> bool {
        // 0.1 mm to 1 m: a wrap surface of an arm (metres, not millimetres).
        let ok = |v: f64| (1e-4..=1.0).contains(&v);
        match *self {
            WrapShape::Cylinder { radius, length } => ok(radius) && ok(length),
            WrapShape::Sphere { radius } => ok(radius),
            WrapShape::Ellipsoid { radii } => radii.iter().all(|r| ok(*r)),
        }
    }
}

/// A wrap surface fixed to a link.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct WrapObjectFile {
    /// Name, referenced by MTC wraps.
    pub name: String,
    /// Link the surface is fixed to.
    pub body: String,
    /// Shape and dimensions.
    pub shape: WrapShape,
    /// Position of the surface frame in the link frame (m).
    #[serde(deserialize_with = "exact::array")]
    pub translation: [f64; 3],
    /// Orientation as body-fixed X-Y-Z Euler angles (rad), as OpenSim's `xyz_body_rotation`.
    #[serde(deserialize_with = "exact::array")]
    pub xyz_body_rotation: [f64; 3],
    /// Active side: `all`, `x`, `-x`, `y`, `-y`, `z` or `-z`.
    pub quadrant: String,
    /// Inactive surfaces are ignored by every path.
    #[serde(default = "yes")]
    pub active: bool,
}

fn yes() -> bool {
    true
}

/// A landmark on a link.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct MarkerFile {
    /// Marker name.
    pub name: String,
    /// Link.
    pub body: String,
    /// Position in the link frame (m).
    #[serde(deserialize_with = "exact::array")]
    pub location: [f64; 3],
}

super::muscle_fields::muscle_file_struct! {
    /// One MTC of the model file.
    #[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
    #[serde(deny_unknown_fields)]
    pub struct MtcFile {
        /// MTC name.
        pub name: String,
        /// Groups it belongs to (`flexors`, `extensors`, anatomical groups…).
        #[serde(default)]
        pub groups: Vec<String>,
        /// Contraction model for this MTC; absent means the model's default.
        #[serde(default, skip_serializing_if = "Option::is_none")]
        pub contraction: Option<ContractionModel>,
    }
    then {
        /// Millard 2012 parameters kept from an OpenSim import.
        #[serde(default, skip_serializing_if = "Option::is_none")]
        pub millard2012: Option<Millard2012Params>,
        /// Physiological effects switched on for this MTC (replaces the model-wide `[effects]`).
        #[serde(default, skip_serializing_if = "Option::is_none")]
        pub effects: Option<EffectsConfig>,
        /// Provenance of this MTC's definition.
        #[serde(default, skip_serializing_if = "Option::is_none")]
        pub source: Option<String>,
        /// Path points, origin first, insertion last.
        pub path: Vec<PathPointFile>,
        /// Wrap surfaces this path may wrap over, in the order OpenSim applies them.
        #[serde(default)]
        pub wraps: Vec<PathWrapFile>,
    }
}

/// A path point; `conditional` makes it a via point that is active only while
/// a coordinate lies in a range (OpenSim `ConditionalPathPoint`).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct PathPointFile {
    /// Point name.
    pub name: String,
    /// Link the point is fixed to.
    pub body: String,
    /// Position in the link frame (m).
    #[serde(deserialize_with = "exact::array")]
    pub location: [f64; 3],
    /// Activity condition, for conditional via points.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub conditional: Option<ConditionFile>,
}

/// Activity range of a conditional path point.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ConditionFile {
    /// Coordinate name.
    pub coordinate: String,
    /// Closed range [min, max] (rad) in which the point is active.
    #[serde(deserialize_with = "exact::array")]
    pub range: [f64; 2],
}

/// Use of a wrap surface by a path.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct PathWrapFile {
    /// Wrap object name.
    pub object: String,
    /// `hybrid`, `midpoint` or `axial` (ellipsoids only; OpenSim `method`).
    #[serde(default = "hybrid")]
    pub method: String,
    /// 1-based first and last path point considered (−1 = path end), OpenSim `range`.
    #[serde(default = "full_range")]
    pub range: [i32; 2],
}

fn hybrid() -> String {
    "hybrid".into()
}

fn full_range() -> [i32; 2] {
    [-1, -1]
}
