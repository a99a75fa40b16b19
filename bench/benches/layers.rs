//! Criterion benchmarks of every layer. `cargo bench -p comanip-bench`;
//! a filter selects groups, e.g. `cargo bench -p comanip-bench -- step/`.
//!
//! Group / id naming (read back by `cargo xtask bench` from `target/criterion`):
//! - `kin/fk_jac/{f64,f32}`: forward kinematics + Jacobian of one mobile manipulator;
//! - `formation/{forward,inverse,jf_inv_apply}/M`: the formation maps, f64;
//! - `step/{f64,f32}-{paper,robust}/M`: one controller step, generated fleets;
//! - `step-ref/<fleet>`: one step of each reference fleet (f64);
//! - `plant/rk4/M`: one plant RK4 step;
//! - `loop/native/M`: 100 closed-loop periods (1 simulated second at 10 ms);
//! - `wrap/{direct,capi,fmu,fmu-all}/<fleet>`: the same step through the wrappers;
//! - `prim/*`: scalar primitives (libm calls, a multiply-add chain) for the FLOP limit.
#![allow(clippy::unwrap_used, clippy::indexing_slicing)]

use comanip_bench::*;
use comanip_core::{
    formation::Formation, robot::arm_kinematics, Controller, Output, Plant, Platform, Real,
    RobotCommand, MAX_ZETA,
};
use criterion::{black_box, criterion_group, criterion_main, BenchmarkId, Criterion};
use std::time::Duration;

const MS: [usize; 4] = [2, 4, 8, 16];

fn kin<T: Real>(c: &mut Criterion, name: &str) {
    let (f, _) = reference_fleet("paper-3");
    let cfg = f.config.cast::<T>();
    let r = &cfg.robots()[2]; // omnidirectional: 3 platform inputs + 4 joints
    assert_eq!(r.platform, Platform::Omnidirectional);
    let arm = r.arms()[0];
    let pose = [T::of(0.3), T::of(-0.2), T::of(0.7)];
    let q = [T::of(0.1), T::of(0.6), T::of(-0.9), T::of(0.3)];
    let mut g = c.benchmark_group("kin");
    g.bench_function(BenchmarkId::new("fk_jac", name), |b| {
        b.iter(|| {
            let k = arm_kinematics(black_box(r.height), &arm, black_box(&pose), black_box(&q));
            let j = k.jacobian(r.platform, &arm, 0);
            black_box((k.h, j))
        })
    });
    g.finish();
}

fn formation(c: &mut Criterion) {
    let mut g = c.benchmark_group("formation");
    for m in MS {
        let (f, _) = generated_fleet(m, false, "robust");
        let states = warm_states(&f.config, 100);
        let mut ctl = Controller::new(f.config).unwrap();
        let mut out = Output::zero();
        ctl.step(1.0, &states, None, &mut out).unwrap();
        let fm = Formation {
            m,
            weighting: f.config.formation.weighting,
        };
        let h = out.ee;
        let zeta = out.zeta;
        let zd = out.zeta_d;
        let xi: [f64; MAX_ZETA] = core::array::from_fn(|i| 0.01 * i as f64);
        g.bench_with_input(BenchmarkId::new("forward", m), &m, |b, _| {
            let mut z = [0.0; MAX_ZETA];
            b.iter(|| {
                fm.forward(black_box(&h), &mut z).unwrap();
                black_box(z[0])
            })
        });
        g.bench_with_input(BenchmarkId::new("inverse", m), &m, |b, _| {
            let mut x = [[0.0; 3]; 16];
            b.iter(|| {
                fm.inverse(black_box(&zd), &mut x);
                black_box(x[0][0])
            })
        });
        g.bench_with_input(BenchmarkId::new("jf_inv_apply", m), &m, |b, _| {
            let mut x = [[0.0; 3]; 16];
            b.iter(|| {
                fm.inverse_jacobian_apply(black_box(&zeta), black_box(&xi), &mut x);
                black_box(x[0][0])
            })
        });
    }
    g.finish();
}

fn step_gen<T: Real>(c: &mut Criterion, ty: &str, mode: &str) {
    let mut g = c.benchmark_group("step");
    for m in MS {
        let (f, _) = generated_fleet(m, false, mode);
        let states = cast_states::<T>(&warm_states(&f.config, 100));
        let mut ctl = Controller::new(f.config.cast::<T>()).unwrap();
        let mut out = Output::zero();
        let t = T::of(1.0);
        ctl.step(t, &states, None, &mut out).unwrap();
        g.bench_with_input(BenchmarkId::new(format!("{ty}-{mode}"), m), &m, |b, _| {
            b.iter(|| {
                let s = ctl.step(black_box(t), black_box(&states), None, &mut out);
                black_box(s)
            })
        });
    }
    g.finish();
}

fn step_dual(c: &mut Criterion) {
    let mut g = c.benchmark_group("step");
    for m in [2, 4, 8, 16] {
        let (f, _) = generated_fleet(m, true, "robust");
        let states = warm_states(&f.config, 100);
        let mut ctl = Controller::new(f.config).unwrap();
        let mut out = Output::zero();
        g.bench_with_input(BenchmarkId::new("f64-robust-dual", m), &m, |b, _| {
            b.iter(|| black_box(ctl.step(black_box(1.0), black_box(&states), None, &mut out)))
        });
    }
    g.finish();
}

fn step_ref(c: &mut Criterion) {
    let mut g = c.benchmark_group("step-ref");
    for name in comanip_fleet::REFERENCE_FLEETS {
        let (f, _) = reference_fleet(name);
        let states = warm_states(&f.config, 100);
        let mut ctl = Controller::new(f.config).unwrap();
        let mut out = Output::zero();
        g.bench_function(name, |b| {
            b.iter(|| black_box(ctl.step(black_box(1.0), black_box(&states), None, &mut out)))
        });
    }
    g.finish();
}

fn plant(c: &mut Criterion) {
    let mut g = c.benchmark_group("plant");
    for m in MS {
        let (f, _) = generated_fleet(m, false, "robust");
        let states = warm_states(&f.config, 100);
        let mut ctl = Controller::new(f.config).unwrap();
        let mut out = Output::zero();
        ctl.step(1.0, &states, None, &mut out).unwrap();
        let cmds: Vec<RobotCommand<f64>> = out.commands[..f.config.n_robots].to_vec();
        let mut p = Plant::new(f.config, 1).unwrap();
        for (i, s) in states.iter().enumerate() {
            p.set_state(i, *s).unwrap();
        }
        g.bench_with_input(BenchmarkId::new("rk4", m), &m, |b, _| {
            b.iter_batched_ref(
                || p,
                |p| black_box(p.step(black_box(&cmds), 0.01)),
                criterion::BatchSize::SmallInput,
            )
        });
    }
    g.finish();
}

fn closed_loop(c: &mut Criterion) {
    let mut g = c.benchmark_group("loop");
    g.sample_size(30);
    for m in MS {
        let (f, _) = generated_fleet(m, false, "robust");
        let mut ctl = Controller::new(f.config).unwrap();
        let p0 = Plant::new(f.config, 1).unwrap();
        g.bench_with_input(BenchmarkId::new("native", m), &m, |b, _| {
            b.iter_batched_ref(
                || p0,
                |p| black_box(native_loop(&mut ctl, p, 100, 0.01)),
                criterion::BatchSize::SmallInput,
            )
        });
    }
    // The reference fleet the fmpy loop runs, bare, and the fleet crate's
    // recording loop (what `cargo xtask demo` runs): 1 s each.
    let (f, _) = reference_fleet("paper-4");
    let mut ctl = Controller::new(f.config).unwrap();
    let p0 = Plant::new(f.config, 1).unwrap();
    g.bench_function(BenchmarkId::new("native-ref", "paper-4"), |b| {
        b.iter_batched_ref(
            || p0,
            |p| black_box(native_loop(&mut ctl, p, 100, 0.01)),
            criterion::BatchSize::SmallInput,
        )
    });
    g.bench_function(BenchmarkId::new("fleet-simulate", "paper-4"), |b| {
        b.iter(|| black_box(comanip_fleet::simulate(&f, 0.01, 0.99).unwrap().len()))
    });
    g.finish();
}

fn wrappers(c: &mut Criterion) {
    let mut g = c.benchmark_group("wrap");
    let mut fleets: Vec<(String, comanip_fleet::Fleet, String)> = ["paper-2", "paper-4"]
        .iter()
        .map(|n| {
            let (f, t) = reference_fleet(n);
            (n.to_string(), f, t)
        })
        .collect();
    let (f, t) = generated_fleet(16, false, "robust");
    fleets.push(("gen-16".into(), f, t));
    for (name, f, text) in &fleets {
        let states = warm_states(&f.config, 100);
        let mut ctl = Controller::new(f.config).unwrap();
        let mut out = Output::zero();
        g.bench_function(BenchmarkId::new("direct", name), |b| {
            let mut t = 0.0;
            b.iter(|| {
                t += 0.01;
                black_box(ctl.step(black_box(t), black_box(&states), None, &mut out))
            })
        });
        // Time must not go backwards in the C API (it latches HALTED): one clock
        // for every call criterion makes of the routine.
        let mut capi = CapiStep::<f64>::new(&f.config, &states);
        let mut t = 0.0;
        g.bench_function(BenchmarkId::new("capi", name), |b| {
            b.iter(|| {
                t += 0.01;
                black_box(capi.step(black_box(t)))
            })
        });
        assert_eq!(capi.step(t), comanip_capi::comanip_status::COMANIP_OK);
        let mut capi_f = CapiStep::<f32>::new(&f.config, &cast_states::<f32>(&states));
        let mut t = 0.0f32;
        g.bench_function(BenchmarkId::new("capi-f32", name), |b| {
            b.iter(|| {
                t += 0.01;
                black_box(capi_f.step(black_box(t)))
            })
        });
        assert_eq!(capi_f.step(t), comanip_capi::comanip_status::COMANIP_OK);
        let mut ctl32 = Controller::new(f.config.cast::<f32>()).unwrap();
        let st32 = cast_states::<f32>(&states);
        let mut out32 = Output::zero();
        g.bench_function(BenchmarkId::new("direct-f32", name), |b| {
            let mut t = 0.0f32;
            b.iter(|| {
                t += 0.01;
                black_box(ctl32.step(black_box(t), black_box(&st32), None, &mut out32))
            })
        });
        let mut fmu = FmuStep::new(name, text, &states);
        g.bench_function(BenchmarkId::new("fmu", name), |b| {
            b.iter(|| black_box(fmu.period(0.01, false)))
        });
        g.bench_function(BenchmarkId::new("fmu-all", name), |b| {
            b.iter(|| black_box(fmu.period(0.01, true)))
        });
        assert_eq!(fmu.period(0.01, true), 0);
    }
    g.finish();
}

/// Four independent multiply-add chains (8 flops per round, 1000 rounds); the
/// dependency chains keep it scalar-latency/throughput bound like the step's code.
#[inline(never)]
fn madd_chains(x: f64, y: f64) -> f64 {
    let (mut a, mut b, mut c, mut d) = (1.0, 1.1, 1.2, 1.3);
    for _ in 0..1000 {
        a = a * x + y;
        b = b * x + y;
        c = c * x + y;
        d = d * x + y;
    }
    a + b + c + d
}

/// `Σ f(x)` over `xs`, each argument through `black_box`; inlined into each
/// benchmark with its `f` (a direct call, as in the step).
#[inline(always)]
fn sum_over(xs: &[f64], f: impl Fn(f64) -> f64) -> f64 {
    xs.iter().map(|&x| f(black_box(x))).sum()
}

fn prim(c: &mut Criterion) {
    let mut g = c.benchmark_group("prim");
    g.bench_function("madd8x1000", |b| {
        b.iter(|| madd_chains(black_box(0.999), black_box(0.001)))
    });
    let xs: Vec<f64> = (0..64).map(|i| 0.1 + 0.05 * i as f64).collect();
    // Each function of the step's f64 path (`Real for f64`: the core's own
    // `f64math`) beside the `libm` routine it replaces, over the same 64 arguments:
    // per call = median / 64.
    g.bench_function("sin_cos", |b| {
        b.iter(|| {
            sum_over(&xs, |x| {
                let (s, c) = Real::sin_cos(x);
                s + c
            })
        })
    });
    g.bench_function("libm-sincos", |b| {
        b.iter(|| {
            sum_over(&xs, |x| {
                let (s, c) = libm::sincos(x);
                s + c
            })
        })
    });
    g.bench_function("atan2", |b| {
        b.iter(|| sum_over(&xs, |x| Real::atan2(x, 0.7)))
    });
    g.bench_function("libm-atan2", |b| {
        b.iter(|| sum_over(&xs, |x| libm::atan2(x, 0.7)))
    });
    g.bench_function("tanh", |b| {
        b.iter(|| sum_over(&xs, |x| Real::tanh(x - 1.0)))
    });
    g.bench_function("libm-tanh", |b| {
        b.iter(|| sum_over(&xs, |x| libm::tanh(x - 1.0)))
    });
    g.bench_function("hypot", |b| {
        b.iter(|| sum_over(&xs, |x| Real::hypot(x, 0.7)))
    });
    g.bench_function("libm-hypot", |b| {
        b.iter(|| sum_over(&xs, |x| libm::hypot(x, 0.7)))
    });
    g.finish();
}

fn all(c: &mut Criterion) {
    kin::<f64>(c, "f64");
    kin::<f32>(c, "f32");
    formation(c);
    step_gen::<f64>(c, "f64", "paper");
    step_gen::<f64>(c, "f64", "robust");
    step_gen::<f32>(c, "f32", "paper");
    step_gen::<f32>(c, "f32", "robust");
    step_dual(c);
    step_ref(c);
    plant(c);
    closed_loop(c);
    wrappers(c);
    prim(c);
}

fn config() -> Criterion {
    Criterion::default()
        .sample_size(60)
        .warm_up_time(Duration::from_millis(700))
        .measurement_time(Duration::from_secs(3))
        .noise_threshold(0.05)
}

criterion_group! {
    name = benches;
    config = config();
    targets = all
}
criterion_main!(benches);
