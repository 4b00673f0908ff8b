//! The isolated-muscle ergometer: Haeufle et al.'s (2014) `mus01` muscle in
//! an isometric tetanus, released at 0.5 s onto a lever carrying half its
//! F_max; prints the force and the shortening speed after the release (Hill's
//! isotonic experiment). Run: `cargo run --release --example ergometer_quick_release`.

use std::path::Path;

use brachium::model::muscle_file::MuscleFile;
use brachium::muscle::build_isolated;
use brachium::protocol::ergometer::ErgometerProtocol;
use brachium::sim::ergometer::run_unit;

fn main() -> brachium::Result<()> {
    let muscle = MuscleFile::load(Path::new("models/muscles/haeufle2014_mus01.toml"))?;
    let protocol = ErgometerProtocol::load(Path::new("models/ergometer/mus01_quick_release.toml"))?;
    let unit = build_isolated(&muscle, None, protocol.dt_s, "models/muscles/haeufle2014_mus01.toml")?;
    let run = run_unit(unit.view(), &protocol)?;
    println!("time_s,force_n,mtc_speed_mps,ce_velocity_mps");
    // Until the stimulation ends at 0.8 s.
    for (i, t) in run.time.iter().enumerate().filter(|(i, t)| i % 20 == 0 && **t < 0.8) {
        let o = &run.output[i];
        println!("{t:.3},{:.2},{:.4},{:.4}", o.force, run.speed[i], o.fiber_velocity);
    }
    Ok(())
}
