//! brachium's own stages of the step loop allocate nothing: a counting global
//! allocator (counting on this thread only) sees no allocation in 2000
//! geometry updates, muscle-pipeline steps, machine steps and controller
//! calls. rapier 0.36 does allocate a few small buffers each step — in its
//! step (the multibody solver's buffers) and in every mutable body access of
//! its public API (RigidBodySet's modification tracking), both seen in stack
//! traces; those counts are printed, not asserted.

use std::alloc::{GlobalAlloc, Layout, System};
use std::sync::atomic::{AtomicUsize, Ordering};

struct Counting;
static ALLOCS: AtomicUsize = AtomicUsize::new(0);

thread_local! {
    static COUNT_HERE: std::cell::Cell<bool> = const { std::cell::Cell::new(false) };
}

fn count() {
    if COUNT_HERE.with(|c| c.get()) {
        ALLOCS.fetch_add(1, Ordering::Relaxed);
    }
}

unsafe impl GlobalAlloc for Counting {
    unsafe fn alloc(&self, l: Layout) -> *mut u8 {
        count();
        unsafe { System.alloc(l) }
    }
    unsafe fn dealloc(&self, p: *mut u8, l: Layout) {
        unsafe { System.dealloc(p, l) }
    }
    unsafe fn realloc(&self, p: *mut u8, l: Layout, n: usize) -> *mut u8 {
        count();
        unsafe { System.realloc(p, l, n) }
    }
}

#[global_allocator]
static GLOBAL: Counting = Counting;

fn counted(f: impl FnOnce()) -> usize {
    COUNT_HERE.with(|c| c.set(true));
    let before = ALLOCS.load(Ordering::Relaxed);
    f();
    let n = ALLOCS.load(Ordering::Relaxed) - before;
    COUNT_HERE.with(|c| c.set(false));
    n
}

#[test]
fn brachium_stages_do_not_allocate() {
    use brachium::control::{Constant, Controller, Observation};
    use brachium::model::Model;
    use brachium::protocol::{Dynamometer, DynamometerSettings, Mode};
    use brachium::sim::{SimOptions, Simulation};
    let m = Model::load(concat!(env!("CARGO_MANIFEST_DIR"), "/models/arm26")).unwrap();
    let values: Vec<f64> = m.mtcs.iter().map(|x| if x.groups.iter().any(|g| g == "flexors") { 0.8 } else { 0.05 }).collect();
    let mut ctl = Constant { values, as_activation: false };
    let mode = Mode::Isokinetic { from_deg: 20.0, to_deg: 120.0, velocity_dps: 120.0, ramp_s: 0.05, preactivate_s: 0.1, free_when_slower: true };
    let dyno = Dynamometer::new(mode, DynamometerSettings::default(), m.coordinates[1].range);
    let mut sim = Simulation::new(&m, SimOptions::default(), Some(dyno), 20f64.to_radians(), &mut ctl).unwrap();
    for _ in 0..500 {
        sim.step(&mut ctl);
    }
    let whole = counted(|| {
        for _ in 0..2000 {
            sim.step(&mut ctl);
        }
    });
    let rapier = counted(|| {
        for _ in 0..2000 {
            sim.plant.step();
        }
    });
    println!("allocations in 2000 steps: {whole} in all, {rapier} in 2000 rapier steps alone");
    let (q, qd) = (sim.plant.q().to_vec(), sim.plant.qdot().to_vec());
    let mut states: Vec<_> = sim.mtc.iter().map(|s| s.unit.clone()).collect();
    let mut dyno = Dynamometer::new(mode, DynamometerSettings::default(), m.coordinates[1].range);
    let mut out = vec![0.0; m.mtcs.len()];
    let (act, force, len) = (vec![0.0; m.mtcs.len()], vec![0.0; m.mtcs.len()], vec![0.0; m.mtcs.len()]);
    let ours = counted(|| {
        for i in 0..2000 {
            sim.geometry.update(&m, &q, &qd, &[]);
            let obs = Observation { t: i as f64 * 5e-4, q: &q, qdot: &qd, elbow: 1, activation: &act, force: &force, mtc_length: &len };
            ctl.excitations(&obs, &mut out);
            for (k, st) in states.iter_mut().enumerate() {
                let g = &sim.geometry.mtcs[k];
                let _ = sim.units[k].force_at(st, g.length, g.speed);
                sim.units[k].advance(st, out[k], g.length, g.speed, g.length + g.speed * 5e-4, g.speed, 5e-4);
            }
            dyno.step(i as f64 * 5e-4, 5e-4, q[1], qd[1], 0.07, 1.0);
        }
    });
    println!("allocations in 2000 steps of geometry, controller, muscle pipelines and machine: {ours}");
    assert_eq!(ours, 0);
}
