//! Wrapper overhead as interleaved ratios: on a shared, noisy machine
//! separate criterion runs of the direct step, the C API and the FMU drift apart
//! by tens of per cent, so this harness alternates short batches of the three
//! (direct, C API, FMU, direct, …) and reports the median and the quartiles of
//! the per-round ratios, which slow load changes cancel out of.
//!
//! `cargo run --release -p comanip-bench --bin ratios [rounds]` prints a JSON
//! object per fleet (read by `bench/python/report.py`).
use comanip_bench::*;
use comanip_core::{Controller, Output, RobotState};
use std::hint::black_box;
use std::time::Instant;

/// Calls per timed batch.
const BATCH: usize = 400;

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
    for (name, f, text) in &fleets() {
        let mut s = Steppers::new(name, f, text);
        let mut ns = [vec![], vec![], vec![], vec![], vec![], vec![]];
        for _ in 0..rounds {
            for (v, x) in ns.iter_mut().zip(s.round()) {
                v.push(x);
            }
        }
        s.assert_still_ok();
        let parts = s.parts(rounds / 4 + 1);
        print_json(name, f, &s.fmu, &ns, parts);
    }
}

/// The fleets measured: three reference fleets and generated robust fleets of
/// M = 8 and 16, each with its name and fleet-file text.
fn fleets() -> Vec<(String, comanip_fleet::Fleet, String)> {
    let mut fleets: Vec<(String, comanip_fleet::Fleet, String)> = Vec::new();
    for n in ["paper-2", "paper-4", "dual-arm"] {
        let (f, t) = reference_fleet(n);
        fleets.push((n.into(), f, t));
    }
    for m in [8, 16] {
        let (f, t) = generated_fleet(m, false, "robust");
        fleets.push((format!("gen-{m}"), f, t));
    }
    fleets
}

/// One fleet's controller stepped six ways (direct, C API, FMU commands, FMU all
/// outputs, direct f32, C API f32), each on the same warm states.
struct Steppers {
    states: Vec<RobotState<f64>>,
    st32: Vec<RobotState<f32>>,
    ctl: Controller<f64>,
    ctl32: Controller<f32>,
    out: Output<f64>,
    out32: Output<f32>,
    capi: CapiStep<f64>,
    capi32: CapiStep<f32>,
    fmu: FmuStep,
    /// Time of the direct and C API steps, s.
    t: f64,
    /// Time of the f32 steps, s.
    t32: f32,
}

impl Steppers {
    fn new(name: &str, f: &comanip_fleet::Fleet, text: &str) -> Self {
        let states = warm_states(&f.config, 100);
        let st32 = cast_states::<f32>(&states);
        Steppers {
            ctl: Controller::new(f.config).expect("controller"),
            ctl32: Controller::new(f.config.cast::<f32>()).expect("controller"),
            out: Output::zero(),
            out32: Output::zero(),
            capi: CapiStep::<f64>::new(&f.config, &states),
            capi32: CapiStep::<f32>::new(&f.config, &st32),
            fmu: FmuStep::new(&format!("ratios-{name}"), text, &states),
            states,
            st32,
            t: 0.0,
            t32: 0.0,
        }
    }

    /// One round: a batch of each of the six in turn; ns per call of each.
    fn round(&mut self) -> [f64; 6] {
        let t0 = Instant::now();
        for _ in 0..BATCH {
            self.t += 0.01;
            let (t, states) = (black_box(self.t), black_box(&self.states));
            black_box(self.ctl.step(t, states, None, &mut self.out)).ok();
        }
        let t1 = Instant::now();
        for _ in 0..BATCH {
            self.t += 0.01;
            black_box(self.capi.step(black_box(self.t)));
        }
        let t2 = Instant::now();
        for _ in 0..BATCH {
            black_box(self.fmu.period(0.01, false));
        }
        let t3 = Instant::now();
        for _ in 0..BATCH {
            black_box(self.fmu.period(0.01, true));
        }
        let t4 = Instant::now();
        for _ in 0..BATCH {
            self.t32 += 0.01;
            let (t, states) = (black_box(self.t32), black_box(&self.st32));
            black_box(self.ctl32.step(t, states, None, &mut self.out32)).ok();
        }
        let t5 = Instant::now();
        for _ in 0..BATCH {
            self.t32 += 0.01;
            black_box(self.capi32.step(black_box(self.t32)));
        }
        let t6 = Instant::now();
        [(t0, t1), (t1, t2), (t2, t3), (t3, t4), (t4, t5), (t5, t6)]
            .map(|(a, b)| (b - a).as_secs_f64() * 1e9 / BATCH as f64)
    }

    /// The wrappers still step without error after the rounds.
    fn assert_still_ok(&mut self) {
        assert_eq!(
            self.capi.step(self.t),
            comanip_capi::comanip_status::COMANIP_OK
        );
        assert_eq!(
            self.capi32.step(self.t32),
            comanip_capi::comanip_status::COMANIP_OK
        );
        assert_eq!(self.fmu.period(0.01, false), 0);
    }

    /// Where the wrappers' time goes, ns per call (medians over `rounds`):
    /// fmi2SetReal of the inputs, a cached fmi2GetReal of the commands (access
    /// only), fmi2DoStep; and the C API's by-value copy of the configuration
    /// plus the zeroed state and reference arrays it builds every step.
    fn parts(&mut self, rounds: usize) -> [f64; 4] {
        let mut parts = [vec![], vec![], vec![], vec![]];
        for _ in 0..rounds {
            let a = Instant::now();
            for _ in 0..BATCH {
                black_box(self.fmu.set_inputs());
            }
            self.fmu.get_commands();
            let b = Instant::now();
            for _ in 0..BATCH {
                black_box(self.fmu.get_commands());
            }
            let c = Instant::now();
            for _ in 0..BATCH {
                black_box(self.fmu.do_step(0.01));
            }
            let d = Instant::now();
            for _ in 0..BATCH {
                let cfg = black_box(*black_box(&self.ctl).config());
                let st = black_box([RobotState::<f64>::zero(); 16]);
                let rf = black_box(comanip_core::Reference::<f64>::zero());
                black_box((&cfg, &st, &rf));
            }
            let e = Instant::now();
            for (v, (x, y)) in parts.iter_mut().zip([(a, b), (b, c), (c, d), (d, e)]) {
                v.push((y - x).as_secs_f64() * 1e9 / BATCH as f64);
            }
        }
        parts.map(|v| quartiles(v)[1])
    }
}

/// Prints one fleet's JSON object: quartiles of the ns per call of the six ways
/// (`ns`, in [`Steppers::round`]'s order), of the per-round ratios to the direct
/// step, and the median [`Steppers::parts`].
fn print_json(
    name: &str,
    f: &comanip_fleet::Fleet,
    fmu: &FmuStep,
    ns: &[Vec<f64>; 6],
    parts: [f64; 4],
) {
    let [p_set, p_get, p_do, p_copy] = parts;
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
