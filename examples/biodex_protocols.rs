//! Every dynamometer mode from one protocol file
//! (`models/protocols/biodex_modes.toml`): isometric, isokinetic with
//! synthetic EMG, isotonic, passive and free; prints each trial's peak
//! flexion and extension torque. Run: `cargo run --release --example biodex_protocols`.

use std::path::Path;

use brachium::geometry::table_cache::TableCache;
use brachium::model::Model;
use brachium::protocol::files::ProtocolFile;
use brachium::session::{peaks, run_trial};

fn main() -> brachium::Result<()> {
    let path = Path::new("models/protocols/biodex_modes.toml");
    let p = ProtocolFile::load(path)?;
    let dir = path.parent().unwrap_or(Path::new("."));
    let model = Model::load(dir.join(p.model.as_ref().expect("the file names its model")))?;
    let mut cache = TableCache::default();
    println!("trial,peak_flexion_nm,at_deg,peak_extension_nm,at_deg");
    for spec in &p.trials {
        let res = run_trial(&model, &p, spec, dir, &mut cache)?;
        let pk = peaks(&res);
        println!("{},{:.2},{:.1},{:.2},{:.1}", spec.name, pk.flexion.0, pk.flexion.1, pk.extension.0, pk.extension.1);
    }
    Ok(())
}
