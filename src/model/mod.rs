//! Model description: the immutable data of an arm (links, joints, coordinates,
//! wrap surfaces, MTCs with their paths and parameters), read from a model
//! directory (`model.toml` + URDF) or imported from OpenSim.
//!
//! A [`Model`] never changes during a run; everything that does lives in the
//! simulation state of later stages.

pub mod addition;
mod build;
pub mod file;
mod muscle_fields;
pub mod muscle_file;
pub mod obj;
pub mod osim;
pub mod params;
pub mod urdf;
pub mod vtp;
pub mod write;

use std::path::{Path, PathBuf};

use nalgebra::{Isometry3, Matrix3, Rotation3, Translation3, Unit, UnitQuaternion, Vector3};

use crate::error::{Error, Result, read_to_string};
pub use file::{MODEL_FORMAT, ModelFile, WrapShape};
pub use params::{
    ActivationDynamicsParams, ActivationModel, ActivationSpec, Arrangement, BuchananParams, CalciumRelation, ContractionModel, ContractionParams, CurveTable, DeGroote2016Params, DelayParams,
    EffectsConfig, EmgFloorForm, EmgFloorParams, FatigueParams, FirstOrderActivation, Haeufle2014Params, HatzeCalciumParams, HatzeGammaParams, HillParameters, HistoryParams, Hof1981Params,
    HofActiveStateParams, LengthDependenceForm, LengthDependentActivationParams, Lloyd2003Params, MeasurementParams, Millard2012Params, MujocoMuscleParams, PassiveModel, PotentiationParams,
    Siebert2008Params, Thelen2003Curves, VanSoest1993Params,
};

/// Name of the model file inside a model directory.
pub const MODEL_FILE_NAME: &str = "model.toml";

/// A rigid link: mass properties and visual meshes, in its own frame.
#[derive(Debug, Clone)]
pub struct Link {
    /// Link name.
    pub name: String,
    /// Mass (kg).
    pub mass: f64,
    /// Centre of mass in the link frame (m).
    pub com: Vector3<f64>,
    /// Inertia about the centre of mass, link axes (kg m²).
    pub inertia: Matrix3<f64>,
    /// Meshes drawn with this link.
    pub visuals: Vec<Visual>,
}

/// A mesh attached to a link.
#[derive(Debug, Clone)]
pub struct Visual {
    /// Mesh file (resolved path).
    pub mesh: PathBuf,
    /// Mesh frame in the link frame.
    pub origin: Isometry3<f64>,
    /// Per-axis scale.
    pub scale: Vector3<f64>,
}

/// How a joint moves.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum JointKind {
    /// No relative motion.
    Fixed,
    /// Rotation about `axis` (child frame) by the value of `coordinate`.
    Revolute {
        /// Unit rotation axis in the joint (child) frame.
        axis: Unit<Vector3<f64>>,
        /// Index into [`Model::coordinates`].
        coordinate: usize,
    },
}

/// A joint between a parent and a child link (URDF semantics: the child frame
/// sits at `origin` in the parent frame and rotates about `axis`).
#[derive(Debug, Clone)]
pub struct Joint {
    /// Joint name.
    pub name: String,
    /// Parent link index.
    pub parent: usize,
    /// Child link index.
    pub child: usize,
    /// Child frame in the parent frame at zero joint angle.
    pub origin: Isometry3<f64>,
    /// Motion type.
    pub kind: JointKind,
}

/// A generalised coordinate (one revolute joint's angle).
#[derive(Debug, Clone)]
pub struct Coordinate {
    /// Coordinate name (OpenSim's, e.g. `r_elbow_flex`).
    pub name: String,
    /// Index of the joint it drives.
    pub joint: usize,
    /// Allowed range [min, max] (rad).
    pub range: [f64; 2],
    /// Default value (rad).
    pub default_value: f64,
    /// Locked by default.
    pub locked: bool,
}

/// Which side of a wrap surface a path may wrap over.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Quadrant {
    /// Axis index 0, 1, 2 (ignored when `sign == 0`).
    pub axis: usize,
    /// +1 or −1 for a constrained side, 0 for all sides.
    pub sign: i32,
}

impl Quadrant {
    /// Parse OpenSim's quadrant names (`all`, `x`, `+x`, `-x`, …, case-insensitive).
    pub fn parse(s: &str) -> Option<Self> {
        let t = s.trim().to_ascii_lowercase();
        let (sign, rest) = match t.as_bytes().first() {
            Some(b'-') => (-1, &t[1..]),
            Some(b'+') => (1, &t[1..]),
            _ => (1, &t[..]),
        };
        match rest {
            "all" | "unassigned" if sign == 1 => Some(Quadrant { axis: 0, sign: 0 }),
            "x" => Some(Quadrant { axis: 0, sign }),
            "y" => Some(Quadrant { axis: 1, sign }),
            "z" => Some(Quadrant { axis: 2, sign }),
            _ => None,
        }
    }

    /// The name written to model files.
    pub fn name(&self) -> String {
        if self.sign == 0 {
            return "all".into();
        }
        let ax = ["x", "y", "z"][self.axis];
        if self.sign > 0 { ax.to_string() } else { format!("-{ax}") }
    }
}

/// A wrap surface fixed to a link.
#[derive(Debug, Clone)]
pub struct WrapObject {
    /// Name.
    pub name: String,
    /// Link index.
    pub body: usize,
    /// Shape.
    pub shape: WrapShape,
    /// Surface frame in the link frame.
    pub pose: Isometry3<f64>,
    /// Active side.
    pub quadrant: Quadrant,
    /// Inactive surfaces are skipped.
    pub active: bool,
}

/// Activity condition of a conditional via point.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PointCondition {
    /// Coordinate index.
    pub coordinate: usize,
    /// Closed range (rad).
    pub range: [f64; 2],
}

/// A path point fixed to a link.
#[derive(Debug, Clone)]
pub struct PathPoint {
    /// Name.
    pub name: String,
    /// Link index.
    pub body: usize,
    /// Position in the link frame (m).
    pub location: Vector3<f64>,
    /// Present for conditional via points.
    pub condition: Option<PointCondition>,
}

/// How an ellipsoid wrap chooses its wrapping plane (OpenSim `PathWrap::method`).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum WrapMethod {
    /// Blend of the axial ("Frans") and fan techniques (OpenSim default).
    Hybrid,
    /// Plane through the midpoint of the chord.
    Midpoint,
    /// Axial technique only.
    Axial,
}

impl WrapMethod {
    /// Parse OpenSim's method names.
    pub fn parse(s: &str) -> Option<Self> {
        match s.trim().to_ascii_lowercase().as_str() {
            "hybrid" => Some(WrapMethod::Hybrid),
            "midpoint" => Some(WrapMethod::Midpoint),
            "axial" => Some(WrapMethod::Axial),
            _ => None,
        }
    }

    /// Name for model files.
    pub fn name(&self) -> &'static str {
        match self {
            WrapMethod::Hybrid => "hybrid",
            WrapMethod::Midpoint => "midpoint",
            WrapMethod::Axial => "axial",
        }
    }
}

/// A path's use of a wrap surface.
#[derive(Debug, Clone, Copy)]
pub struct PathWrap {
    /// Wrap object index.
    pub object: usize,
    /// Plane-selection method (ellipsoids).
    pub method: WrapMethod,
    /// 1-based first and last path point considered (< 1 = path end).
    pub range: [i32; 2],
}

/// The geometric path of an MTC.
#[derive(Debug, Clone)]
pub struct PathDef {
    /// Points, origin to insertion.
    pub points: Vec<PathPoint>,
    /// Wraps in application order.
    pub wraps: Vec<PathWrap>,
}

/// A landmark on a link.
#[derive(Debug, Clone)]
pub struct Marker {
    /// Name.
    pub name: String,
    /// Link index.
    pub body: usize,
    /// Position in the link frame (m).
    pub location: Vector3<f64>,
}

/// One muscle–tendon complex: its path and its parameters.
#[derive(Debug, Clone)]
pub struct Mtc {
    /// Name.
    pub name: String,
    /// Groups (`flexors`, `extensors`, …).
    pub groups: Vec<String>,
    /// Contraction model name.
    pub contraction: ContractionModel,
    /// Shared Hill parameters.
    pub hill: HillParameters,
    /// Thelen 2003 curve parameters (OpenSim defaults when the file has none).
    pub thelen2003: Thelen2003Curves,
    /// Millard 2012 parameters, if imported.
    pub millard2012: Option<Millard2012Params>,
    /// Parameter blocks of the other contraction models, where the file gives them.
    pub contraction_params: ContractionParams,
    /// Excitation → activation model.
    pub activation_model: ActivationModel,
    /// Effects switched on.
    pub effects: EffectsConfig,
    /// First-order activation parameters.
    pub activation: FirstOrderActivation,
    /// Geometric path.
    pub path: PathDef,
}

/// The immutable description of an arm model.
#[derive(Debug, Clone)]
pub struct Model {
    /// Model name.
    pub name: String,
    /// Dynamometer-side measurement errors (zero unless the model file gives them).
    pub measurement: MeasurementParams,
    /// Directory the model was loaded from.
    pub dir: PathBuf,
    /// The model file as read (kept so the model can be written back unchanged).
    pub file: ModelFile,
    /// Links in topological order; index 0 is the root (ground).
    pub links: Vec<Link>,
    /// Joints, each after its parent's joint.
    pub joints: Vec<Joint>,
    /// Generalised coordinates.
    pub coordinates: Vec<Coordinate>,
    /// Wrap surfaces.
    pub wrap_objects: Vec<WrapObject>,
    /// Landmarks.
    pub markers: Vec<Marker>,
    /// MTCs in model order.
    pub mtcs: Vec<Mtc>,
    /// Gravity in the ground frame (m/s²).
    pub gravity: Vector3<f64>,
}

/// Body-fixed X-Y-Z Euler angles of a rotation (inverse of
/// [`rotation_body_fixed_xyz`]).
pub fn body_fixed_xyz_angles(r: &Rotation3<f64>) -> [f64; 3] {
    let m = r.matrix();
    // R = Rx(a) Ry(b) Rz(c): m[(0,2)] = sin b.
    let b = m[(0, 2)].clamp(-1.0, 1.0).asin();
    let (a, c) = if m[(0, 2)].abs() < 1.0 - 1e-12 { ((-m[(1, 2)]).atan2(m[(2, 2)]), (-m[(0, 1)]).atan2(m[(0, 0)])) } else { (m[(2, 1)].atan2(m[(1, 1)]), 0.0) };
    [a, b, c]
}

/// Rotation from OpenSim body-fixed X-Y-Z Euler angles: R = Rx(a)·Ry(b)·Rz(c).
pub fn rotation_body_fixed_xyz(a: [f64; 3]) -> Rotation3<f64> {
    Rotation3::from_axis_angle(&Vector3::x_axis(), a[0]) * Rotation3::from_axis_angle(&Vector3::y_axis(), a[1]) * Rotation3::from_axis_angle(&Vector3::z_axis(), a[2])
}

/// A model file's format tag, checked before anything it names is read.
fn check_format(file: &ModelFile, file_label: &str) -> Result<()> {
    if file.format != MODEL_FORMAT {
        return Err(Error::invalid(file_label, "format", format!("unknown format `{}`", file.format), format!("set `format = \"{MODEL_FORMAT}\"`")));
    }
    Ok(())
}

/// Isometry from a translation and body-fixed X-Y-Z Euler angles.
pub fn isometry_xyz(translation: [f64; 3], xyz_body_rotation: [f64; 3]) -> Isometry3<f64> {
    Isometry3::from_parts(Translation3::new(translation[0], translation[1], translation[2]), UnitQuaternion::from_rotation_matrix(&rotation_body_fixed_xyz(xyz_body_rotation)))
}

impl Model {
    /// Load a model directory (`DIR/model.toml` and the URDF it names).
    pub fn load(dir: impl AsRef<Path>) -> Result<Model> {
        let dir = dir.as_ref();
        let path = if dir.is_file() { dir.to_path_buf() } else { dir.join(MODEL_FILE_NAME) };
        let text = read_to_string(&path)?;
        let file: ModelFile = toml::from_str(&text).map_err(|e| Error::parse(path.display().to_string(), e))?;
        let base = path.parent().unwrap_or(Path::new(".")).to_path_buf();
        Model::from_file(file, &base, &path.display().to_string())
    }

    /// Build a model from a parsed model file whose relative paths start at `base`.
    pub fn from_file(file: ModelFile, base: &Path, file_label: &str) -> Result<Model> {
        check_format(&file, file_label)?;
        let urdf_path = base.join(&file.urdf);
        let robot = urdf::read(&urdf_path)?;
        Model::from_robot(file, robot, base, file_label)
    }

    /// Build a model from the texts of a model file and of the URDF it names
    /// (an embedded model, as the Python package's arm26); the URDF's
    /// relative mesh paths resolve against `base`, as if both files were there.
    pub fn from_texts(model_toml: &str, urdf_text: &str, base: &Path, file_label: &str) -> Result<Model> {
        let file: ModelFile = toml::from_str(model_toml).map_err(|e| Error::parse(file_label, e))?;
        check_format(&file, file_label)?;
        let robot = urdf_rs::read_from_string(urdf_text).map_err(|e| Error::parse(base.join(&file.urdf).display().to_string(), e))?;
        Model::from_robot(file, robot, base, file_label)
    }

    /// Build a model from a model file and a URDF held in memory (e.g. an
    /// import checked before any file is written); mesh paths resolve against `base`.
    pub fn from_parts(file: ModelFile, robot: urdf_rs::Robot, base: &Path, file_label: &str) -> Result<Model> {
        check_format(&file, file_label)?;
        Model::from_robot(file, robot, base, file_label)
    }

    /// Build a model from a parsed model file and its parsed URDF.
    fn from_robot(file: ModelFile, robot: urdf_rs::Robot, base: &Path, file_label: &str) -> Result<Model> {
        let urdf_path = base.join(&file.urdf);
        let urdf::KinematicTree { links, mut joints, joint_index } = urdf::links_and_joints(&robot, &urdf_path)?;
        let coordinates = build::coordinates(&file, &robot, &mut joints, &joint_index, &urdf_path, file_label)?;
        let names = build::Names::new(file_label, &urdf_path, &links, &coordinates);
        let mut wrap_objects: Vec<WrapObject> = Vec::new();
        for w in &file.wrap_objects {
            if wrap_objects.iter().any(|x| x.name == w.name) {
                return Err(Error::invalid(file_label, format!("wrap_objects[{}]", w.name), "duplicate wrap object name", "give every wrap object a unique name"));
            }
            wrap_objects.push(names.wrap_object(w)?);
        }
        let markers = file
            .markers
            .iter()
            .map(|m| {
                let distance = Vector3::from(m.location).norm();
                if !(distance < build::MAX_POINT_DISTANCE_M) {
                    return Err(Error::invalid(
                        file_label,
                        format!("markers[{}].location", m.name),
                        format!("{distance} m from the origin of link `{}`", m.body),
                        "give the marker in metres in its link's frame",
                    ));
                }
                Ok(Marker { name: m.name.clone(), body: names.link(&m.body, format!("markers[{}].body", m.name))?, location: Vector3::from(m.location) })
            })
            .collect::<Result<Vec<_>>>()?;
        let mut mtcs = Vec::new();
        for m in &file.mtcs {
            if mtcs.iter().any(|x: &Mtc| x.name == m.name) {
                return Err(Error::invalid(file_label, format!("mtcs[{}]", m.name), "duplicate MTC name", "give every MTC a unique name"));
            }
            mtcs.push(names.mtc(m, &file, &wrap_objects)?);
        }
        if !file.gravity.iter().all(|g| g.is_finite()) {
            return Err(Error::invalid(file_label, "gravity", "not finite", "e.g. gravity = [0, -9.80665, 0]"));
        }
        let measurement = file.measurement.unwrap_or_default();
        measurement.check(file_label)?;
        Ok(Model { name: file.name.clone(), measurement, dir: base.to_path_buf(), gravity: Vector3::from(file.gravity), file, links, joints, coordinates, wrap_objects, markers, mtcs })
    }

    /// MTCs selected by one name: `all`, a group of the model (`flexors`, …) or an MTC name.
    pub fn members(&self, group: &str) -> Vec<bool> {
        self.mtcs.iter().map(|m| group == "all" || m.name == group || m.groups.iter().any(|g| g == group)).collect()
    }

    /// Index of a coordinate by name.
    pub fn coordinate_index(&self, name: &str) -> Option<usize> {
        self.coordinates.iter().position(|c| c.name == name)
    }

    /// Index of an MTC by name.
    pub fn mtc_index(&self, name: &str) -> Option<usize> {
        self.mtcs.iter().position(|m| m.name == name)
    }

    /// Index of a link by name.
    pub fn link_index(&self, name: &str) -> Option<usize> {
        self.links.iter().position(|l| l.name == name)
    }

    /// Default value of every coordinate.
    pub fn default_pose(&self) -> Vec<f64> {
        self.coordinates.iter().map(|c| c.default_value).collect()
    }

    /// The elbow coordinate: the one named `r_elbow_flex`/`elbow_flexion`, or
    /// else the last revolute coordinate of the chain.
    pub fn elbow_coordinate(&self) -> usize {
        self.coordinates.iter().position(|c| c.name.contains("elbow")).unwrap_or(self.coordinates.len().saturating_sub(1))
    }

    /// The shoulder coordinate, if the model has one.
    pub fn shoulder_coordinate(&self) -> Option<usize> {
        self.coordinates.iter().position(|c| c.name.contains("shoulder"))
    }
}
