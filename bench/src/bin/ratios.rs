//! Wrapper overhead as interleaved ratios: on a shared, noisy machine
//! separate criterion runs of the direct step, the C API and the FMU drift apart
//! by tens of per cent, so this harness alternates short batches of the three
//! (direct, C API, FMU, direct, …) and reports the median and the quartiles of
//! the per-round ratios, which slow load changes cancel out of.
//!
//! `cargo run --release -p comanip-bench --bin ratios [rounds]` prints a JSON
//! object per fleet (read by `bench/python/report.py`).
use comanip_bench::*;
use comanip_core::{Controller, Output};
use std::hint::black_box;
use std::time::Instant;

fn quartiles(mut v: Vec<f64>) -> [f64; 3] {
    v.sort_by(f64::total_cmp);
    let q = |p: f64| v[((v.len() - 1) as f64 * p).round() as usize];
    [q(0.25), q(0.5), q(0.75)]
}

fn main() {
    let rounds: usize = std::env::args()
        .nth(1)
        .and_then(|a| a.parse().ok())
        .unwrap_or(300);
    let mut fleets: Vec<(String, comanip_fleet::Fleet, String)> = Vec::new();
    for n in ["paper-2", "paper-4", "dual-arm"] {
        let (f, t) = reference_fleet(n);
        fleets.push((n.into(), f, t));
    }
    for m in [8, 16] {
        let (f, t) = generated_fleet(m, false, "robust");
        fleets.push((format!("gen-{m}"), f, t));
    }
    for (name, f, text) in &fleets {
        let states = warm_states(&f.config, 100);
        let ctl = Controller::new(f.config).expect("controller");
        let ctl32 = Controller::new(f.config.cast::<f32>()).expect("controller");
        let st32 = cast_states::<f32>(&states);
        let mut out = Output::zero();
        let mut out32 = Output::zero();
        let mut capi = CapiStep::<f64>::new(&f.config, &states);
        let mut capi32 = CapiStep::<f32>::new(&f.config, &st32);
        let mut fmu = FmuStep::new(&format!("ratios-{name}"), text, &states);
        let batch = 400;
        let (mut t, mut t32) = (0.0f64, 0.0f32);
        let mut ns = [vec![], vec![], vec![], vec![], vec![], vec![]];
        for _ in 0..rounds {
            let t0 = Instant::now();
            for _ in 0..batch {
                t += 0.01;
                black_box(ctl.step(black_box(t), black_box(&states), None, &mut out)).ok();
            }
            let t1 = Instant::now();
            for _ in 0..batch {
                t += 0.01;
                black_box(capi.step(black_box(t)));
            }
            let t2 = Instant::now();
            for _ in 0..batch {
                black_box(fmu.period(0.01, false));
            }
            let t3 = Instant::now();
            for _ in 0..batch {
                black_box(fmu.period(0.01, true));
            }
            let t4 = Instant::now();
            for _ in 0..batch {
                t32 += 0.01;
                black_box(ctl32.step(black_box(t32), black_box(&st32), None, &mut out32)).ok();
            }
            let t5 = Instant::now();
            for _ in 0..batch {
                t32 += 0.01;
                black_box(capi32.step(black_box(t32)));
            }
            let t6 = Instant::now();
            for (v, (a, b)) in
                ns.iter_mut()
                    .zip([(t0, t1), (t1, t2), (t2, t3), (t3, t4), (t4, t5), (t5, t6)])
            {
                v.push((b - a).as_secs_f64() * 1e9 / batch as f64);
            }
        }
        assert_eq!(capi.step(t), comanip_capi::comanip_status::COMANIP_OK);
        assert_eq!(capi32.step(t32), comanip_capi::comanip_status::COMANIP_OK);
        assert_eq!(fmu.period(0.01, false), 0);
        // Where the wrappers' time goes, per call (medians over rounds):
        // fmi2SetReal of the inputs, a cached fmi2GetReal of the commands (access
        // only), fmi2DoStep; and the C API's by-value copy of the configuration
        // plus the zeroed state and reference arrays it builds every step.
        let mut parts = [vec![], vec![], vec![], vec![]];
        for _ in 0..rounds / 4 + 1 {
            let a = Instant::now();
            for _ in 0..batch {
                black_box(fmu.set_inputs());
            }
            fmu.get_commands();
            let b = Instant::now();
            for _ in 0..batch {
                black_box(fmu.get_commands());
            }
            let c = Instant::now();
            for _ in 0..batch {
                black_box(fmu.do_step(0.01));
            }
            let d = Instant::now();
            for _ in 0..batch {
                let cfg = black_box(*black_box(&ctl).config());
                let st = black_box([comanip_core::RobotState::<f64>::zero(); 16]);
                let rf = black_box(comanip_core::Reference::<f64>::zero());
                black_box((&cfg, &st, &rf));
            }
            let e = Instant::now();
            for (v, (x, y)) in parts.iter_mut().zip([(a, b), (b, c), (c, d), (d, e)]) {
                v.push((y - x).as_secs_f64() * 1e9 / batch as f64);
            }
        }
        let [p_set, p_get, p_do, p_copy] = parts.map(|v| quartiles(v)[1]);
        let ratio =
            |i: usize, j: usize| quartiles(ns[i].iter().zip(&ns[j]).map(|(a, b)| a / b).collect());
        let med = |i: usize| quartiles(ns[i].clone());
        println!(
            "{{\"fleet\": \"{name}\", \"m\": {}, \"direct_ns\": {:?}, \"capi_ns\": {:?}, \"fmu_ns\": {:?}, \"fmu_all_ns\": {:?}, \"direct_f32_ns\": {:?}, \"capi_f32_ns\": {:?}, \"capi_ratio\": {:?}, \"fmu_ratio\": {:?}, \"fmu_all_ratio\": {:?}, \"capi_f32_ratio\": {:?}, \"n_inputs\": {}, \"n_cmd_outputs\": {}, \"fmu_set_ns\": {p_set:.1}, \"fmu_get_cached_ns\": {p_get:.1}, \"fmu_dostep_ns\": {p_do:.1}, \"capi_copies_ns\": {p_copy:.1}}}",
            f.config.n_ee(),
            med(0),
            med(1),
            med(2),
            med(3),
            med(4),
            med(5),
            ratio(1, 0),
            ratio(2, 0),
            ratio(3, 0),
            ratio(5, 4),
            fmu.in_vr.len(),
            fmu.cmd_vr.len()
        );
    }
}
