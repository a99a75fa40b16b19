//! `cargo xtask demo`: the reference fleets in the fmpy closed loop of the
//! FMUs, with the paper's figures and a summary.
//!
//! Per fleet: packages `out/<fleet>/{controller,plant}.fmu` ([`crate::fmu::package`]),
//! then `python -m comanip_plots.demo` (in `python/comanip_plots/`, run with the `.venv`
//! of `tests/requirements.txt`) runs them in closed loop and writes
//! `out/<fleet>/trajectory.csv`, `stroboscopic.png`, `position_errors.png`,
//! `shape_errors.png`, `commands.png` and `summary.md`; one fleet (paper-3 when it is
//! run) also gets `animation.gif`. One fleet (paper-4 when it is run) is also run
//! decentralized — coordinator.fmu at 20 Hz, `robot-<i>.fmu` at 100 Hz, network.fmu with
//! 50 ms delay and 10 % loss (DESIGN §12) — into `out/<fleet>/decentralized/` (CSV,
//! figures, summary), with `out/<fleet>/decentralized.png` comparing its formation
//! errors with the centralized run's. Finally `out/summary.md` holds the headline table
//! of all the fleets run.

use std::path::Path;
use std::process::Command;

/// The fleet that gets the animated GIF (when it is among those run).
const GIF_FLEET: &str = "paper-3";

/// The fleet also run decentralized (when it is among those run; else the first), and
/// the network of that run: delay (s) and loss probability (DESIGN §12).
const DECENTRALIZED: (&str, f64, f64) = ("paper-4", 0.05, 0.1);

/// The venv's Python with the project's packages on its path (`python/`: comanip_plots,
/// comanip_sweep) and matplotlib's file backend.
pub(crate) fn python(root: &Path) -> Result<Command, String> {
    let py = crate::fmu::venv_python(root)?;
    let path =
        std::env::join_paths([root.join("python")]).map_err(|e| format!("PYTHONPATH: {e}"))?;
    let mut cmd = Command::new(py);
    cmd.env("PYTHONPATH", path).env("MPLBACKEND", "Agg");
    Ok(cmd)
}

/// The decentralized run of the fleet at `path` next to its centralized one in `dir`:
/// `dir/decentralized/…` and `dir/decentralized.png`.
fn decentralized(
    root: &Path,
    path: &Path,
    dir: &Path,
    duration: Option<f64>,
) -> Result<(), String> {
    let (_, delay, loss) = DECENTRALIZED;
    eprintln!(
        "xtask: demo: decentralized (coordinator 20 Hz, robots 100 Hz, delay {} ms, loss {} %) -> {}",
        delay * 1e3,
        loss * 1e2,
        dir.join("decentralized").display()
    );
    let mut cmd = python(root)?;
    cmd.args(["-m", "comanip_plots.decentral_report", "demo", "--fleet"])
        .arg(path)
        .arg("--fmus")
        .arg(dir)
        .arg("--out")
        .arg(dir)
        .args(["--delay", &delay.to_string(), "--loss", &loss.to_string()]);
    if let Some(d) = duration {
        cmd.args(["--duration", &d.to_string()]);
    }
    crate::run(&mut cmd)
}

/// Runs `fleets` (names of `examples/fleets/<name>.toml`) for their `[simulation]`
/// duration, or `duration` seconds when given; writes `out/<name>/…` and `out/summary.md`.
pub fn demo(root: &Path, fleets: &[&str], duration: Option<f64>) -> Result<(), String> {
    let out_root = root.join("out");
    let gif = if fleets.contains(&GIF_FLEET) {
        GIF_FLEET
    } else {
        fleets.first().copied().unwrap_or(GIF_FLEET)
    };
    let dec = if fleets.contains(&DECENTRALIZED.0) {
        DECENTRALIZED.0
    } else {
        fleets.first().copied().unwrap_or(DECENTRALIZED.0)
    };
    let built = crate::cross::build(root, &crate::cross::PLATFORMS, false)?;
    let release = crate::fmu::Release::new(root, &built)?;
    for (n, name) in fleets.iter().enumerate() {
        let path = comanip_fleet::reference_fleet_path(&crate::root(), name);
        let fleet = comanip_fleet::load(&path).map_err(|e| format!("{}: {e}", path.display()))?;
        let secs = duration.unwrap_or(fleet.duration());
        let dir = out_root.join(name);
        eprintln!(
            "xtask: demo [{}/{}] {name}: {} robots, M = {}, {secs} s at {} s steps \
             (FMU closed loop, fmpy) -> {}",
            n + 1,
            fleets.len(),
            fleet.config.n_robots,
            fleet.config.n_ee(),
            fleet.step(),
            dir.display()
        );
        crate::fmu::package_with(&release, &path, &dir)?;
        let mut cmd = python(root)?;
        cmd.args(["-m", "comanip_plots.demo", "--fleet"])
            .arg(&path)
            .arg("--fmus")
            .arg(&dir)
            .arg("--out")
            .arg(&dir);
        if let Some(d) = duration {
            cmd.args(["--duration", &d.to_string()]);
        }
        if *name == gif {
            cmd.arg("--gif");
        }
        crate::run(&mut cmd)?;
        if *name == dec {
            decentralized(root, &path, &dir, duration)?;
        }
    }
    let mut cmd = python(root)?;
    cmd.args(["-m", "comanip_plots.demo", "--overview"])
        .arg(&out_root)
        .args(fleets);
    crate::run(&mut cmd)?;
    eprintln!(
        "xtask: demo: wrote {}",
        out_root.join("summary.md").display()
    );
    Ok(())
}
