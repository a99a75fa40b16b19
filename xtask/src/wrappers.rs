//! `cargo xtask wrappers [--check]`: what the C API and the controller FMU add to the
//! core's step, in instructions per step counted by callgrind (deterministic, unlike
//! wall-clock ratios on a shared machine). Writes the table between [`BEGIN`] and
//! [`END`] in docs/BENCHMARKS.md; `--check` fails when a committed count is more than
//! [`TOLERANCE`] off a fresh one.

use crate::{cargo, run, run_output};
use std::fmt::Write as _;
use std::fs;
use std::path::{Path, PathBuf};
use std::process::Command;

const BEGIN: &str = "<!-- wrappers:begin -->";
const END: &str = "<!-- wrappers:end -->";

/// The fleets measured and the periods run for each.
const FLEETS: [(&str, u64); 3] = [("paper-2", 1000), ("paper-4", 1000), ("dual-arm", 1000)];

/// Relative difference `--check` accepts between a committed and a fresh count: the
/// counts include glibc's `memcpy`/`memset`, whose variant depends on the CPU, and the
/// set-up subtracted varies by a few instructions (hash seeds).
const TOLERANCE: f64 = 0.005;

/// Instructions per step of the three paths of one fleet.
struct Row {
    fleet: &'static str,
    inputs: u64,
    commands: u64,
    direct: f64,
    capi: f64,
    fmu: f64,
}

/// Total instructions of `instructions FLEET PATH N` under callgrind, and its stdout.
fn collected(bin: &Path, fleet: &str, path: &str, n: u64) -> Result<(u64, String), String> {
    let o = run_output(
        Command::new("valgrind")
            .args(["--tool=callgrind", "--callgrind-out-file=/dev/null"])
            .arg(bin)
            .args([fleet, path, &n.to_string()]),
    )?;
    let err = String::from_utf8_lossy(&o.stderr);
    let total = err
        .lines()
        .find_map(|l| l.split("Collected :").nth(1))
        .and_then(|v| v.trim().parse().ok())
        .ok_or_else(|| format!("no callgrind total for {fleet} {path}:\n{err}"))?;
    Ok((total, String::from_utf8_lossy(&o.stdout).into_owned()))
}

fn measure(bin: &Path, fleet: &'static str, n: u64) -> Result<Row, String> {
    let (none, _) = collected(bin, fleet, "none", n)?;
    let per_step = |path: &str| -> Result<(f64, String), String> {
        let (total, out) = collected(bin, fleet, path, n)?;
        Ok((total.saturating_sub(none) as f64 / n as f64, out))
    };
    let (direct, _) = per_step("direct")?;
    let (capi, _) = per_step("capi")?;
    let (fmu, out) = per_step("fmu")?;
    let word = |w: &str| -> Result<u64, String> {
        let mut it = out.split_whitespace();
        it.position(|x| x == w)
            .and_then(|_| it.next()?.parse().ok())
            .ok_or_else(|| format!("instructions {fleet} fmu: no `{w}` in {out:?}"))
    };
    Ok(Row {
        fleet,
        inputs: word("inputs")?,
        commands: word("commands")?,
        direct,
        capi,
        fmu,
    })
}

/// An instruction count, rounded, with commas between groups of three digits.
fn thousands(n: f64) -> String {
    crate::capi::thousands(n.round() as u64)
}

fn table(rows: &[Row]) -> String {
    let mut t = String::new();
    let _ = writeln!(
        t,
        "Measured by `cargo xtask wrappers` (`--check`ed by `cargo xtask test footprint` \
         to ±{:.1} %): `target/release/instructions FLEET PATH N` \
         (`bench/src/bin/instructions.rs`) runs one path N = {} times from the state after \
         1 s of closed loop; each figure is (callgrind total − the `none` run's) / N, in \
         instructions per step on x86-64 (f64).\n",
        TOLERANCE * 100.0,
        FLEETS[0].1
    );
    let _ = writeln!(
        t,
        "| fleet | direct `Controller::step` | `comanip_step` | ratio | FMU period: \
         `fmi2SetReal` states + `fmi2GetReal` commands + `fmi2DoStep` | ratio |\n\
         |---|---|---|---|---|---|"
    );
    for r in rows {
        let _ = writeln!(
            t,
            "| {} ({} inputs, {} commands) | {} | {} | {:.3} | {} | {:.3} |",
            r.fleet,
            r.inputs,
            r.commands,
            thousands(r.direct),
            thousands(r.capi),
            r.capi / r.direct,
            thousands(r.fmu),
            r.fmu / r.direct
        );
    }
    t
}

/// The counts of the committed table's row for `fleet` (direct, C API, FMU).
fn committed_counts(text: &str, fleet: &str) -> Option<[f64; 3]> {
    let body = text.split(BEGIN).nth(1)?.split(END).next()?;
    let row = body
        .lines()
        .find(|l| l.starts_with(&format!("| {fleet} (")))?;
    let cells: Vec<f64> = row
        .split('|')
        .filter_map(|c| c.trim().replace(',', "").parse().ok())
        .collect();
    // Cells: direct, C API, ratio, FMU, ratio.
    match cells[..] {
        [d, c, _, f, _] => Some([d, c, f]),
        _ => None,
    }
}

/// `Ok` when every count of the table in `text` (docs/BENCHMARKS.md) is within
/// [`TOLERANCE`] of the fresh `rows`; else an error with the fresh table.
fn check(text: &str, rows: &[Row], fresh: &str) -> Result<(), String> {
    for r in rows {
        let Some(old) = committed_counts(text, r.fleet) else {
            return Err(format!(
                "docs/BENCHMARKS.md: no {} row between {BEGIN} and {END}: run \
                 `cargo xtask wrappers`; fresh measurement:\n{fresh}",
                r.fleet
            ));
        };
        for (was, now) in old.iter().zip([r.direct, r.capi, r.fmu]) {
            if (was - now).abs() > TOLERANCE * now {
                return Err(format!(
                    "docs/BENCHMARKS.md: the wrapper table is stale ({}: {was} instructions, \
                     now {now:.0}): run `cargo xtask wrappers` and commit the result; fresh \
                     measurement:\n{fresh}",
                    r.fleet
                ));
            }
        }
    }
    Ok(())
}

/// `cargo xtask wrappers [--check]`.
pub fn wrappers(root: &Path, check_only: bool) -> Result<(), String> {
    run(cargo().args([
        "build",
        "--release",
        "-p",
        "comanip-bench",
        "--bin",
        "instructions",
    ]))?;
    let target = std::env::var_os("CARGO_TARGET_DIR")
        .map(PathBuf::from)
        .unwrap_or_else(|| root.join("target"));
    let bin = target.join("release/instructions");
    let rows = FLEETS
        .iter()
        .map(|&(f, n)| measure(&bin, f, n))
        .collect::<Result<Vec<_>, _>>()?;
    let t = table(&rows);
    let path = root.join("docs/BENCHMARKS.md");
    if check_only {
        let text = fs::read_to_string(&path).map_err(|e| format!("{}: {e}", path.display()))?;
        check(&text, &rows, &t)?;
        eprintln!(
            "xtask: {} wrapper table equals a fresh measurement (±{:.1} %)",
            path.display(),
            TOLERANCE * 100.0
        );
        return Ok(());
    }
    crate::capi_robot::write_after(
        &path,
        BEGIN,
        END,
        &t,
        "<!-- bench:end -->",
        "#### Wrappers in instructions (deterministic)",
    )?;
    print!("{t}");
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn check_accepts_the_tolerance_and_no_more() {
        let row = |direct| Row {
            fleet: "paper-4",
            inputs: 28,
            commands: 27,
            direct,
            capi: 18969.0,
            fmu: 21498.0,
        };
        let text = format!("x\n{BEGIN}\n{}{END}\n", table(&[row(18653.0)]));
        assert_eq!(
            committed_counts(&text, "paper-4"),
            Some([18653.0, 18969.0, 21498.0])
        );
        assert_eq!(committed_counts(&text, "paper-2"), None);
        assert!(check(&text, &[row(18653.0)], "").is_ok());
        assert!(check(&text, &[row(18653.0 * (1.0 + TOLERANCE / 2.0))], "").is_ok());
        assert!(check(&text, &[row(18653.0 * (1.0 + 2.0 * TOLERANCE))], "").is_err());
        let other = Row {
            fleet: "paper-2",
            ..row(9089.0)
        };
        assert!(check(&text, &[other], "").is_err());
    }
}
