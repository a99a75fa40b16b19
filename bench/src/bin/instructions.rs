//! Deterministic wrapper overhead: runs one path (`direct` core step, `capi`
//! `comanip_step`, `fmu` period, or `none`: the set-up alone) for N periods, to be
//! counted with `valgrind --tool=callgrind` (instructions, not seconds: repeatable on
//! a loaded machine). `cargo xtask wrappers [--check]` runs
//!
//! ```sh
//! valgrind --tool=callgrind --callgrind-out-file=/dev/null \
//!   target/release/instructions paper-2 fmu 1000
//! ```
//! for every fleet and path, subtracts the `none` run from each, and writes the table
//! "Wrappers in instructions" in docs/BENCHMARKS.md.
use comanip_bench::{reference_fleet, warm_states, CapiStep, FmuStep};
use comanip_core::{Controller, Output};
use std::hint::black_box;

fn main() {
    let args: Vec<String> = std::env::args().skip(1).collect();
    let (Some(fleet), Some(path), Some(n)) = (args.first(), args.get(1), args.get(2)) else {
        eprintln!("usage: instructions FLEET direct|capi|fmu|none N");
        std::process::exit(2);
    };
    let n: usize = n.parse().unwrap_or(1000);
    let (f, text) = reference_fleet(fleet);
    let states = warm_states(&f.config, 100);
    let mut ctl = Controller::new(f.config).expect("controller");
    let mut out = Output::zero();
    let mut capi = CapiStep::<f64>::new(&f.config, &states);
    let mut fmu = FmuStep::new("instructions", &text, &states);
    if path == "fmu" {
        // For the report: how many values one FMI period moves.
        println!("inputs {} commands {}", fmu.in_vr.len(), fmu.cmd_vr.len());
    }
    let mut t = 0.0f64;
    for _ in 0..n {
        t += 0.01;
        match path.as_str() {
            "direct" => {
                black_box(ctl.step(black_box(t), black_box(&states), None, &mut out)).ok();
            }
            "capi" => {
                black_box(capi.step(black_box(t)));
            }
            "fmu" => {
                black_box(fmu.period(0.01, false));
            }
            _ => {}
        }
    }
}
