//! `cargo xtask demo`: the reference fleets in the fmpy closed loop of the
//! FMUs, with the paper's figures and a summary.
//!
//! Per fleet: packages `out/<fleet>/{controller,plant}.fmu` ([`crate::fmu::package`]),
//! then `python -m comanip_plots.demo` (in `python/comanip_plots/`, run with the `.venv`
//! of `tests/requirements.txt`) runs them in closed loop and writes
//! `out/<fleet>/trajectory.csv`, `stroboscopic.png`, `position_errors.png`,
//! `shape_errors.png`, `commands.png` and `summary.md`; one fleet (paper-3 when it is
//! run) also gets `animation.gif`. Finally `out/summary.md` holds the headline table
//! of all the fleets run.

use std::path::Path;
use std::process::Command;

/// The fleet that gets the animated GIF (when it is among those run).
const GIF_FLEET: &str = "paper-3";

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

/// Runs `fleets` (names of `examples/fleets/<name>.toml`) for their `[simulation]`
/// duration, or `duration` seconds when given; writes `out/<name>/…` and `out/summary.md`.
pub fn demo(root: &Path, fleets: &[&str], duration: Option<f64>) -> Result<(), String> {
    let out_root = root.join("out");
    let gif = if fleets.contains(&GIF_FLEET) {
        GIF_FLEET
    } else {
        fleets.first().copied().unwrap_or(GIF_FLEET)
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
