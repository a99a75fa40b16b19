//! No allocation in the step: a counting global allocator around
//! `Controller::step` (f64 and f32, paper and robust modes, M = 2..16, every
//! reference fleet), `Plant::step` and the C API's `comanip_step`.
#![allow(clippy::unwrap_used, clippy::indexing_slicing)]
use comanip_bench::*;
use comanip_core::{Controller, Output, Plant, Real};
use std::alloc::{GlobalAlloc, Layout, System};
use std::cell::Cell;

struct Counting;
thread_local! {
    static ON: Cell<bool> = const { Cell::new(false) };
    static COUNT: Cell<usize> = const { Cell::new(0) };
}
unsafe impl GlobalAlloc for Counting {
    unsafe fn alloc(&self, l: Layout) -> *mut u8 {
        if ON.with(|c| c.get()) {
            COUNT.with(|c| c.set(c.get() + 1));
        }
        unsafe { System.alloc(l) }
    }
    unsafe fn dealloc(&self, p: *mut u8, l: Layout) {
        unsafe { System.dealloc(p, l) }
    }
    unsafe fn realloc(&self, p: *mut u8, l: Layout, n: usize) -> *mut u8 {
        if ON.with(|c| c.get()) {
            COUNT.with(|c| c.set(c.get() + 1));
        }
        unsafe { System.realloc(p, l, n) }
    }
}
#[global_allocator]
static A: Counting = Counting;

/// Allocations made by `f` on this thread.
fn allocations(f: impl FnOnce()) -> usize {
    COUNT.with(|c| c.set(0));
    ON.with(|c| c.set(true));
    f();
    ON.with(|c| c.set(false));
    COUNT.with(|c| c.get())
}

fn check<T: Real + CapiReal>(name: &str, f: &comanip_fleet::Fleet) {
    let cfg = f.config.cast::<T>();
    let mut ctl = Controller::new(cfg).unwrap();
    let mut plant = Plant::new(cfg, 1).unwrap();
    let mut out = Output::zero();
    let mut capi = CapiStep::<T>::new(&f.config, plant.states());
    let n = f.config.n_robots;
    let dt = T::of(0.01);
    // Steps through the transient and beyond (damping, clamps, limits engage there).
    for k in 0..300 {
        let t = T::of(k as f64 * 0.01);
        let states = plant.states();
        let a = allocations(|| {
            ctl.step(t, states, None, &mut out).unwrap();
        });
        assert_eq!(a, 0, "{name}: Controller::step allocated at step {k}");
        let cmds = out.commands;
        let a = allocations(|| plant.step(&cmds[..n], dt).unwrap());
        assert_eq!(a, 0, "{name}: Plant::step allocated at step {k}");
        let a = allocations(|| {
            assert_eq!(capi.step(t), comanip_capi::comanip_status::COMANIP_OK);
        });
        assert_eq!(a, 0, "{name}: comanip_step allocated at step {k}");
    }
}

#[test]
fn the_counter_counts() {
    assert_eq!(allocations(|| drop(std::hint::black_box(vec![1u8; 10]))), 1);
}

#[test]
fn no_allocation_in_any_step() {
    let mut fleets = Vec::new();
    for n in comanip_fleet::REFERENCE_FLEETS {
        fleets.push((n.to_string(), reference_fleet(n).0));
    }
    for m in [2, 4, 8, 16] {
        for mode in ["paper", "robust"] {
            fleets.push((format!("gen-{m}-{mode}"), generated_fleet(m, false, mode).0));
        }
    }
    fleets.push(("gen-16-dual".into(), generated_fleet(16, true, "robust").0));
    for (name, f) in &fleets {
        check::<f64>(name, f);
        check::<f32>(name, f);
    }
}
