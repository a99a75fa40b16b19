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
//! 32), then per step `f64` t, `f64 × 12` measurement (timestamp, pose, `q[2][4]`),
//! `u32` message length (0 or 120), `u32` flags, 120 message bytes, `f64 × 12`
//! command (u, u_lat, omega, delta, `dq[2][4]`); `f32` values are widened exactly.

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

/// The decentralized loop in scalar type `T` (robots every step, the coordinator
/// every [`DECIMATION`] steps except in `silent`), recording robot `robot`; returns
/// the fixture bytes.
fn fixture<T: Real>(
    cfg64: &FleetConfig<f64>,
    robot: usize,
    steps: usize,
    silent: std::ops::Range<usize>,
) -> Result<Vec<u8>, String> {
    let bits = 8 * std::mem::size_of::<T>() as u32;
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
    for v in [robot as u32, steps as u32, bits] {
        buf.extend_from_slice(&v.to_le_bytes());
    }
    let mut seq = 0u32;
    for k in 0..steps {
        let t = T::of(k as f64 * dt.to_f64());
        let mut msgs = vec![None; cfg.n_robots];
        if k % DECIMATION == 0 && !silent.contains(&k) {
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
            if i == robot {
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
    let c = &fleet.config;
    fs::write(&f64_path, fixture::<f64>(c, ROBOT, STEPS, SILENT)?).map_err(|e| e.to_string())?;
    fs::write(&f32_path, fixture::<f32>(c, ROBOT, STEPS, SILENT)?).map_err(|e| e.to_string())?;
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

/// Fleet measured by [`footprint`]: every robot of it, the coordinator at 20 Hz.
const FOOTPRINT_FLEET: &str = "paper-4";
/// Steps per robot run (60 s at 100 Hz).
const FOOTPRINT_STEPS: usize = 6000;
/// Instructions per SysTick tick under `-icount shift=0` on the MPS2 boards.
pub(crate) const INSTR_PER_TICK: f64 = 40.0;
/// The release profile of `examples/firmware` (the whole fleet's figures), for the
/// staticlib measured here: opt-level 2, fat LTO, one codegen unit, panic = abort.
const FIRMWARE_PROFILE: [(&str, &str); 4] = [
    ("CARGO_PROFILE_RELEASE_OPT_LEVEL", "2"),
    ("CARGO_PROFILE_RELEASE_LTO", "fat"),
    ("CARGO_PROFILE_RELEASE_CODEGEN_UNITS", "1"),
    ("CARGO_PROFILE_RELEASE_PANIC", "abort"),
];
const BEGIN: &str = "<!-- robot-footprint:begin -->";
const END: &str = "<!-- robot-footprint:end -->";
const HEADING: &str = "### One robot's controller (decentralized deployment)";

/// `robot_setup(comanip_robot_setup_f_t *s)` filling robot `robot`'s setup with the
/// fleet file's values (C's double → float conversion rounds to nearest, as
/// `FleetConfig::cast` does).
fn setup_header(fleet: &comanip_fleet::Fleet, robot: usize) -> String {
    let mine = format!("    f->robots[{robot}].");
    let mut body = format!("    s->robot_index = {robot}u;\n");
    for line in crate::capi_gen::fleet_assignments(fleet).lines() {
        if let Some(rest) = line.strip_prefix(&mine) {
            body.push_str(&format!("    s->robot.{rest}\n"));
        }
        for sec in ["gains", "control", "simulation"] {
            if let Some(rest) = line.strip_prefix(&format!("    f->{sec}.")) {
                body.push_str(&format!("    s->{sec}.{rest}\n"));
            }
        }
    }
    format!(
        "/* Generated by cargo xtask footprint: robot {robot} of {}. */\n#include \"comanip.h\"\n#include <math.h>\n\
         static void robot_setup(comanip_robot_setup_f_t *s)\n{{\n{body}}}\n",
        fleet.name
    )
}

/// Bytes of flash (code, read-only data, initialised data, unwind tables) that the
/// linker map attributes to objects of `libcomanip_capi.a`.
fn library_flash(map: &str) -> u64 {
    let body = map
        .split("Linker script and memory map")
        .nth(1)
        .unwrap_or("");
    let flash = [".text", ".rodata", ".data", ".ARM.exidx", ".ARM.extab"];
    let mut name = "";
    let mut total = 0;
    for line in body.lines() {
        let t: Vec<&str> = line.split_whitespace().collect();
        let (sec, rest) = match t.first() {
            Some(s) if s.starts_with('.') && line.starts_with(' ') => (*s, &t[1..]),
            _ => (name, &t[..]),
        };
        if t.len() == 1 && sec.starts_with('.') {
            name = sec;
            continue;
        }
        name = "";
        if let [addr, size, obj] = rest {
            if addr.starts_with("0x")
                && obj.contains("libcomanip_capi.a(")
                && flash.iter().any(|f| sec.starts_with(f))
            {
                total += u64::from_str_radix(size.trim_start_matches("0x"), 16).unwrap_or(0);
            }
        }
    }
    total
}

/// One row of the robot footprint table.
struct Row {
    robot: usize,
    platform: String,
    instr: f64,
    worst: f64,
    report: f64,
    lib_flash: u64,
    elf_flash: u64,
    storage: u64,
    stack_init: u64,
    stack_step: u64,
}

/// A robot's row, with its shape's feature and the comanip code linked by a library
/// of that shape only, B.
struct Measured {
    row: Row,
    feature: String,
    own_flash: u64,
}

/// Builds `examples/c/mcu/{source}` for the mps2-an386 board against the staticlib
/// `lib`, the generated headers in `dir` included; returns the ELF (its linker map
/// next to it).
pub(crate) fn mcu_build(
    root: &Path,
    dir: &Path,
    source: &str,
    lib: &Path,
) -> Result<PathBuf, String> {
    let elf = dir.join(source.replace(".c", ".elf"));
    let src = root.join("examples/c/mcu").join(source);
    let include = root.join("c-api/include");
    crate::capi::link_mcu(root, &[&include, dir], &[src], &[lib.to_path_buf()], &elf)?;
    Ok(elf)
}

/// Runs `elf` under QEMU in `dir` (its fixture files) and returns its `key value`
/// lines; an error unless it exits 0 with `status ok`.
pub(crate) fn qemu_run(
    dir: &Path,
    elf: &Path,
) -> Result<std::collections::BTreeMap<String, String>, String> {
    let (ok, text) = crate::capi::run_qemu(elf, &dir.join("qemu.txt"))?;
    let kv: std::collections::BTreeMap<String, String> = text
        .lines()
        .filter_map(|l| l.split_once(' '))
        .map(|(a, b)| (a.to_string(), b.to_string()))
        .collect();
    if !ok || kv.get("status").map(String::as_str) != Some("ok") {
        return Err(format!("{} under QEMU failed:\n{text}", elf.display()));
    }
    Ok(kv)
}

/// Builds `robot_footprint.c` for robot `robot` against `lib` in `out/{name}` and runs
/// it under QEMU on its fixture.
fn measure_robot(
    root: &Path,
    (out, name): (&Path, &str),
    fleet: &comanip_fleet::Fleet,
    robot: usize,
    lib: &Path,
) -> Result<Row, String> {
    let dir = out.join(name);
    fs::create_dir_all(&dir).map_err(|e| e.to_string())?;
    fs::write(dir.join("robot_setup.h"), setup_header(fleet, robot)).map_err(|e| e.to_string())?;
    let fx = fixture::<f32>(&fleet.config, robot, FOOTPRINT_STEPS, 0..0)?;
    fs::write(dir.join("robot.bin"), fx).map_err(|e| e.to_string())?;
    let elf = mcu_build(root, &dir, "robot_footprint.c", lib)?;
    let map = dir.join("robot_footprint.map");
    let kv = qemu_run(&dir, &elf)?;
    let num = |k: &str| -> Result<u64, String> {
        kv.get(k)
            .ok_or(format!("robot {robot}: no {k}"))?
            .parse()
            .map_err(|e| format!("{k}: {e}"))
    };
    let steps = num("steps")? as f64;
    let sizes = crate::run_output(Command::new("arm-none-eabi-size").arg("-A").arg(&elf))?;
    let elf_flash = String::from_utf8_lossy(&sizes.stdout)
        .lines()
        .filter_map(|l| {
            let v: Vec<&str> = l.split_whitespace().collect();
            let flash = [".isr_vector", ".text", ".rodata", ".ARM.exidx", ".data"];
            match v.as_slice() {
                [name, size, _] if flash.contains(name) => size.parse::<u64>().ok(),
                _ => None,
            }
        })
        .sum();
    let map_text = fs::read_to_string(&map).map_err(|e| e.to_string())?;
    let per_step = |ticks: u64| ticks as f64 * INSTR_PER_TICK / steps;
    Ok(Row {
        robot,
        platform: fleet.config.robots()[robot].platform.name().to_string(),
        instr: per_step(num("ticks_step")?.saturating_sub(num("ticks_base")?)),
        worst: num("ticks_step_max")? as f64 * INSTR_PER_TICK,
        report: per_step(num("ticks_report")?),
        lib_flash: library_flash(&map_text),
        elf_flash,
        storage: num("storage")?,
        stack_init: num("stack_init")?,
        stack_step: num("stack_step")?,
    })
}

/// The M4F row of `fleet` in the Rust firmware's table of `bench` (`cargo xtask
/// footprint`), if there: instructions per step, flash, RAM total.
pub(crate) fn fleet_figures(bench: &str, fleet: &str) -> Option<(f64, u64, u64)> {
    let line = bench
        .lines()
        .find(|l| l.starts_with(&format!("| Cortex-M4F (mps2-an386) | {fleet} |")))?;
    let c: Vec<&str> = line.split('|').map(str::trim).collect();
    Some((
        c.get(4)?.parse().ok()?,
        c.get(6)?.parse().ok()?,
        c.get(9)?.parse().ok()?,
    ))
}

/// `cargo xtask footprint` (robot part; alone: `cargo xtask footprint-robot`): every
/// robot of paper-4 through the robot-MCU C API on the Cortex-M4F under QEMU; writes
/// the table into docs/BENCHMARKS.md next to the whole fleet's figures (`check`: only
/// compares it with the committed one).
pub fn footprint(root: &Path, check: bool) -> Result<(), String> {
    let lib = build_staticlib(root)?;
    let path = comanip_fleet::reference_fleet_path(root, FOOTPRINT_FLEET);
    let fleet = comanip_fleet::load(&path).map_err(|e| e.to_string())?;
    let out = root.join("target/robot-footprint");
    let mut rows = Vec::new();
    for (i, r) in fleet.config.robots().iter().enumerate() {
        let row = measure_robot(root, (&out, &format!("robot{i}")), &fleet, i, &lib)?;
        // The library a robot's own MCU would ship: its shape's solve only; the same
        // run, so the same commands (the harness compares each with the host's).
        let feature = shape_feature(r.platform.inputs(), r.n_arms);
        let own_lib = build_staticlib_with(root, &feature)?;
        let own = measure_robot(root, (&out, &format!("robot{i}-own")), &fleet, i, &own_lib)?;
        rows.push(Measured {
            row,
            feature,
            own_flash: own.lib_flash,
        });
    }
    let bench_path = root.join("docs/BENCHMARKS.md");
    let bench = fs::read_to_string(&bench_path).map_err(|e| e.to_string())?;
    let t = robot_table(&rows, fleet_figures(&bench, FOOTPRINT_FLEET));
    publish(&bench_path, (BEGIN, END), &t, check, HEADING)
}

/// The C API's cargo feature of a robot shape (`shape-3x7`): its solve's rows (3 per
/// arm) × columns (the platform's inputs and 4 joints per arm).
fn shape_feature(inputs: usize, arms: usize) -> String {
    format!("shape-{}x{}", 3 * arms, inputs + 4 * arms)
}

/// The thumbv7em-none-eabihf release staticlib with the firmware's profile
/// ([`FIRMWARE_PROFILE`]) and every robot shape, the one the MCU package ships;
/// returns its path ([`build_staticlib_with`]).
pub(crate) fn build_staticlib(root: &Path) -> Result<PathBuf, String> {
    build_staticlib_with(root, "all-shapes")
}

/// As [`build_staticlib`], with the crate's `features` (its shapes) instead of all
/// shapes, in a target directory of its own per feature list. Built
/// with `cargo rustc --crate-type staticlib`: with the manifest's three crate types
/// (staticlib, cdylib, rlib) cargo leaves out `-C lto`, and without LTO the core's
/// non-generic routines (the f32 math) are not inlined into the API's code
/// (docs/BENCHMARKS.md: 20,404 → 18,973 instructions per paper-4 step).
pub(crate) fn build_staticlib_with(root: &Path, features: &str) -> Result<PathBuf, String> {
    let target = match features {
        "all-shapes" => root.join("target/robot-footprint/cargo"),
        _ => root
            .join("target/robot-footprint")
            .join(format!("cargo-{features}")),
    };
    crate::run_output(
        crate::cargo()
            .current_dir(root)
            .args(["rustc", "-p", "comanip-capi", "--release"])
            .args(["--target", "thumbv7em-none-eabihf", "--no-default-features"])
            .args(["--features", features])
            .args(["--crate-type", "staticlib"])
            .env("CARGO_TARGET_DIR", &target)
            .envs(FIRMWARE_PROFILE),
    )?;
    Ok(target.join("thumbv7em-none-eabihf/release/libcomanip_capi.a"))
}

/// A footprint section of docs/BENCHMARKS.md (`path`): with `check`, requires the text
/// between `begin` and `end` to be `body` ([`crate::firmware::check_section`]); else
/// writes it there, a new section after the fleet footprint table under `heading`,
/// and prints it.
pub(crate) fn publish(
    path: &Path,
    (begin, end): (&str, &str),
    body: &str,
    check: bool,
    heading: &str,
) -> Result<(), String> {
    if check {
        return crate::firmware::check_section(path, begin, end, body);
    }
    write_after(path, begin, end, body, "<!-- footprint:end -->", heading)?;
    print!("{body}");
    Ok(())
}

/// Writes `body` between `begin` and `end` in the markdown file `path`; a new
/// section goes after the marker `after` under the heading `heading`.
pub(crate) fn write_after(
    path: &Path,
    begin: &str,
    end: &str,
    body: &str,
    after: &str,
    heading: &str,
) -> Result<(), String> {
    let text = fs::read_to_string(path).map_err(|e| e.to_string())?;
    let block = format!("{begin}\n{body}{end}");
    let new = match (text.find(begin), text.find(end)) {
        (Some(a), Some(b)) if a < b => format!("{}{block}{}", &text[..a], &text[b + end.len()..]),
        _ => match text.find(after) {
            Some(p) => {
                let p = p + after.len();
                format!("{}\n\n{heading}\n\n{block}{}", &text[..p], &text[p..])
            }
            None => format!("{}\n\n{block}\n", text.trim_end()),
        },
    };
    fs::write(path, new).map_err(|e| e.to_string())
}

fn robot_table(measured: &[Measured], fleet: Option<(f64, u64, u64)>) -> String {
    use std::fmt::Write as _;
    let mut t = String::new();
    let _ = writeln!(
        t,
        "Measured by `cargo xtask footprint` (`footprint-robot` alone): each robot of \
         {FOOTPRINT_FLEET} through the robot-MCU C API (`comanip_robot_step_f`, float flavour; \
         `examples/c/mcu/robot_footprint.c` linked with the thumbv7em-none-eabihf release \
         staticlib built with the firmware's profile: opt-level 2, fat LTO, one codegen unit, panic = abort; arm-none-eabi-gcc -O2, `--gc-sections`) on QEMU mps2-an386 (Cortex-M4F), \
         `-icount shift=0`, SysTick = 40 instructions/tick, baseline removed. Inputs: a native \
         Rust decentralized run (coordinator at 20 Hz, every robot at 100 Hz, {FOOTPRINT_STEPS} \
         steps), replayed from the host by semihosting; every command and flag equals the host's \
         `RobotController<f32>` bit for bit. A step includes decoding and checking the \
         reference message when one arrived (every 5th step). The library has every robot \
         shape (its default features); each robot also runs against a library with its own \
         shape's solve only (`--no-default-features --features shape-RxC`, DESIGN §11.7), \
         the one its own MCU would ship, with the same commands.\n"
    );
    let _ = writeln!(
        t,
        "| robot | platform | instructions / step (mean) | worst step | report message | flash: comanip code linked, B | the same, its shape only (feature), B | flash: whole ELF (newlib, harness), B | controller storage, B | stack: init, B | stack: step, B | RAM (storage + worst stack), B |"
    );
    let _ = writeln!(t, "|---|---|---|---|---|---|---|---|---|---|---|---|");
    for Measured {
        row: r,
        feature,
        own_flash,
    } in measured
    {
        let _ = writeln!(
            t,
            "| {} | {} | {:.0} | {:.0} | {:.0} | {} | {own_flash} (`{feature}`) | {} | {} | {} | {} | {} |",
            r.robot,
            r.platform,
            r.instr,
            r.worst,
            r.report,
            r.lib_flash,
            r.elf_flash,
            r.storage,
            r.stack_init,
            r.stack_step,
            r.storage + r.stack_init.max(r.stack_step)
        );
    }
    let rows = measured.iter().map(|m| &m.row);
    if let (Some((fi, ff, fr)), Some(worst)) =
        (fleet, rows.max_by(|a, b| a.instr.total_cmp(&b.instr)))
    {
        let ram = worst.storage + worst.stack_init.max(worst.stack_step);
        let _ = writeln!(
            t,
            "\nAgainst the whole {FOOTPRINT_FLEET} fleet on one M4F (its row in the table \
             above, the Rust firmware, as last written by `cargo xtask footprint`): the costliest robot takes {:.0} % of its instructions per step \
             ({:.0} / {fi:.0}) and {:.0} % of its RAM ({ram} / {fr} B), in steady state (step \
             stack) {:.0} %; the comanip code it links is {} B against the fleet's whole image \
             of {ff} B ({:.0} %).",
            100.0 * worst.instr / fi,
            worst.instr,
            100.0 * ram as f64 / fr as f64,
            100.0 * (worst.storage + worst.stack_step) as f64 / fr as f64,
            worst.lib_flash,
            100.0 * worst.lib_flash as f64 / ff as f64,
        );
    }
    t
}
