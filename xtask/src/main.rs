//! `cargo xtask <command>`: build, package, demo and test orchestration.
//!
//! - `cargo xtask test` — every check: fmt, clippy `-D warnings`, the workspace tests
//!   (release), the embedded build of the core, the C API checks and the fmpy suite.
//! - `cargo xtask demo [--duration S] [FLEET…]` — runs the reference fleets in the fmpy
//!   closed loop of their FMUs and writes `out/<fleet>/` (CSV, figures, summary; see `demo.rs`).
//! - `cargo xtask sweep FILE [--scheduler ADDR] [--workers N] [--out DIR]` — a Monte-Carlo
//!   or gain sweep of the FMU closed loop on Dask (see `sweep.rs`).
mod bench;
mod capi;
mod demo;
mod firmware;
mod fmu;
mod fuzz;
mod robustness;
mod sweep;

use std::path::{Path, PathBuf};
use std::process::{Command, ExitCode};

/// The reference scenarios of SPEC §8.
pub const FLEETS: [&str; 4] = ["paper-2", "paper-3", "paper-4", "dual-arm"];

/// The workspace root (parent of `xtask/`).
pub fn root() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR"))
        .parent()
        .map(Path::to_path_buf)
        .unwrap_or_else(|| PathBuf::from("."))
}

/// Runs a command (in the workspace root unless it has a directory of its own),
/// echoing it; error if it cannot start or fails.
pub fn run(cmd: &mut Command) -> Result<(), String> {
    if cmd.get_current_dir().is_none() {
        cmd.current_dir(root());
    }
    eprintln!("xtask: $ {cmd:?}");
    let status = cmd
        .status()
        .map_err(|e| format!("cannot start {cmd:?}: {e}"))?;
    if status.success() {
        Ok(())
    } else {
        Err(format!("{cmd:?} failed: {status}"))
    }
}

/// `cargo` of the running toolchain.
pub fn cargo() -> Command {
    Command::new(std::env::var("CARGO").unwrap_or_else(|_| "cargo".into()))
}

/// The parts of `cargo xtask test`, in order; `cargo xtask test PART…` runs a subset.
const PARTS: [&str; 6] = ["lint", "rust", "embedded", "capi", "fmu", "fuzz"];

fn test(only: &[String]) -> Result<(), String> {
    for part in only {
        if !PARTS.contains(&part.as_str()) {
            return Err(format!(
                "unknown test part {part} (parts: {})",
                PARTS.join(", ")
            ));
        }
    }
    let wanted = |p: &str| only.is_empty() || only.iter().any(|o| o == p);
    if wanted("lint") {
        run(cargo().args(["fmt", "--all", "--", "--check"]))?;
        run(cargo().args([
            "clippy",
            "--workspace",
            "--all-targets",
            "--",
            "-D",
            "warnings",
        ]))?;
    }
    if wanted("rust") {
        run(cargo().args(["test", "--workspace", "--release"]))?;
    }
    if wanted("embedded") {
        // The core for thumbv7em/thumbv7m/thumbv6m/riscv32imac, the no-panic probe,
        // and the paper-4 firmware under QEMU compared bit for bit with the host.
        firmware::test(&root())?;
    }
    if wanted("capi") {
        capi::test(&root())?;
    }
    if wanted("fmu") {
        fmu::test(&root())?;
    }
    if wanted("fuzz") {
        fuzz::smoke(&root())?;
    }
    eprintln!("xtask: all checks passed");
    Ok(())
}

/// `cargo xtask demo [--duration S] [FLEET…]` (default: the four reference fleets).
fn demo_command(args: &[String]) -> Result<(), String> {
    let mut duration = None;
    let mut names: Vec<&str> = Vec::new();
    let mut it = args.iter();
    while let Some(a) = it.next() {
        match a.as_str() {
            "--duration" => {
                let v = it.next().ok_or("demo: --duration needs a value")?;
                duration = Some(
                    v.parse::<f64>()
                        .map_err(|e| format!("demo: --duration {v}: {e}"))?,
                );
            }
            name => names.push(name),
        }
    }
    if names.is_empty() {
        names = FLEETS.to_vec();
    }
    demo::demo(&root(), &names, duration)
}

fn usage() -> String {
    "usage: cargo xtask <test [PART…]|demo [--duration S] [FLEET…]|bless|bench|capi-header|footprint|fuzz [--seconds N]|robustness [--scheduler ADDR] [--workers N]|fmu --fleet FILE --out DIR|sweep FILE [--scheduler ADDR] [--workers N] [--out DIR] [--replay ID]>".into()
}

/// `cargo xtask fuzz [--seconds N]` (default 60 s per target).
fn fuzz_command(args: &[String]) -> Result<(), String> {
    let seconds = match args {
        [] => 60,
        [flag, n] if flag == "--seconds" => {
            n.parse().map_err(|e| format!("fuzz: --seconds {n}: {e}"))?
        }
        _ => return Err(usage()),
    };
    fuzz::fuzz(&root(), seconds)
}

/// `cargo xtask fmu --fleet FILE --out DIR`.
fn fmu_command(args: &[String]) -> Result<(), String> {
    let mut fleet = None;
    let mut out = None;
    let mut it = args.iter();
    while let Some(a) = it.next() {
        match a.as_str() {
            "--fleet" => fleet = it.next().map(PathBuf::from),
            "--out" => out = it.next().map(PathBuf::from),
            other => return Err(format!("fmu: unknown argument {other}; {}", usage())),
        }
    }
    let (Some(fleet), Some(out)) = (fleet, out) else {
        return Err(usage());
    };
    fmu::package(&fleet, &out)?;
    eprintln!(
        "xtask: wrote {0}/controller.fmu and {0}/plant.fmu",
        out.display()
    );
    Ok(())
}

fn main() -> ExitCode {
    let args: Vec<String> = std::env::args().skip(1).collect();
    let result = match args.first().map(String::as_str) {
        Some("test") => test(&args[1..]),
        Some("demo") => demo_command(&args[1..]),
        Some("bless") => fmu::bless(&root()),
        Some("capi-header") => capi::header(&root()),
        Some("footprint") => firmware::footprint(&root()),
        Some("bench") => bench::bench(&root()),
        Some("fuzz") => fuzz_command(&args[1..]),
        Some("robustness") => robustness::robustness(&root(), &args[1..]),
        Some("fmu") => fmu_command(&args[1..]),
        Some("sweep") => sweep::sweep(&root(), &args[1..]),
        _ => Err(usage()),
    };
    match result {
        Ok(()) => ExitCode::SUCCESS,
        Err(e) => {
            eprintln!("xtask: error: {e}");
            ExitCode::FAILURE
        }
    }
}
