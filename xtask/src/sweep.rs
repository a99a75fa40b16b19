//! `cargo xtask sweep FILE [--scheduler ADDR] [--workers N] [--out DIR] [--replay ID [--csv F]] [-- ARGS…]`
//!
//! Runs the sweep file FILE (`python/comanip_sweep/`, Dask): packages the FMUs of the
//! fleet the sweep names into `DIR/fmus/`, then `python -m comanip_sweep run FILE
//! --fmus DIR/fmus --out DIR` on a local cluster of N worker processes (default 2) or
//! on the Dask scheduler at ADDR. DIR defaults to `out/sweeps/<FILE stem>`; a rerun
//! into the same DIR runs only the missing runs. `--replay ID` reruns run ID of DIR in
//! this process instead (and `--csv F` writes its trajectory). ARGS after `--` go to
//! `comanip_sweep run` unchanged (`--limit N`, `--retry-failed`, `--dry-run`, …).

use std::path::{Path, PathBuf};

/// What `cargo xtask sweep` was asked.
#[derive(Default)]
struct Args {
    file: Option<PathBuf>,
    out: Option<PathBuf>,
    scheduler: Option<String>,
    workers: Option<String>,
    replay: Option<String>,
    csv: Option<String>,
    rest: Vec<String>,
}

fn parse(args: &[String]) -> Result<Args, String> {
    let mut a = Args::default();
    let mut it = args.iter();
    while let Some(arg) = it.next() {
        let mut value = |name: &str| {
            it.next()
                .cloned()
                .ok_or_else(|| format!("sweep: {name} needs a value"))
        };
        match arg.as_str() {
            "--out" => a.out = Some(value("--out")?.into()),
            "--scheduler" => a.scheduler = Some(value("--scheduler")?),
            "--workers" => a.workers = Some(value("--workers")?),
            "--replay" => a.replay = Some(value("--replay")?),
            "--csv" => a.csv = Some(value("--csv")?),
            "--" => {
                a.rest = it.by_ref().cloned().collect();
            }
            s if s.starts_with("--") => return Err(format!("sweep: unknown option {s}")),
            s if a.file.is_none() => a.file = Some(s.into()),
            s => return Err(format!("sweep: one sweep file only (got {s} too)")),
        }
    }
    Ok(a)
}

/// Runs `python -m comanip_sweep ARGS…` and returns what it printed (error: its stderr).
fn comanip_sweep_output(root: &Path, args: &[&std::ffi::OsStr]) -> Result<String, String> {
    let mut cmd = crate::demo::python(root)?;
    cmd.current_dir(root)
        .args(["-m", "comanip_sweep"])
        .args(args);
    let out = cmd
        .output()
        .map_err(|e| format!("cannot start {cmd:?}: {e}"))?;
    if !out.status.success() {
        return Err(String::from_utf8_lossy(&out.stderr).trim().to_string());
    }
    Ok(String::from_utf8_lossy(&out.stdout).into_owned())
}

/// The fleet file the sweep names, as `comanip_sweep fleet` resolves it.
fn fleet_of(root: &Path, file: &Path) -> Result<PathBuf, String> {
    let out = comanip_sweep_output(root, &["fleet".as_ref(), file.as_os_str()])?;
    Ok(PathBuf::from(out.trim()))
}

/// The report of the sweep in `out` as a markdown section (`comanip_sweep doc`): its
/// figures are copied to `images` as `<prefix>-<figure>.png`; `replay` is the command
/// the worst-run table gives for replaying a run id.
pub fn doc_section(
    root: &Path,
    out: &Path,
    images: &Path,
    prefix: &str,
    replay: &str,
) -> Result<String, String> {
    let args: [&std::ffi::OsStr; 8] = [
        "doc".as_ref(),
        out.as_os_str(),
        "--images".as_ref(),
        images.as_os_str(),
        "--prefix".as_ref(),
        prefix.as_ref(),
        "--replay".as_ref(),
        replay.as_ref(),
    ];
    comanip_sweep_output(root, &args)
}

/// `cargo xtask sweep …` (see the module doc).
pub fn sweep(root: &Path, args: &[String]) -> Result<(), String> {
    let a = parse(args)?;
    let file = a
        .file
        .ok_or("sweep: which sweep file? (cargo xtask sweep FILE)")?;
    let file = std::path::absolute(&file).map_err(|e| format!("{}: {e}", file.display()))?;
    let stem = file.file_stem().map(|s| s.to_string_lossy().into_owned());
    let out = match a.out {
        Some(o) => std::path::absolute(&o).map_err(|e| format!("{}: {e}", o.display()))?,
        None => root
            .join("out/sweeps")
            .join(stem.unwrap_or_else(|| "sweep".into())),
    };
    let mut cmd = crate::demo::python(root)?;
    cmd.args(["-m", "comanip_sweep"]);
    if let Some(id) = a.replay {
        cmd.arg("replay").arg(&out).arg(id);
        if let Some(csv) = a.csv {
            cmd.args(["--csv", &csv]);
        }
        return crate::run(&mut cmd);
    }
    let fleet = fleet_of(root, &file)?;
    let fmus = out.join("fmus");
    // The sweep runs on this machine (or a Linux cluster): the linux64 binary suffices.
    crate::fmu::package(&fleet, &fmus, &[crate::cross::Platform::Linux64], false)?;
    cmd.arg("run")
        .arg(&file)
        .arg("--fmus")
        .arg(&fmus)
        .arg("--out")
        .arg(&out);
    if let Some(s) = a.scheduler {
        cmd.args(["--scheduler", &s]);
    }
    if let Some(w) = a.workers {
        cmd.args(["--workers", &w]);
    }
    cmd.args(&a.rest);
    crate::run(&mut cmd)?;
    eprintln!(
        "xtask: sweep results in {}; replay a run with `cargo xtask sweep {} --out {} --replay ID`",
        out.display(),
        file.display(),
        out.display()
    );
    Ok(())
}
