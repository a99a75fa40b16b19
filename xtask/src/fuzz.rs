//! `cargo xtask fuzz --seconds N` and the fuzz smoke run of `cargo xtask test`.
//!
//! The targets live in `fuzz/` (its own workspace, built by `cargo +nightly fuzz`):
//!
//! | target | input | property |
//! |---|---|---|
//! | `fleet_parse` | arbitrary bytes → `comanip_fleet::parse` | no panic; a parsed fleet validates and its first step is in bounds |
//! | `controller_step` | config + states + time + reference, f64 and f32 | no panic; `Ok` → finite commands within the documented bounds, `Err` → zero commands |
//! | `capi_step` | the same through `comanip_init`/`comanip_step[_external]` (both flavours), bad lengths, NULLs | no `COMANIP_PANIC`; `OK` → bounds; error → zeroed commands and a latched halt |
//!
//! Each target starts from the committed seeds in `fuzz/corpus/<target>/` and the
//! working corpus of earlier runs in `fuzz/target/corpus/<target>/`, where libFuzzer
//! also writes what it finds (not committed).
//! A crash leaves its input in `fuzz/artifacts/<target>/` and fails the run; turn it
//! into a regression test in the normal suites.
//!
//! Builds are optimised with debug assertions on (`-O -a`: integer overflow and
//! nalgebra/core `debug_assert!`s are checked too).
//!
//! Requirements: a nightly toolchain (`rustup toolchain install nightly`) and
//! `cargo install cargo-fuzz --locked`. [`smoke`] skips with a message (it does not
//! fail) when either is missing; [`fuzz`] fails.

use std::path::Path;
use std::process::Command;

/// The fuzz targets, in the order they run.
pub const TARGETS: [&str; 4] = ["fleet_parse", "controller_step", "capi_step", "wire_decode"];

/// Seconds per target of the smoke run in `cargo xtask test`.
pub const SMOKE_SECONDS: u64 = 10;

/// Whether `cargo +nightly fuzz` can run; `Err` says what is missing.
fn available(root: &Path) -> Result<(), String> {
    let nightly = Command::new("cargo")
        .args(["+nightly", "--version"])
        .current_dir(root)
        .output();
    match nightly {
        Ok(o) if o.status.success() => {}
        _ => return Err("no nightly toolchain (rustup toolchain install nightly)".into()),
    }
    let fuzz = Command::new("cargo")
        .args(["+nightly", "fuzz", "--version"])
        .current_dir(root)
        .output();
    match fuzz {
        Ok(o) if o.status.success() => Ok(()),
        _ => Err("cargo-fuzz is not installed (cargo install cargo-fuzz --locked)".into()),
    }
}

/// Runs one target for `seconds` (libFuzzer `-max_total_time`), returning the
/// number of executions libFuzzer reported.
fn run_target(root: &Path, target: &str, seconds: u64) -> Result<u64, String> {
    let dir = root.join("fuzz");
    let seeds = dir.join("corpus").join(target);
    // libFuzzer writes what it finds into its first corpus directory: keep that in
    // fuzz/target/ (ignored) and read the committed seeds from the second.
    let corpus = dir.join("target").join("corpus").join(target);
    std::fs::create_dir_all(&corpus).map_err(|e| format!("{}: {e}", corpus.display()))?;
    let mut cmd = Command::new("cargo");
    cmd.current_dir(&dir)
        // the fuzz workspace is built by nightly; keep the root's CARGO settings out
        .env_remove("CARGO")
        .env_remove("RUSTUP_TOOLCHAIN")
        .args(["+nightly", "fuzz", "run", "-O", "-a", target])
        .arg(&corpus)
        .arg(&seeds)
        .args([
            "--",
            &format!("-max_total_time={seconds}"),
            "-max_len=4096",
            "-timeout=10",
            "-rss_limit_mb=2048",
            "-print_final_stats=1",
        ]);
    eprintln!("xtask: $ {cmd:?}");
    let out = cmd
        .output()
        .map_err(|e| format!("cannot run cargo fuzz: {e}"))?;
    let stderr = String::from_utf8_lossy(&out.stderr);
    if !out.status.success() {
        let tail: Vec<&str> = stderr.lines().rev().take(40).collect();
        let tail: Vec<&str> = tail.into_iter().rev().collect();
        return Err(format!(
            "fuzz target {target} failed ({}); input in fuzz/artifacts/{target}/:\n{}",
            out.status,
            tail.join("\n")
        ));
    }
    let execs = stderr
        .lines()
        .find_map(|l| l.strip_prefix("stat::number_of_executed_units:"))
        .and_then(|v| v.trim().parse().ok())
        .unwrap_or(0);
    Ok(execs)
}

/// Runs every target for `seconds` each; prints the executions per target.
pub fn fuzz(root: &Path, seconds: u64) -> Result<(), String> {
    available(root)?;
    let mut report = Vec::new();
    for t in TARGETS {
        let n = run_target(root, t, seconds)?;
        eprintln!("xtask: fuzz {t}: {n} executions in {seconds} s, no crash");
        report.push((t, n));
    }
    eprintln!("xtask: fuzz summary ({seconds} s per target):");
    for (t, n) in report {
        eprintln!("xtask:   {t:<16} {n:>10} executions");
    }
    Ok(())
}

/// The bounded fuzz run of `cargo xtask test`: each target for [`SMOKE_SECONDS`].
/// Skips (Ok, with a message) only when nightly or cargo-fuzz is missing.
pub fn smoke(root: &Path) -> Result<(), String> {
    if let Err(why) = available(root) {
        eprintln!(
            "xtask: SKIPPING the fuzz smoke run: {why}. CI must install a nightly \
             toolchain and cargo-fuzz to run it."
        );
        return Ok(());
    }
    fuzz(root, SMOKE_SECONDS)
}
