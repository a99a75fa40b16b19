//! The fleet C API on the Cortex-M4F (DESIGN §11.6), part of `cargo xtask footprint`:
//! `examples/c/mcu/fleet_footprint.c` linked with the thumbv7em-none-eabihf staticlib
//! replays a battery of steps through `comanip_step_f` under QEMU and must give the
//! Rust core's statuses, commands and flags bit for bit; it reports the instructions
//! per step of each segment of the battery (min, mean, max) and the stack of every
//! entry point, each against its `COMANIP_STACK_*` bound in the header.
//!
//! The battery, per fleet of [`FLEETS`] (segments):
//! 0. the closed loop: the host's f32 closed loop ([`comanip_fleet::simulate_config`])
//!    over the Rust firmware's steps — the same measurements its controller step sees,
//!    so the two means compare the C API with the Rust step;
//! 1. perturbed measurements: from the loop's last state, arms nearly stretched
//!    (damping, near-singular), joints over their ranges, poses off (clamps);
//! 2. bad input: a non-finite pose or joint, a timestamp ahead of the step, a stale
//!    one, one older than the robot's previous one, a step time going backwards —
//!    each followed by a re-arm;
//! 3. the first step after each re-arm.
//!
//! Fixture (little-endian): `"CMFF"`, `u32` robots, `u32` steps, `u32` 32; per step
//! `u32` segment, `u32` expected status, `f64` t, per robot `f64 × 12` measurement
//! (timestamp, pose, `q[2][4]`), per robot `u32` flags + `u32` 0, per robot `f64 × 12`
//! command (u, u_lat, omega, delta, `dq[2][4]`); `f32` values widened exactly.

use comanip_core::wire::encode_reference;
use comanip_core::{Controller, Coordinator, FleetConfig, Output, RobotState, Status, MAX_EE};
use std::collections::BTreeMap;
use std::fmt::Write as _;
use std::fs;
use std::path::Path;

/// A status of `comanip.h`, by name (`COMANIP_` omitted).
type S = &'static str;

/// The fleets of the battery: the reference fleet of the budgets, and the one with
/// joint ranges, acceleration and steering-rate limits.
const FLEETS: [&str; 2] = ["paper-4", "limits"];
/// Closed-loop steps after the initial one: the Rust firmware's run (`firmware.rs`).
const CLOSED_STEPS: usize = 6000;
/// Steps of the perturbed segment.
const PERTURBED: usize = 600;
/// Rounds of the bad-input segment (each: every kind of bad input, each followed by
/// a good step).
const ERROR_ROUNDS: usize = 10;
const SEGMENTS: [&str; 4] = [
    "closed loop",
    "perturbed (stretched arms, joints over range, poses off)",
    "bad input (error status)",
    "first step after re-arm",
];
const BEGIN: &str = "<!-- capi-footprint:begin -->";
const END: &str = "<!-- capi-footprint:end -->";

/// One step of the battery.
struct Record {
    segment: u32,
    status: S,
    t: f64,
    meas: Vec<(f64, RobotState<f32>)>,
    flags: Vec<u32>,
    cmd: Vec<[f64; 12]>,
}

/// A small deterministic generator (xorshift64*), uniform in `[-1, 1)`.
struct Rng(u64);
impl Rng {
    fn next(&mut self) -> f32 {
        self.0 ^= self.0 >> 12;
        self.0 ^= self.0 << 25;
        self.0 ^= self.0 >> 27;
        let x = self.0.wrapping_mul(0x2545_F491_4F6C_DD1D) >> 40;
        (x as f32 / (1u64 << 23) as f32) - 1.0
    }
}

/// The host's Rust core with the C API's rules around it: the period is the time
/// since the last successful step (the fleet's step after a re-arm), a re-arm
/// resets the controller.
struct Mirror {
    ctl: Controller<f32>,
    out: Output<f32>,
    last_t: Option<f64>,
    step: f32,
}

impl Mirror {
    fn good(
        &mut self,
        seg: u32,
        t: f64,
        meas: Vec<(f64, RobotState<f32>)>,
    ) -> Result<Record, String> {
        let dt = match self.last_t {
            Some(l) if t > l => (t - l) as f32,
            _ => self.step,
        };
        let states: Vec<RobotState<f32>> = meas.iter().map(|m| m.1).collect();
        self.ctl
            .step_with_period(t as f32, dt, &states, None, &mut self.out)
            .map_err(|e| format!("battery step at t = {t}: {e}"))?;
        self.last_t = Some(t);
        let n = states.len();
        let cmd = self.out.commands[..n]
            .iter()
            .map(|c| {
                let mut v = [0.0; 12];
                v[..4].copy_from_slice(&[c.u, c.u_lat, c.omega, c.delta].map(f64::from));
                for (d, s) in v[4..].iter_mut().zip(c.dq.iter().flatten()) {
                    *d = f64::from(*s);
                }
                v
            })
            .collect();
        let flags = self.out.robot_status[..n]
            .iter()
            .map(|s| u32::from(s.0))
            .collect();
        Ok(Record {
            segment: seg,
            status: "OK",
            t,
            meas,
            flags,
            cmd,
        })
    }

    /// A step the C API refuses with `status`, then the re-arm.
    fn bad(&mut self, t: f64, meas: Vec<(f64, RobotState<f32>)>, status: S) -> Record {
        self.ctl.reset();
        self.last_t = None;
        let n = meas.len();
        Record {
            segment: 2,
            status,
            t,
            meas,
            flags: vec![0; n],
            cmd: vec![[0.0; 12]; n],
        }
    }
}

/// The battery of one fleet (segments in the module doc).
fn battery(cfg64: &FleetConfig<f64>) -> Result<Vec<Record>, String> {
    let step = cfg64.simulation.step;
    let run = comanip_fleet::simulate_config::<f32>(cfg64, step, CLOSED_STEPS as f64 * step)
        .map_err(|e| format!("closed loop: {e}"))?;
    let cfg: FleetConfig<f32> = cfg64.cast();
    let mut m = Mirror {
        ctl: Controller::new(cfg).map_err(|e| e.to_string())?,
        out: Output::zero(),
        last_t: None,
        step: cfg.simulation.step,
    };
    let stamp = |t: f64, s: &[RobotState<f32>]| s.iter().map(|x| (t, *x)).collect::<Vec<_>>();
    let mut recs = Vec::new();
    for (t, states, _) in &run {
        recs.push(m.good(0, *t, stamp(*t, states))?);
    }
    let last = run.last().ok_or("closed loop: no samples")?;
    let (mut t, base) = (last.0, last.1.clone());
    let mut rng = Rng(0x9E37_79B9_7F4A_7C15);
    for k in 0..PERTURBED {
        t += step;
        let mut s = base.clone();
        for (r, rc) in s.iter_mut().zip(cfg.robots()) {
            r.pose[0] += 0.05 * rng.next();
            r.pose[1] += 0.05 * rng.next();
            r.pose[2] += 0.3 * rng.next();
            for q in r.q.iter_mut().take(rc.n_arms) {
                match k % 3 {
                    // nearly stretched: the pitch joints close to zero
                    0 => q[1..].iter_mut().for_each(|x| *x = 0.02 * rng.next()),
                    // far from the nominal posture, past most ranges
                    1 => q.iter_mut().for_each(|x| *x += 1.5 * rng.next()),
                    _ => q.iter_mut().for_each(|x| *x += 0.1 * rng.next()),
                }
            }
        }
        recs.push(m.good(1, t, stamp(t, &s))?);
    }
    let max_age = cfg64.control.max_measurement_age;
    for _ in 0..ERROR_ROUNDS {
        // (status, spoil(measurements, t, previous good step's t, max age))
        type Spoil = fn(&mut [(f64, RobotState<f32>)], f64, f64, f64);
        let kinds: [(S, Spoil); 5] = [
            ("NON_FINITE", |v, _, _, _| v[0].1.pose[0] = f32::NAN),
            ("NON_FINITE", |v, _, _, _| {
                if let Some(last) = v.last_mut() {
                    last.1.q[0][2] = f32::INFINITY;
                }
            }),
            ("TIMESTAMP_AHEAD", |v, t, _, _| v[0].0 = t + 1e-3),
            ("STALE_MEASUREMENT", |v, t, _, age| v[1].0 = t - 2.0 * age),
            // within the age, but before the robot's previous measurement
            ("OLDER_MEASUREMENT", |v, _, prev, _| v[0].0 = prev - 1e-3),
        ];
        for (status, spoil) in kinds {
            let prev = t;
            t += step;
            let mut v = stamp(t, &base);
            spoil(&mut v, t, prev, max_age);
            recs.push(m.bad(t, v, status));
            t += step;
            recs.push(m.good(3, t, stamp(t, &base))?);
            // and a good step, so that the next check has a previous step
            t += step;
            recs.push(m.good(3, t, stamp(t, &base))?);
        }
        recs.push(m.bad(t - step, stamp(t - step, &base), "TIME_BACKWARDS"));
        t += step;
        recs.push(m.good(3, t, stamp(t, &base))?);
    }
    Ok(recs)
}

fn fixture(recs: &[Record], n: usize, header: &BTreeMap<String, u64>) -> Result<Vec<u8>, String> {
    let mut b = b"CMFF".to_vec();
    for v in [n as u32, recs.len() as u32, 32] {
        b.extend_from_slice(&v.to_le_bytes());
    }
    let put = |b: &mut Vec<u8>, x: f64| b.extend_from_slice(&x.to_le_bytes());
    for r in recs {
        b.extend_from_slice(&r.segment.to_le_bytes());
        b.extend_from_slice(&status_code(header, r.status)?.to_le_bytes());
        put(&mut b, r.t);
        for (ts, s) in &r.meas {
            put(&mut b, *ts);
            for x in s.pose.iter().chain(s.q.iter().flatten()) {
                put(&mut b, f64::from(*x));
            }
        }
        for f in &r.flags {
            b.extend_from_slice(&f.to_le_bytes());
            b.extend_from_slice(&0u32.to_le_bytes());
        }
        for c in &r.cmd {
            c.iter().for_each(|x| put(&mut b, *x));
        }
    }
    Ok(b)
}

/// The integer constants of `c-api/include/comanip.h`: `#define COMANIP_X n` and the
/// enumerators `COMANIP_X = n,`, by name without `COMANIP_`.
fn header_values(root: &Path) -> Result<BTreeMap<String, u64>, String> {
    let h = fs::read_to_string(root.join("c-api/include/comanip.h")).map_err(|e| e.to_string())?;
    Ok(h.lines()
        .filter_map(|l| {
            let l = l.trim().trim_end_matches(',');
            let rest = l
                .strip_prefix("#define COMANIP_")
                .or_else(|| l.strip_prefix("COMANIP_"))?;
            let (name, value) = rest.split_once([' ', '='])?;
            Some((
                name.to_string(),
                value.trim_start_matches([' ', '=']).trim().parse().ok()?,
            ))
        })
        .collect())
}

fn status_code(header: &BTreeMap<String, u64>, name: &str) -> Result<u32, String> {
    header
        .get(name)
        .map(|v| *v as u32)
        .ok_or(format!("comanip.h has no COMANIP_{name}"))
}

/// `fleet_setup_f` / `fleet_setup_d` with the fleet file's values, and robot 0's
/// reference message from the coordinator at the first record.
fn setup_header(fleet: &comanip_fleet::Fleet, first: &Record) -> Result<String, String> {
    let body = crate::capi_gen::fleet_assignments(fleet);
    let cfg: FleetConfig<f32> = fleet.config.cast();
    let co = Coordinator::new(cfg).map_err(|e| e.to_string())?;
    let mut kin = [None; MAX_EE];
    let states: Vec<RobotState<f32>> = first.meas.iter().map(|m| m.1).collect();
    comanip_core::robot::fleet_kinematics(&cfg, &states, &mut kin);
    let mut h = [[0.0f32; 3]; MAX_EE];
    for (p, k) in h.iter_mut().zip(kin).filter_map(|(p, k)| k.map(|k| (p, k))) {
        *p = k.h;
    }
    let (mut out, mut xdot) = (Output::zero(), [[0.0f32; 3]; MAX_EE]);
    let t = first.t as f32;
    co.step(t, &h, None, &mut out, &mut xdot)
        .map_err(|e| e.to_string())?;
    let r = co
        .reference(0, t, 1, &out, &xdot)
        .ok_or("no reference for robot 0")?;
    let bytes: Vec<String> = encode_reference(&r)
        .iter()
        .map(|b| format!("{b}"))
        .collect();
    Ok(format!(
        "/* Generated by cargo xtask footprint from the fleet {}. */\n#include \"comanip.h\"\n#include <math.h>\n\
         static void fleet_setup_f(comanip_fleet_f_t *f)\n{{\n    comanip_fleet_defaults_f(f);\n{body}}}\n\
         static void fleet_setup_d(comanip_fleet_t *f)\n{{\n    comanip_fleet_defaults(f);\n{body}}}\n\
         static const uint8_t robot_message[COMANIP_REFERENCE_LEN] = {{{}}};\n",
        fleet.name,
        bytes.join(", ")
    ))
}

/// What one fleet's run measured.
struct Measured {
    fleet: String,
    /// Per segment: steps, min, mean, max instructions; steps with DAMPED,
    /// STEER_CLAMPED, LIMITED (any robot).
    segments: Vec<(u64, f64, f64, f64, [usize; 3])>,
    /// Per entry point (without `comanip_`): depth, and the header bound the
    /// harness held it to.
    stacks: BTreeMap<String, (u64, u64)>,
    storage: (u64, u64),
}

fn flag_counts(recs: &[Record], seg: u32) -> [usize; 3] {
    [Status::DAMPED, Status::STEER_CLAMPED, Status::LIMITED].map(|bit| {
        recs.iter()
            .filter(|r| r.segment == seg && r.flags.iter().any(|f| f & u32::from(bit) != 0))
            .count()
    })
}

fn measure(
    root: &Path,
    lib: &Path,
    name: &str,
    header: &BTreeMap<String, u64>,
) -> Result<Measured, String> {
    let path = comanip_fleet::reference_fleet_path(root, name);
    let fleet = comanip_fleet::load(&path).map_err(|e| e.to_string())?;
    let recs = battery(&fleet.config)?;
    let dir = root.join("target/capi-footprint").join(name);
    fs::create_dir_all(&dir).map_err(|e| e.to_string())?;
    fs::write(
        dir.join("fleet.bin"),
        fixture(&recs, fleet.config.n_robots, header)?,
    )
    .map_err(|e| e.to_string())?;
    fs::write(dir.join("fleet_setup.h"), setup_header(&fleet, &recs[0])?)
        .map_err(|e| e.to_string())?;
    let elf = crate::capi_robot::mcu_build(root, &dir, "fleet_footprint.c", lib)?;
    let kv = crate::capi_robot::qemu_run(&dir, &elf)?;
    let num = |k: &str| -> Result<u64, String> {
        kv.get(k)
            .ok_or(format!("{name}: no {k}"))?
            .parse()
            .map_err(|e| format!("{k}: {e}"))
    };
    let tick = crate::capi_robot::INSTR_PER_TICK;
    let base = num("ticks_base")? as f64;
    let mut segments = Vec::new();
    for s in 0..SEGMENTS.len() {
        let n = num(&format!("seg{s}_steps"))?;
        let ins = |k: &str| -> Result<f64, String> {
            Ok((num(&format!("seg{s}_{k}"))? as f64 - base).max(0.0) * tick)
        };
        let mean = (num(&format!("seg{s}_sum"))? as f64 / n.max(1) as f64 - base) * tick;
        segments.push((
            n,
            ins("min")?,
            mean,
            ins("max")?,
            flag_counts(&recs, s as u32),
        ));
    }
    let stacks = kv
        .iter()
        .filter_map(|(k, v)| {
            let name = k.strip_prefix("stack_").filter(|n| *n != "over_bound")?;
            Some((
                name.to_string(),
                (v.parse().ok()?, num(&format!("bound_{name}")).ok()?),
            ))
        })
        .collect();
    Ok(Measured {
        fleet: name.to_string(),
        segments,
        stacks,
        storage: (num("storage_f")?, num("storage_d")?),
    })
}

fn table(ms: &[Measured], bench: &str) -> String {
    let mut t = String::new();
    let _ = writeln!(
        t,
        "Measured by `cargo xtask footprint`: `examples/c/mcu/fleet_footprint.c` linked with \
         the thumbv7em-none-eabihf release staticlib (the firmware's profile), QEMU mps2-an386, \
         `-icount shift=0`, SysTick = 40 instructions/tick, baseline removed; around \
         `comanip_step_f` only. Every status, command and flag equals the host's Rust \
         `Controller<f32>` bit for bit (the battery is in `xtask/src/capi_fleet.rs`). \
         A single step is timed to one tick, so min and max are ± 40 instructions (they move by a tick when the harness's code around the call changes); means are over the segment. Flag columns: steps where any robot reports the flag.\n"
    );
    let _ = writeln!(
        t,
        "| fleet | segment | steps | DAMPED | STEER_CLAMPED | LIMITED | min | mean | max |"
    );
    let _ = writeln!(t, "|---|---|---|---|---|---|---|---|---|");
    for m in ms {
        for (seg, (n, lo, mean, hi, f)) in SEGMENTS.iter().zip(&m.segments) {
            let _ = writeln!(
                t,
                "| {} | {seg} | {n} | {} | {} | {} | {lo:.0} | {mean:.0} | {hi:.0} |",
                m.fleet, f[0], f[1], f[2]
            );
        }
    }
    let _ = writeln!(t);
    for m in ms {
        if let (Some((r, _, _)), Some(c)) = (
            crate::capi_robot::fleet_figures(bench, &m.fleet),
            m.segments.first(),
        ) {
            let _ = writeln!(
                t,
                "- {}: the C API's closed-loop step {:.0} instructions against the Rust \
                 firmware's {r:.0} on the same measurements: {:+.1} % (the library carries \
                 all four solves, the firmware the fewest that serve its fleet).",
                m.fleet,
                c.2,
                100.0 * (c.2 / r - 1.0)
            );
        }
    }
    let _ = writeln!(
        t,
        "\nStack of every entry point, bytes (painted; a step's worst over the whole battery), \
         against its bound in `comanip.h`; storage: float {} B, double {} B.\n",
        ms[0].storage.0, ms[0].storage.1
    );
    let names: Vec<&String> = ms[0].stacks.keys().collect();
    let _ = writeln!(
        t,
        "| entry point | {} | bound |",
        ms.iter()
            .map(|m| m.fleet.as_str())
            .collect::<Vec<_>>()
            .join(" | ")
    );
    let _ = writeln!(t, "|---|{}---|", "---|".repeat(ms.len()));
    for n in names {
        let vals: Vec<String> = ms
            .iter()
            .map(|m| m.stacks.get(n).map_or("-".into(), |v| v.0.to_string()))
            .collect();
        let bound = ms[0].stacks.get(n).map_or(0, |v| v.1);
        let _ = writeln!(t, "| `comanip_{n}` | {} | {bound} |", vals.join(" | "));
    }
    t
}

/// `cargo xtask footprint` (fleet C API part): builds the staticlib, runs the
/// battery of every fleet of [`FLEETS`] and writes (`check`: compares) the table.
pub fn footprint(root: &Path, check: bool) -> Result<(), String> {
    let lib = crate::capi_robot::build_staticlib(root)?;
    let header = header_values(root)?;
    let ms = FLEETS
        .iter()
        .map(|f| measure(root, &lib, f, &header))
        .collect::<Result<Vec<_>, _>>()?;
    let bench_path = root.join("docs/BENCHMARKS.md");
    let bench = fs::read_to_string(&bench_path).map_err(|e| e.to_string())?;
    let t = table(&ms, &bench);
    if check {
        return crate::firmware::check_section(&bench_path, BEGIN, END, &t);
    }
    crate::capi_robot::write_after(
        &bench_path,
        BEGIN,
        END,
        &t,
        "<!-- robot-footprint:end -->",
        "### The fleet C API on the M4F: worst case, overhead, stack",
    )?;
    print!("{t}");
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn header_values_read_defines_and_enumerators() {
        let root = Path::new(env!("CARGO_MANIFEST_DIR")).join("..");
        let h = header_values(&root).unwrap();
        assert_eq!(h.get("OK"), Some(&0));
        assert_eq!(h.get("NON_FINITE"), Some(&4));
        assert_eq!(h.get("OLDER_MEASUREMENT"), Some(&36));
        assert_eq!(h.get("STORAGE_ALIGN"), Some(&8));
        assert!(h.get("STACK_STEP_F").is_some_and(|v| *v > 0));
    }

    #[test]
    fn the_battery_has_every_segment_and_its_errors() {
        let root = Path::new(env!("CARGO_MANIFEST_DIR")).join("..");
        let path = comanip_fleet::reference_fleet_path(&root, "paper-2");
        let fleet = comanip_fleet::load(&path).unwrap();
        let recs = battery(&fleet.config).unwrap();
        let count = |seg: u32| recs.iter().filter(|r| r.segment == seg).count();
        assert_eq!(count(0), CLOSED_STEPS + 1);
        assert_eq!(count(1), PERTURBED);
        assert_eq!(count(2), 6 * ERROR_ROUNDS);
        assert!(recs.iter().all(|r| (r.segment == 2) == (r.status != "OK")));
        // times never go back except for the one step that must
        for w in recs.windows(2) {
            assert!(w[1].t > w[0].t || w[1].status == "TIME_BACKWARDS");
        }
    }
}
