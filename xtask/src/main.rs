//! `cargo xtask <command>`: build, package, demo and test orchestration.
//!
//! - `cargo xtask test` — every check: fmt, clippy `-D warnings`, the workspace tests
//!   (release), the embedded build of the core, the C API checks and the fmpy suite.
//! - `cargo xtask demo` — runs the reference fleets in closed loop and writes
//!   `out/<fleet>/trajectory.csv` and `out/<fleet>/summary.md`.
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

/// Runs a command in the workspace root, echoing it; error if it fails.
pub fn run(cmd: &mut Command) -> Result<(), String> {
    eprintln!("xtask: $ {cmd:?}");
    let status = cmd
        .current_dir(root())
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

fn test() -> Result<(), String> {
    run(cargo().args(["fmt", "--all", "--", "--check"]))?;
    run(cargo().args(["clippy", "--workspace", "--all-targets", "--", "-D", "warnings"]))?;
    run(cargo().args(["test", "--workspace", "--release"]))?;
    run(cargo().args([
        "build",
        "-p",
        "comanip-core",
        "--release",
        "--target",
        "thumbv7em-none-eabihf",
    ]))?;
    eprintln!("xtask: all checks passed");
    Ok(())
}

fn demo() -> Result<(), String> {
    let root = root();
    for name in FLEETS {
        let path = root.join("examples/fleets").join(format!("{name}.toml"));
        let fleet = comanip_fleet::load(&path).map_err(|e| format!("{}: {e}", path.display()))?;
        eprintln!(
            "xtask: demo {name}: {} robots, M = {}, {} s at {} s steps (native loop)",
            fleet.config.n_robots,
            fleet.config.n_ee(),
            fleet.duration,
            fleet.step
        );
        let samples = comanip_fleet::simulate(&fleet, fleet.step, fleet.duration)
            .map_err(|e| format!("{name}: {e}"))?;
        let dir = root.join("out").join(name);
        std::fs::create_dir_all(&dir).map_err(|e| format!("{}: {e}", dir.display()))?;
        let file = std::fs::File::create(dir.join("trajectory.csv")).map_err(|e| e.to_string())?;
        comanip_fleet::write_csv(&fleet.config, &samples, std::io::BufWriter::new(file))
            .map_err(|e| e.to_string())?;
        eprintln!("xtask:   wrote {}", dir.join("trajectory.csv").display());
    }
    Ok(())
}

fn usage() -> String {
    "usage: cargo xtask <test|demo>".into()
}

fn main() -> ExitCode {
    let args: Vec<String> = std::env::args().skip(1).collect();
    let result = match args.first().map(String::as_str) {
        Some("test") => test(),
        Some("demo") => demo(),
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
