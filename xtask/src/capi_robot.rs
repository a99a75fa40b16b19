//! The robot-MCU C API's end-to-end check (DESIGN §12.7), part of `cargo xtask test
//! capi`: a native Rust run of the decentralized loop writes, for one robot, every
//! step's measurement, the reference message it received (the Rust coordinator's
//! encoder) and the Rust `RobotController`'s command and flags; the C test
//! `c-api/ctest/test_robot.c` replays it through `comanip_robot_step` in both
//! flavours and requires the same bits, then checks refused messages, the latch,
//! NULL pointers and short buffers (plain and under valgrind).
//!
//! The run: the `limits` fleet (acceleration and steering-rate limits), robots at
//! 100 Hz, the coordinator at 20 Hz, silent from 1.5 s to 2.5 s (past the 0.25 s
//! reference timeout: the robots stop within their limits, then resume).
//!
//! Fixture (little-endian): `"CMRF"`, `u32` robot, `u32` steps, `u32` bits (64 or
//! 32), then per step `f64` t, `f64 × 12` measurement (timestamp, pose, q[2][4]),
//! `u32` message length (0 or 120), `u32` flags, 120 message bytes, `f64 × 12`
//! command (u, u_lat, omega, delta, dq[2][4]); `f32` values are widened exactly.

use comanip_core::formation::Points;
use comanip_core::robot::fleet_kinematics;
use comanip_core::wire::{decode_reference, encode_reference, REFERENCE_LEN};
use comanip_core::{
    Coordinator, FleetConfig, Output, Plant, Real, RobotCommand, RobotController, RobotOutput,
    MAX_EE,
};
use std::fs;
use std::path::{Path, PathBuf};
use std::process::Command;

/// The fleet the C test runs (a C header is generated from it).
const FLEET: &str = "examples/fleets/limits.toml";
/// The robot replayed (0-based): the car-like one.
pub const ROBOT: usize = 1;
const STEPS: usize = 400;
/// Robot steps per coordinator step (100 Hz / 20 Hz).
const DECIMATION: usize = 5;
/// The coordinator is silent for robot steps in this range.
const SILENT: std::ops::Range<usize> = 150..250;

fn ee_of<T: Real>(cfg: &FleetConfig<T>, plant: &Plant<T>) -> Points<T> {
    let mut kin = [None; MAX_EE];
    fleet_kinematics(cfg, plant.states(), &mut kin);
    let mut h = [[T::ZERO; 3]; MAX_EE];
    for (p, k) in h.iter_mut().zip(kin) {
        if let Some(k) = k {
            *p = k.h;
        }
    }
    h
}

fn put(buf: &mut Vec<u8>, xs: impl IntoIterator<Item = f64>) {
    for x in xs {
        buf.extend_from_slice(&x.to_le_bytes());
    }
}

/// The decentralized loop in scalar type `T`; returns the fixture bytes.
fn fixture<T: Real>(cfg64: &FleetConfig<f64>, bits: u32) -> Result<Vec<u8>, String> {
    let cfg: FleetConfig<T> = cfg64.cast();
    let e = |e: &dyn std::fmt::Display| format!("robot fixture: {e}");
    let co = Coordinator::new(cfg).map_err(|x| e(&x))?;
    let mut robots = (0..cfg.n_robots)
        .map(|i| RobotController::new(&cfg, i))
        .collect::<Result<Vec<_>, _>>()
        .map_err(|x| e(&x))?;
    let mut plant = Plant::new(cfg, 1).map_err(|x| e(&x))?;
    let mut co_out = Output::zero();
    let mut rout = RobotOutput::zero();
    let dt = cfg.simulation.step;
    let mut buf = b"CMRF".to_vec();
    for v in [ROBOT as u32, STEPS as u32, bits] {
        buf.extend_from_slice(&v.to_le_bytes());
    }
    let mut seq = 0u32;
    for k in 0..STEPS {
        let t = T::of(k as f64 * dt.to_f64());
        let mut msgs = vec![None; cfg.n_robots];
        if k % DECIMATION == 0 && !SILENT.contains(&k) {
            seq += 1;
            let mut xdot = [[T::ZERO; 3]; MAX_EE];
            let h = ee_of(&cfg, &plant);
            co.step(t, &h, None, &mut co_out, &mut xdot)
                .map_err(|x| e(&x))?;
            for (i, m) in msgs.iter_mut().enumerate() {
                let r = co
                    .reference(i, t, seq, &co_out, &xdot)
                    .ok_or("no reference")?;
                *m = Some(encode_reference(&r));
            }
        }
        let mut cmds = [RobotCommand::zero(); comanip_core::MAX_ROBOTS];
        for (i, rc) in robots.iter_mut().enumerate() {
            if let Some(m) = &msgs[i] {
                let r = decode_reference::<T>(m).map_err(|x| e(&x))?;
                rc.accept(&r).map_err(|x| e(&x))?;
            }
            let st = plant.states()[i];
            let flags = rc.step(t, &st, &mut rout).map_err(|x| e(&x))?;
            cmds[i] = rout.command;
            if i == ROBOT {
                put(&mut buf, [t.to_f64(), t.to_f64()]);
                put(
                    &mut buf,
                    st.pose
                        .iter()
                        .chain(st.q.iter().flatten())
                        .map(|x| x.to_f64()),
                );
                let len = if msgs[i].is_some() { REFERENCE_LEN } else { 0 };
                buf.extend_from_slice(&(len as u32).to_le_bytes());
                buf.extend_from_slice(&u32::from(flags.0).to_le_bytes());
                buf.extend_from_slice(&msgs[i].unwrap_or([0; REFERENCE_LEN]));
                let c = rout.command;
                put(
                    &mut buf,
                    [c.u, c.u_lat, c.omega, c.delta].map(|x| x.to_f64()),
                );
                put(&mut buf, c.dq.iter().flatten().map(|x| x.to_f64()));
            }
        }
        plant.step(&cmds[..cfg.n_robots], dt).map_err(|x| e(&x))?;
    }
    Ok(buf)
}

/// The limits fleet as a C function `limits_fleet(comanip_fleet_t *f)`.
fn fleet_header(root: &Path) -> Result<String, String> {
    let fleet = comanip_fleet::load(&root.join(FLEET)).map_err(|e| e.to_string())?;
    Ok(format!(
        "/* Generated by cargo xtask test capi from {FLEET}. */\n#include \"comanip.h\"\n#include <math.h>\n\
         #define FIXTURE_ROBOT {ROBOT}u\n\
         static void limits_fleet(comanip_fleet_t *f)\n{{\n    comanip_fleet_defaults(f);\n{}}}\n",
        crate::capi_gen::fleet_assignments(&fleet)
    ))
}

/// Writes the fixtures and the fleet header into `out`, builds `test_robot.c`
/// against the shared library in `release`, runs it (and under valgrind).
pub fn c_test(root: &Path, out: &Path, include: &Path, release: &Path) -> Result<(), String> {
    let fleet = comanip_fleet::load(&root.join(FLEET)).map_err(|e| e.to_string())?;
    let f64_path = out.join("robot_fixture_f64.bin");
    let f32_path = out.join("robot_fixture_f32.bin");
    fs::write(&f64_path, fixture::<f64>(&fleet.config, 64)?).map_err(|e| e.to_string())?;
    fs::write(&f32_path, fixture::<f32>(&fleet.config, 32)?).map_err(|e| e.to_string())?;
    fs::write(out.join("limits_fleet.h"), fleet_header(root)?).map_err(|e| e.to_string())?;
    let bin = out.join("test_robot");
    crate::run_output(
        Command::new("gcc")
            .args([
                "-std=c99",
                "-g",
                "-O1",
                "-Wall",
                "-Wextra",
                "-Werror",
                "-pedantic",
            ])
            .arg("-I")
            .arg(include)
            .arg("-I")
            .arg(out)
            .arg(root.join("c-api/ctest/test_robot.c"))
            .arg("-o")
            .arg(&bin)
            .arg("-L")
            .arg(release)
            .arg(format!("-Wl,-rpath,{}", release.display()))
            .args(["-lcomanip_capi", "-lm"]),
    )?;
    let args: [PathBuf; 2] = [f64_path, f32_path];
    let o = crate::run_output(Command::new(&bin).args(&args).env_remove("LD_LIBRARY_PATH"))?;
    print!("{}", String::from_utf8_lossy(&o.stdout));
    crate::capi::memcheck_args(out, &bin, &args)
}
