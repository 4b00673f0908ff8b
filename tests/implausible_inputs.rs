//! Issue 11 item 4: values that parse but cannot be right are refused by
//! name, not simulated. Each case is one the fuzz harness
//! (`tests/fuzz_inputs.rs`) found accepted; the expected refusal is the
//! issue's ("no silent nonsense": physically impossible values, unit
//! mistakes, velocity columns that disagree with d(angle)/dt, TOML arrays of
//! the wrong length).

use std::path::{Path, PathBuf};

use brachium::model::Model;
use brachium::protocol::trial::Trial;

fn root(p: &str) -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join(p)
}

fn arm26_texts() -> (String, String) {
    (std::fs::read_to_string(root("models/arm26/model.toml")).unwrap(), std::fs::read_to_string(root("models/arm26/arm26.urdf")).unwrap())
}

/// The arm26 model with `from` replaced (once) by `to` in the file `which`; the error text.
fn model_error(which: &str, from: &str, to: &str) -> String {
    let (mut toml, mut urdf) = arm26_texts();
    let text = if which == "toml" { &mut toml } else { &mut urdf };
    assert!(text.contains(from), "{from} is not in arm26's {which}");
    *text = text.replacen(from, to, 1);
    match Model::from_texts(&toml, &urdf, &root("models/arm26"), "model.toml") {
        Ok(_) => panic!("accepted {from} → {to}"),
        Err(e) => e.to_string(),
    }
}

#[test]
fn impossible_model_values_are_refused_by_field() {
    // Hill parameters far outside physiology (largest human muscles: a few kN, fibres under 0.5 m).
    let e = model_error("toml", "max_isometric_force = 798.52", "max_isometric_force = 1e300");
    assert!(e.contains("max_isometric_force") && e.contains("physiology"), "{e}");
    let e = model_error("toml", "optimal_fiber_length = 0.1138", "optimal_fiber_length = 1e9");
    assert!(e.contains("optimal_fiber_length"), "{e}");
    // A negative Thelen passive shape factor.
    let e = model_error("toml", "kshape_passive = 4.0", "kshape_passive = -1e300");
    assert!(e.contains("kshape_passive"), "{e}");
    // ρ of Thelen eq 6 above 1: V_max would turn negative at low activation.
    let e = model_error("toml", "flen = 1.8", "flen = 1.8\nvmax_activation_dependence = 1.5");
    assert!(e.contains("thelen2003.vmax_activation_dependence") && e.contains("0–1"), "{e}");
    let e = model_error("toml", "flen = 1.8", "flen = 1.8\neccentric_slope_ratio = 0.0");
    assert!(e.contains("thelen2003.eccentric_slope_ratio") && e.contains("not positive"), "{e}");
    // MuJoCo's force–length curve must peak inside (lmin, lmax), its lengthening plateau be above 1.
    let e = model_error("toml", "flen = 1.8\n", "flen = 1.8\n\n[mtcs.mujoco]\nlmin = 1.2\nlmax = 1.6\nfpmax = 1.3\nfvmax = 1.2\n");
    assert!(e.contains("mtcs[TRIlong].mujoco.lmin") && e.contains("bracket 1"), "{e}");
    let e = model_error("toml", "flen = 1.8\n", "flen = 1.8\n\n[mtcs.mujoco]\nlmin = 0.5\nlmax = 1.6\nfpmax = 1.3\nfvmax = 0.9\n");
    assert!(e.contains("mujoco.fvmax") && e.contains("not above 1"), "{e}");
    let e = model_error("toml", "flen = 1.8\n", "flen = 1.8\n\n[mtcs.degroote2016]\npassive_onset = 0.1\n");
    assert!(e.contains("degroote2016.passive_onset") && e.contains("(0.2, 2)"), "{e}");
    let e = model_error("toml", "flen = 1.8", "flen = 1.8\npassive_onset = -0.9");
    assert!(e.contains("thelen2003.passive_onset") && e.contains("not positive"), "{e}");
    // `1,5` typed for 1.5 makes a location of four numbers: toml would drop the fourth silently.
    let e = model_error("toml", "location = [-0.039235, ", "location = [-0.039235, 1,5, ");
    assert!(e.contains("expected 3 numbers, found 5") && e.contains("line 300"), "{e}");
    // A path point 5 m from its link (a model in millimetres, or a typo).
    let e = model_error("toml", "location = [-0.039235, ", "location = [-5.039235, ");
    assert!(e.contains("location") && e.contains("m from the origin of link"), "{e}");
    // A wrap range beyond the path's points.
    let e = model_error("toml", "range = [-1, -1]", "range = [16, -1]");
    assert!(e.contains("wraps[TRI].range") && e.contains("[16, -1]"), "{e}");
    // A wrap cylinder of 1e300 m.
    let e = model_error("toml", "dimensions = [0.015, 0.015, 0.1]", "dimensions = [1e300, 0.015, 0.1]");
    assert!(e.contains("wrap_objects") && e.contains("0.1 mm–1 m"), "{e}");
    // A forearm of 1e-12 kg, a joint 1e300 m away.
    let e = model_error("urdf", "<mass value=\"1.534315\"/>", "<mass value=\"1e-12\"/>");
    assert!(e.contains("mass") && e.contains("no body of an arm"), "{e}");
    let e = model_error("urdf", "<origin xyz=\"0 0 0\" rpy=\"0 0 0\"/>", "<origin xyz=\"1e300 0 0\" rpy=\"0 0 0\"/>");
    assert!(e.contains("xyz"), "{e}");
}

fn arm26() -> Model {
    Model::load(root("models/arm26")).unwrap()
}

/// A 1 kHz isokinetic trial, 10→130° at 120 °/s, with `velocity(k)` in the
/// velocity column, angles scaled by `angle_scale`, `torque` as given and
/// an EMG channel `emg(k)` at 1 kHz mapped to BIClong; the trial's error text.
fn trial_error(name: &str, angle_scale: f64, velocity: impl Fn(f64) -> f64, torque: impl Fn(usize) -> f64, emg: impl Fn(usize) -> f64) -> String {
    trial_error_noisy(name, angle_scale, |_| 0.0, velocity, torque, emg)
}

/// [`trial_error`] with `angle_noise(k)` degrees added to the angle column.
fn trial_error_noisy(name: &str, angle_scale: f64, angle_noise: impl Fn(usize) -> f64, velocity: impl Fn(f64) -> f64, torque: impl Fn(usize) -> f64, emg: impl Fn(usize) -> f64) -> String {
    let dir = std::env::temp_dir().join(format!("brachium-implausible-{}-{name}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let n = 1001;
    let mut data = String::from("time_s,elbow_deg,elbow_velocity_dps,torque_nm\n");
    let mut e = String::from("time_s,biceps\n");
    for k in 0..n {
        let t = k as f64 * 1e-3;
        let angle = 10.0 + 120.0 * t + angle_noise(k);
        data.push_str(&format!("{t:.3},{},{},{}\n", angle * angle_scale, velocity(120.0), torque(k)));
        e.push_str(&format!("{t:.3},{:e}\n", emg(k)));
    }
    std::fs::write(dir.join("t.csv"), data).unwrap();
    std::fs::write(dir.join("t_emg.csv"), e).unwrap();
    let sidecar = dir.join("t.toml");
    std::fs::write(
        &sidecar,
        "format = \"brachium-trial/1\"\nname = \"t\"\ndata = \"t.csv\"\nsample_rate_hz = 1000.0\n\
         protocol = { mode = \"isokinetic\", from_deg = 10.0, to_deg = 130.0, velocity_dps = 120.0 }\n\
         [columns]\ntime = \"time_s\"\nangle = \"elbow_deg\"\nvelocity = \"elbow_velocity_dps\"\ntorque = \"torque_nm\"\n\
         [emg]\nfile = \"t_emg.csv\"\nsample_rate_hz = 1000.0\nchain = \"seed003\"\n[emg.channels]\nbiceps = [\"BIClong\"]\n",
    )
    .unwrap();
    let r = Trial::load(&sidecar, &arm26());
    std::fs::remove_dir_all(&dir).unwrap();
    match r {
        Ok(_) => String::new(),
        Err(e) => e.to_string(),
    }
}

/// Surface EMG of about 0.1 mV, alternating in sign (never a spike).
fn emg(k: usize) -> f64 {
    1e-4 * if k.is_multiple_of(2) { 1.0 } else { -0.8 }
}

#[test]
fn trial_data_that_cannot_be_right_is_refused_by_column() {
    // The reference: a consistent trial loads.
    assert_eq!(trial_error("ok", 1.0, |v| v, |_| 20.0, emg), "");
    // An encoder's ±0.1° noise on the angle (up to ±100 °/s in a 1 ms difference) with a clean velocity column: loads.
    assert_eq!(trial_error_noisy("noisy", 1.0, |k| 0.1 * (((k * 7919) % 13) as f64 / 6.0 - 1.0), |v| v, |_| 20.0, emg), "");
    // Velocity in rad/s under a deg/s header: 1/57.3 of d(angle)/dt.
    let e = trial_error("rad_velocity", 1.0, |v| v.to_radians(), |_| 20.0, emg);
    assert!(e.contains("columns.velocity") && e.contains("0.017 × the angle's derivative"), "{e}");
    // A flipped sign.
    let e = trial_error("flipped", 1.0, |v| -v, |_| 20.0, emg);
    assert!(e.contains("-1.000 ×"), "{e}");
    // Angles in radians declared as degrees (the column spans 0.17–2.27).
    let e = trial_error("rad_angle", std::f64::consts::PI / 180.0, |v| v.to_radians(), |_| 20.0, emg);
    assert!(e.contains("units.angle") && e.contains("radians, not degrees"), "{e}");
    // A torque of -1e300 N m in one row.
    let e = trial_error("torque", 1.0, |v| v, |k| if k == 500 { -1e300 } else { 20.0 }, emg);
    assert!(e.contains("columns.torque") && e.contains("row 502"), "{e}");
    // An EMG sample of 999 V in 0.1 mV EMG.
    let e = trial_error("spike", 1.0, |v| v, |_| 20.0, |k| if k == 300 { -999.0 } else { emg(k) });
    assert!(e.contains("emg.channels.biceps") && e.contains("sample 300"), "{e}");
}
