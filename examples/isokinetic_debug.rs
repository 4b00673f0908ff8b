use brachium::control::Constant;
use brachium::model::Model;
use brachium::protocol::{DynamometerSettings, Mode};
use brachium::session;
use brachium::sim::SimOptions;
fn main() {
    let m = Model::load("models/arm26").unwrap();
    let text = std::fs::read_to_string("tests/fixtures/opensim/isokinetic_torque.csv").unwrap();
    let v: f64 = 60.0;
    for dt in [0.5e-3, 0.1e-3] {
    let o = SimOptions { dt, muscle_model: Some("thelen2003".into()), exclude: vec!["BRD".into()], initial_speed: v.to_radians(), ..Default::default() };
    let mut ctl = Constant { values: session::levels(&m, "flexors=1", 0.0).unwrap(), as_activation: false };
    let mode = Mode::Isokinetic { from_deg: 10.0, to_deg: 130.0, velocity_dps: v, ramp_s: 0.0, preactivate_s: 0.0, free_when_slower: false };
    let res = session::trial(&m, "x", mode, DynamometerSettings::default(), 2.0, &o, &mut ctl).unwrap();
    for l in text.lines().filter(|l| l.starts_with("60,flexion")) {
        let c: Vec<f64> = l.split(',').skip(3).map(|s| s.parse().unwrap()).collect();
        let k = res.time.iter().position(|x| (x - c[0]).abs() < 1e-9).unwrap();
        if (c[0] * 1000.0).round() as i64 % 200 == 0 { println!("dt {dt} t {:.3} q {:.2}/{:.2} ours {:.4} osim {:.4} diff {:.3}", c[0], res.elbow[k].to_degrees(), c[1], res.mtc_torque[k], c[2], res.mtc_torque[k]-c[2]); }
    }}
}
