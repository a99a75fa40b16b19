//! `cargo xtask bench`: runs the criterion benchmarks of `comanip-bench`,
//! builds its binaries (`arm_jacobian`, the core's arm Jacobian for the Pinocchio
//! cross-check; `ratios`, the interleaved wrapper-overhead harness), then `bench/python/report.py --write`,
//! which times the numpy reference, Pinocchio (C++ and Python) and the fmpy closed
//! loop, and writes the tables into `docs/BENCHMARKS.md` between
//! `<!-- bench:begin -->` and `<!-- bench:end -->` (the rest of the file is kept).
//!
//! Python: `$COMANIP_BENCH_PYTHON`, else `.venv/bin/python`, else `python3`; it needs
//! `tests/requirements.txt`, and `tests/requirements-bench.txt` (Pinocchio) for the
//! Pinocchio rows (without it they say so). The FMUs of `paper-4` come from
//! `$COMANIP_FMU_DIR` or `target/fmu-test` (`cargo xtask test fmu` packages them).
//! Extra arguments are passed to criterion (`cargo xtask bench -- step/`).
use std::path::Path;
use std::process::Command;

/// Runs the benchmarks and the comparisons and writes the tables.
pub fn bench(root: &Path) -> Result<(), String> {
    bench_with(root, &[])
}

/// As [`bench()`], with criterion arguments (a filter, `--quick`, …).
pub fn bench_with(root: &Path, criterion_args: &[String]) -> Result<(), String> {
    let mut c = crate::cargo();
    c.args(["bench", "-p", "comanip-bench", "--bench", "layers", "--"]);
    c.args(criterion_args);
    crate::run(c.current_dir(root))?;
    crate::run(
        crate::cargo()
            .args(["build", "--release", "-p", "comanip-bench", "--bins"])
            .current_dir(root),
    )?;
    let python = std::env::var("COMANIP_BENCH_PYTHON").unwrap_or_else(|_| {
        let venv = root.join(".venv/bin/python");
        if venv.is_file() {
            venv.display().to_string()
        } else {
            "python3".into()
        }
    });
    crate::run(
        Command::new(python)
            .args(["bench/python/report.py", "--write"])
            .current_dir(root),
    )
}
