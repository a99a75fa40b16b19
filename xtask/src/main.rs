//! `cargo xtask <command>`: build, package, demo and test orchestration.
//!
//! - `cargo xtask test` — every check: fmt, clippy `-D warnings` (the workspace, the
//!   firmware and fuzz crates), the workspace tests (release), the embedded build of the
//!   core, the C API checks and the fmpy suite.
//! - `cargo xtask demo [--duration S] [FLEET…]` — runs the reference fleets in the fmpy
//!   closed loop of their FMUs and writes `out/<fleet>/` (CSV, figures, summary; see `demo.rs`).
//! - `cargo xtask decentralized [--check]` — `docs/DECENTRALIZED.md`: the decentralized
//!   FMUs of paper-4 under delay and loss, and a coordinator silence (see `decentralized.rs`).
//! - `cargo xtask wrappers [--check]` — the C API's and the controller FMU's cost over
//!   the core step in instructions (callgrind), a table in `docs/BENCHMARKS.md`.
//! - `cargo xtask mutants [-j N] [--shard K/N] [FILE…]` — mutation testing of the core's mathematics
//!   modules with cargo-mutants; the table goes into `docs/TESTING.md` (see `mutants.rs`).
//! - `cargo xtask sweep FILE [--scheduler ADDR] [--workers N] [--out DIR]` — a Monte-Carlo
//!   or gain sweep of the FMU closed loop on Dask (see `sweep.rs`).
mod bench;
mod capi;
mod capi_fleet;
mod capi_gen;
mod capi_package;
mod capi_robot;
mod cross;
mod decentralized;
mod demo;
mod firmware;
mod fmu;
mod fmu_doc;
mod fuzz;
mod imports;
mod mutants;
mod opt_levels;
mod platforms;
mod png;
mod profile;
mod robustness;
mod schema;
mod ssp;
mod stamp;
mod sweep;
mod wrappers;
mod zip;

use std::path::{Path, PathBuf};
use std::process::{Command, ExitCode, Output};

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
    let status = start(cmd)
        .status()
        .map_err(|e| format!("cannot start {cmd:?}: {e}"))?;
    if status.success() {
        Ok(())
    } else {
        Err(format!("{cmd:?} failed: {status}"))
    }
}

/// As [`run`], but captures the command's stdout and stderr: returns them, or an
/// error that includes them.
pub fn run_output(cmd: &mut Command) -> Result<Output, String> {
    let o = start(cmd)
        .output()
        .map_err(|e| format!("cannot start {cmd:?}: {e}"))?;
    if o.status.success() {
        Ok(o)
    } else {
        Err(format!(
            "{cmd:?} failed: {}\n{}{}",
            o.status,
            String::from_utf8_lossy(&o.stdout),
            String::from_utf8_lossy(&o.stderr)
        ))
    }
}

/// What [`run`] and [`run_output`] do before starting: the workspace root as the
/// default directory, and the command echoed.
fn start(cmd: &mut Command) -> &mut Command {
    if cmd.get_current_dir().is_none() {
        cmd.current_dir(root());
    }
    eprintln!("xtask: $ {cmd:?}");
    cmd
}

/// `cargo` of the running toolchain.
pub fn cargo() -> Command {
    Command::new(std::env::var("CARGO").unwrap_or_else(|_| "cargo".into()))
}

/// `cargo fmt --check` and clippy `-D warnings` on the two crates outside the
/// workspace: the firmware (clippy for its MCU target with every feature) and the fuzz
/// targets (on the pinned toolchain, which builds them; `cargo +nightly fuzz` runs
/// them). Each in a target directory of its own.
fn lint_standalone(root: &Path) -> Result<(), String> {
    let lint = |dir: &str, target_dir: &str, clippy_args: &[&str]| {
        run(cargo()
            .current_dir(root.join(dir))
            .args(["fmt", "--", "--check"]))?;
        run(cargo()
            .current_dir(root.join(dir))
            .env("CARGO_TARGET_DIR", root.join("target").join(target_dir))
            .args(["clippy", "--locked"])
            .args(clippy_args)
            .args(["--", "-D", "warnings"]))
    };
    lint(
        "examples/firmware",
        "firmware-clippy",
        &[
            "--release",
            "--target",
            "thumbv7em-none-eabihf",
            "--all-features",
        ],
    )?;
    lint("fuzz", "fuzz-clippy", &["--all-targets"])
}

/// The parts of `cargo xtask test`, in order; `cargo xtask test PART…` runs a subset.
const PARTS: [&str; 9] = [
    "lint",
    "rust",
    "mutants-diff",
    "embedded",
    "capi",
    "footprint",
    "fmu",
    "platforms",
    "fuzz",
];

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
        schema::schema(&root(), true)?;
        decentralized::decentralized(&root(), true)?;
        imports::check(&root(), false)?;
        run(cargo().args([
            "clippy",
            "--workspace",
            "--all-targets",
            "--",
            "-D",
            "warnings",
        ]))?;
        lint_standalone(&root())?;
        // Every doc comment's links resolve (the items' docs are the API reference).
        run(cargo()
            .args(["doc", "--workspace", "--no-deps"])
            .env("RUSTDOCFLAGS", "-D warnings"))?;
    }
    if wanted("rust") {
        run(cargo().args(["test", "--workspace", "--release"]))?;
    }
    if wanted("mutants-diff") {
        // cargo-mutants on the core lines of the latest commit: each mutant caught by
        // a core test or explained in docs/mutants-equivalent.txt.
        mutants::in_diff(&root())?;
    }
    if wanted("embedded") {
        // The core for thumbv7em/thumbv7m/thumbv6m/riscv32imac, the no-panic probe,
        // and the paper-4 firmware under QEMU compared bit for bit with the host.
        firmware::test(&root())?;
    }
    if wanted("capi") {
        capi::test(&root())?;
    }
    if wanted("footprint") {
        // docs/BENCHMARKS.md's footprint tables equal a fresh QEMU measurement
        // (instruction counts under -icount are deterministic), its wrapper table a
        // fresh callgrind count.
        firmware::footprint(&root(), true)?;
        capi_robot::footprint(&root(), true)?;
        capi_fleet::footprint(&root(), true)?;
        opt_levels::opt_levels(&root(), true)?;
        profile::profile_m0(&root(), true)?;
        wrappers::wrappers(&root(), true)?;
    }
    if wanted("fmu") {
        fmu::test(&root())?;
    }
    if wanted("platforms") {
        // linux64 and win64 (under wine) closed loops of the shipped binaries, symbol
        // versions, imports, build paths, reproducibility.
        platforms::test(&root())?;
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
        names = comanip_fleet::REFERENCE_FLEETS.to_vec();
    }
    demo::demo(&root(), &names, duration)
}

fn usage() -> String {
    "usage: cargo xtask <test [PART…]|demo [--duration S] [FLEET…]|bless|bench|capi-header|capi-package|footprint [--check]|footprint-robot|wrappers [--check]|footprint-capi|footprint-opt|profile-m0 [--check]|profile-m4f [N] [--lines]|fuzz [--seconds N]|robustness [--scheduler ADDR] [--workers N] [--table-only]|schema [--check]|decentralized [--check]|imports|mutants [-j N] [--shard K/N] [--from DIR…] [FILE…]|fmu --fleet FILE --out DIR [--platforms linux64,win64] [--debug]|sweep FILE [--scheduler ADDR] [--workers N] [--out DIR] [--replay ID]>".into()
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

/// `cargo xtask fmu --fleet FILE --out DIR [--platforms LIST] [--debug]`.
fn fmu_command(args: &[String]) -> Result<(), String> {
    let mut fleet = None;
    let mut out = None;
    let mut platforms = cross::PLATFORMS.to_vec();
    let mut debug = false;
    let mut it = args.iter();
    while let Some(a) = it.next() {
        match a.as_str() {
            "--fleet" => fleet = it.next().map(PathBuf::from),
            "--out" => out = it.next().map(PathBuf::from),
            "--platforms" => {
                let list = it.next().ok_or("fmu: --platforms needs a list")?;
                platforms = cross::parse_platforms(list).map_err(|e| format!("fmu: {e}"))?;
            }
            "--debug" => debug = true,
            other => return Err(format!("fmu: unknown argument {other}; {}", usage())),
        }
    }
    let (Some(fleet), Some(out)) = (fleet, out) else {
        return Err(usage());
    };
    fmu::package(&fleet, &out, &platforms, debug)?;
    eprintln!(
        "xtask: wrote {0}/controller.fmu, {0}/plant.fmu and {0}/closed-loop.ssp",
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
        Some("capi-package") => capi::package_command(&root()),
        Some("footprint") => {
            let check = args.get(1).is_some_and(|a| a == "--check");
            // Both tables are measured even when the fleet's budget check fails.
            let fleet = firmware::footprint(&root(), check);
            let robot = capi_robot::footprint(&root(), check);
            let capi = capi_fleet::footprint(&root(), check);
            let opt = opt_levels::opt_levels(&root(), check);
            let m0 = profile::profile_m0(&root(), check);
            let errors: Vec<String> = [fleet, robot, capi, opt, m0]
                .into_iter()
                .filter_map(Result::err)
                .collect();
            if errors.is_empty() {
                Ok(())
            } else {
                Err(errors.join("; "))
            }
        }
        Some("footprint-robot") => capi_robot::footprint(&root(), false),
        Some("footprint-capi") => capi_fleet::footprint(&root(), false),
        Some("footprint-opt") => opt_levels::opt_levels(&root(), false),
        Some("profile-m4f") => {
            let top = args.iter().find_map(|a| a.parse().ok()).unwrap_or(40);
            let lines = args.iter().any(|a| a == "--lines");
            profile::profile_m4f(&root(), top, lines)
        }
        Some("profile-m0") => {
            profile::profile_m0(&root(), args.get(1).is_some_and(|a| a == "--check"))
        }
        Some("bench") => bench::bench(&root()),
        Some("wrappers") => {
            wrappers::wrappers(&root(), args.get(1).is_some_and(|a| a == "--check"))
        }
        Some("fuzz") => fuzz_command(&args[1..]),
        Some("robustness") => robustness::robustness(&root(), &args[1..]),
        Some("fmu") => fmu_command(&args[1..]),
        Some("imports") => imports::check(&root(), true),
        Some("schema") => schema::schema(&root(), args.get(1).is_some_and(|a| a == "--check")),
        Some("decentralized") => {
            decentralized::decentralized(&root(), args.get(1).is_some_and(|a| a == "--check"))
        }
        Some("sweep") => sweep::sweep(&root(), &args[1..]),
        Some("mutants") => mutants::table(&root(), &args[1..]),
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
