//! Issue 12 item 5: a protocol's trials run in parallel (rayon) give the
//! results of running them one by one, to the bit, in the protocol's order.

mod common;
use common::root;

use brachium::geometry::table_cache::TableCache;
use brachium::model::Model;
use brachium::session;

#[test]
fn parallel_trials_equal_serial_trials_bit_for_bit() {
    let m = Model::load(root("models/arm26")).unwrap();
    let mut p = session::builtin_session(&m, 7);
    // Every kind of trial of the built-in session, shortened: isometric, isokinetic, passive.
    let mut kinds = std::collections::BTreeMap::new();
    for t in &p.trials {
        kinds.entry(format!("{:?}", std::mem::discriminant(&t.mode))).or_insert_with(Vec::new).push(t.clone());
    }
    p.trials = kinds.values().flat_map(|v| v.iter().take(2).cloned()).collect();
    assert!(p.trials.len() >= 4, "{} trials", p.trials.len());
    let dir = std::path::Path::new(".");
    let mut cache = TableCache::default();
    let serial: Vec<_> = p.trials.iter().map(|t| session::run_trial(&m, &p, t, dir, &mut cache).unwrap()).collect();
    let done = std::sync::atomic::AtomicUsize::new(0);
    let parallel = session::run_trials(&m, &p, dir, &mut cache, &|_| {
        done.fetch_add(1, std::sync::atomic::Ordering::Relaxed);
    })
    .unwrap();
    assert_eq!(done.into_inner(), p.trials.len());
    assert_eq!(serial.len(), parallel.len());
    for (s, q) in serial.iter().zip(&parallel) {
        assert_eq!(s.name, q.name);
        assert!(s == q, "{} differs", s.name);
    }
}
