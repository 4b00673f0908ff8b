//! Muscles of an OpenSim model's `<ForceSet>`: Thelen2003Muscle and
//! Millard2012EquilibriumMuscle, their Hill parameters, curves, activation
//! and geometry paths (path points, conditional points, wraps).

use roxmltree::Node;

use super::Skeleton;
use super::xml::Ctx;
use crate::error::Result;
use crate::model::file::{ConditionFile, MtcFile, PathPointFile, PathWrapFile, WrapObjectFile};
use crate::model::params::{ContractionModel, DeGroote2016Params, FirstOrderActivation, Millard2012Params, Thelen2003Curves};

/// What the muscle reader needs besides the XML.
pub(super) struct MuscleContext<'s> {
    pub skeleton: &'s Skeleton<'s>,
    pub coordinates: Vec<String>,
    pub wrap_objects: &'s [WrapObjectFile],
    pub source_name: String,
}

/// The MTCs and the model's default contraction model (the first muscle's).
pub(super) fn read_muscles<'a>(ctx: &Ctx<'a>, m: Node<'a, 'a>, mc: &MuscleContext, warnings: &mut Vec<String>) -> Result<(Vec<MtcFile>, ContractionModel)> {
    let mut mtcs: Vec<MtcFile> = Vec::new();
    let mut default_contraction = ContractionModel::Thelen2003;
    let Some(fs) = ctx.child(m, "ForceSet") else { return Ok((mtcs, default_contraction)) };
    for f in ctx.objects(fs) {
        let (mut mtc, contraction) = read_muscle(ctx, f, mc, warnings)?;
        if mtcs.is_empty() {
            default_contraction = contraction;
        }
        mtc.contraction = (contraction != default_contraction).then_some(contraction);
        mtcs.push(mtc);
    }
    Ok((mtcs, default_contraction))
}

/// One muscle and the name of the contraction model it is simulated with.
fn read_muscle<'a>(ctx: &Ctx<'a>, f: Node<'a, 'a>, mc: &MuscleContext, warnings: &mut Vec<String>) -> Result<(MtcFile, ContractionModel)> {
    let source_name = &mc.source_name;
    let kind = f.tag_name().name();
    if !matches!(kind, "Thelen2003Muscle" | "Millard2012EquilibriumMuscle") {
        return Err(ctx.err(f, format!("{kind} is not supported (supported forces: Thelen2003Muscle, Millard2012EquilibriumMuscle)")));
    }
    let name = f.attribute("name").unwrap_or("").to_string();
    let gp = ctx.child(f, "GeometryPath").ok_or_else(|| ctx.err(f, "muscle without <GeometryPath>"))?;
    let path = read_path_points(ctx, gp, mc)?;
    let wraps = read_path_wraps(ctx, gp, mc.wrap_objects)?;
    if !ctx.bool_or(f, "appliesForce", true)? {
        warnings.push(format!("{source_name}:{}: muscle `{name}` has appliesForce=false in OpenSim; brachium imports it as an ordinary MTC (exclude it with --exclude)", ctx.line(f)));
    }
    let fmax = ctx.f64_req(f, "max_isometric_force")?;
    let lopt = ctx.f64_req(f, "optimal_fiber_length")?;
    let lts = ctx.f64_req(f, "tendon_slack_length")?;
    check_mtc_lengths(ctx, f, &name, lopt, lts)?;
    let penn = ctx.f64_or(f, "pennation_angle_at_optimal", 0.0)?;
    let vmax = ctx.f64_or(f, "max_contraction_velocity", 10.0)?;
    if ctx.bool_or(f, "ignore_tendon_compliance", false)? {
        warnings.push(format!("{source_name}:{}: muscle `{name}` ignores tendon compliance in OpenSim; brachium's models keep the tendon elastic", ctx.line(f)));
    }
    let (thelen2003, millard2012, activation, contraction) = if kind == "Thelen2003Muscle" {
        let (t, a) = thelen(ctx, f)?;
        (Some(t), None, a, ContractionModel::Thelen2003)
    } else {
        let (p, a) = millard(ctx, f)?;
        warnings.push(format!("{source_name}:{}: `{name}` is a Millard2012EquilibriumMuscle; its parameters are kept under [mtcs.millard2012] and it is simulated with degroote2016 (the analytic curves closest to Millard's defaults) with Millard's fibre damping and tendon and passive-fibre strains; choose another with --muscle-model", ctx.line(f)));
        (None, Some(p), a, ContractionModel::DeGroote2016)
    };
    // Audit defect D9: the DeGroote stand-in keeps Millard's damping and strains (it ran undamped before).
    let degroote2016 = millard2012.map(|p| DeGroote2016Params {
        tendon_strain_at_one_norm_force: p.tendon_strain_at_one_norm_force,
        passive_fiber_strain_at_one_norm_force: p.fiber_strain_at_one_norm_force,
        fiber_damping: p.fiber_damping,
        ..DeGroote2016Params::default()
    });
    let mtc = MtcFile {
        name,
        groups: Vec::new(),
        contraction: None,
        max_isometric_force: fmax,
        optimal_fiber_length: lopt,
        tendon_slack_length: lts,
        pennation_angle_at_optimal: penn,
        max_contraction_velocity: vmax,
        thelen2003,
        millard2012,
        degroote2016,
        lloyd2003: None,
        haeufle2014: None,
        vansoest1993: None,
        hof1981: None,
        siebert2008: None,
        mujoco: None,
        activation,
        activation_dynamics: None,
        effects: None,
        source: Some(format!("{kind} `{}` of {source_name}", f.attribute("name").unwrap_or(""))),
        path,
        wraps,
    };
    Ok((mtc, contraction))
}

/// A Thelen2003Muscle's curve parameters and first-order activation (OpenSim's defaults where absent).
fn thelen<'a>(ctx: &Ctx<'a>, f: Node<'a, 'a>) -> Result<(Thelen2003Curves, FirstOrderActivation)> {
    let d = Thelen2003Curves::default();
    let t = Thelen2003Curves {
        fmax_tendon_strain: ctx.f64_or(f, "FmaxTendonStrain", d.fmax_tendon_strain)?,
        fmax_muscle_strain: ctx.f64_or(f, "FmaxMuscleStrain", d.fmax_muscle_strain)?,
        kshape_active: ctx.f64_or(f, "KshapeActive", d.kshape_active)?,
        kshape_passive: ctx.f64_or(f, "KshapePassive", d.kshape_passive)?,
        af: ctx.f64_or(f, "Af", d.af)?,
        flen: ctx.f64_or(f, "Flen", d.flen)?,
        eccentric_slope_ratio: d.eccentric_slope_ratio,
        vmax_activation_dependence: d.vmax_activation_dependence,
        passive_onset: d.passive_onset,
    };
    let a = FirstOrderActivation {
        tau_act: ctx.f64_or(f, "activation_time_constant", 0.015)?,
        tau_deact: ctx.f64_or(f, "deactivation_time_constant", 0.050)?,
        a_min: ctx.f64_or(f, "minimum_activation", 0.01)?,
    };
    Ok((t, a))
}

/// A Millard2012EquilibriumMuscle's parameters and first-order activation (OpenSim's defaults where absent).
fn millard<'a>(ctx: &Ctx<'a>, f: Node<'a, 'a>) -> Result<(Millard2012Params, FirstOrderActivation)> {
    let d = Millard2012Params::default();
    let strain = |curve: &str, default: f64| -> Result<f64> { ctx.child(f, curve).map(|c| ctx.f64_or(c, "strain_at_one_norm_force", default)).transpose().map(|v| v.unwrap_or(default)) };
    let p = Millard2012Params {
        fiber_damping: ctx.f64_or(f, "fiber_damping", d.fiber_damping)?,
        minimum_activation: ctx.f64_or(f, "minimum_activation", d.minimum_activation)?,
        tendon_strain_at_one_norm_force: strain("TendonForceLengthCurve", d.tendon_strain_at_one_norm_force)?,
        fiber_strain_at_one_norm_force: strain("FiberForceLengthCurve", d.fiber_strain_at_one_norm_force)?,
    };
    let a = FirstOrderActivation { tau_act: ctx.f64_or(f, "activation_time_constant", 0.010)?, tau_deact: ctx.f64_or(f, "deactivation_time_constant", 0.040)?, a_min: p.minimum_activation };
    Ok((p, a))
}

/// Longest plausible muscle–tendon unit (m): human MTCs are under 0.6 m
/// (sartorius); beyond this an OpenSim model's lengths are in another unit.
const MAX_MTC_LENGTH_M: f64 = 2.0;

/// Refuse fibre and tendon lengths no muscle has: not positive, or longer
/// than [`MAX_MTC_LENGTH_M`] together — the mark of a model written in
/// millimetres (arm26's BIClong would be 116 mm + 272 mm = 388 m).
fn check_mtc_lengths(ctx: &Ctx, f: Node, name: &str, lopt: f64, lts: f64) -> Result<()> {
    if !(lopt > 0.0 && lts >= 0.0) {
        return Err(ctx.err(f, format!("muscle `{name}`: optimal_fiber_length {lopt} must be positive and tendon_slack_length {lts} not negative (m)")));
    }
    if lopt + lts > MAX_MTC_LENGTH_M {
        return Err(ctx.err(
            f,
            format!(
                "muscle `{name}`: optimal_fiber_length + tendon_slack_length = {} m, longer than any muscle–tendon unit (< {MAX_MTC_LENGTH_M} m); the model looks like it is in millimetres — OpenSim lengths are metres: divide every length (fibre, tendon, path points, body offsets) by 1000",
                lopt + lts
            ),
        ));
    }
    Ok(())
}

/// A GeometryPath's `<PathPointSet>`, located in the link frames.
fn read_path_points<'a>(ctx: &Ctx<'a>, gp: Node<'a, 'a>, mc: &MuscleContext) -> Result<Vec<PathPointFile>> {
    let mut path = Vec::new();
    let pps = ctx.child(gp, "PathPointSet").ok_or_else(|| ctx.err(gp, "no <PathPointSet>"))?;
    for p in ctx.objects(pps) {
        let pk = p.tag_name().name();
        if !matches!(pk, "PathPoint" | "ConditionalPathPoint") {
            return Err(ctx.err(p, format!("{pk} is not supported (supported: PathPoint, ConditionalPathPoint)")));
        }
        let frame = ctx.text(p, "socket_parent_frame").ok_or_else(|| ctx.err(p, "missing <socket_parent_frame>"))?;
        let (body, location) = mc.skeleton.locate(ctx, &frame, ctx.vec3_or(p, "location", [0.0; 3])?, p)?;
        let conditional = if pk == "ConditionalPathPoint" {
            let c = ctx.text(p, "socket_coordinate").ok_or_else(|| ctx.err(p, "missing <socket_coordinate>"))?;
            let cname = c.rsplit('/').next().unwrap_or("").to_string();
            if !mc.coordinates.contains(&cname) {
                return Err(ctx.err(p, format!("coordinate `{c}` does not exist")));
            }
            let r = ctx.numbers(p, "range")?.ok_or_else(|| ctx.err(p, "missing <range>"))?;
            if r.len() != 2 || !(r[0] <= r[1]) {
                return Err(ctx.err(p, "range must be two numbers, min ≤ max"));
            }
            Some(ConditionFile { coordinate: cname, range: [r[0], r[1]] })
        } else {
            None
        };
        path.push(PathPointFile { name: p.attribute("name").unwrap_or("").to_string(), body, location, conditional });
    }
    Ok(path)
}

/// A GeometryPath's `<PathWrapSet>`.
fn read_path_wraps<'a>(ctx: &Ctx<'a>, gp: Node<'a, 'a>, wrap_objects: &[WrapObjectFile]) -> Result<Vec<PathWrapFile>> {
    let mut wraps = Vec::new();
    let Some(pws) = ctx.child(gp, "PathWrapSet") else { return Ok(wraps) };
    for w in ctx.objects(pws) {
        if !w.has_tag_name("PathWrap") {
            return Err(ctx.err(w, "expected <PathWrap>"));
        }
        let object = ctx.text(w, "wrap_object").ok_or_else(|| ctx.err(w, "missing <wrap_object>"))?;
        if !wrap_objects.iter().any(|o| o.name == object) {
            return Err(ctx.err(w, format!("wrap object `{object}` does not exist")));
        }
        let method = ctx.text(w, "method").unwrap_or_else(|| "hybrid".into());
        if crate::model::WrapMethod::parse(&method).is_none() {
            return Err(ctx.err(w, format!("unknown wrap method `{method}`")));
        }
        let r = ctx.numbers(w, "range")?.unwrap_or(vec![-1.0, -1.0]);
        if r.len() != 2 {
            return Err(ctx.err(w, "range must be two integers"));
        }
        wraps.push(PathWrapFile { object, method, range: [r[0] as i32, r[1] as i32] });
    }
    Ok(wraps)
}
