//! `cargo xtask robustness [--scheduler ADDR] [--workers N]`: `docs/ROBUSTNESS.md`.
//!
//! Two parts:
//! 1. The Monte-Carlo sweep [`SWEEP`] (≥ 1,000 runs of the paper-4 FMU closed loop with
//!    `comanip_sweep` on Dask, a local cluster or the scheduler at ADDR; results in
//!    [`SWEEP_OUT`], resumed when rerun): percentiles 50/95/99/max, its figures copied to
//!    `docs/robustness-*.png`.
//! 2. The deterministic single-run table: every reference fleet (DESIGN §8) under each
//!    perturbation of the study (model errors ±5 %, measurement noise σ = 2 mm / 0.2°, a
//!    one-step delay, actuator rate limits and saturation, a constant velocity
//!    disturbance, and all of them at once) in the native loop. The simulation is
//!    `fleet/tests/robustness/sim.rs`, shared with the tests that guard generous bounds
//!    (`fleet/tests/robustness.rs`).

#[path = "../../fleet/tests/robustness/sim.rs"]
mod sim;

use std::fmt::Write as _;
use std::path::Path;

/// Seeds per randomised scenario (model signs, noise); the table shows the worst.
pub const SEEDS: [u64; 3] = [1, 2, 3];

/// The Monte-Carlo sweep of the document (relative to the workspace root).
pub const SWEEP: &str = "examples/sweeps/paper-4-robustness.toml";

/// Where its results go (relative to the workspace root).
pub const SWEEP_OUT: &str = "out/sweeps/paper-4-robustness";

fn randomised(s: &str) -> bool {
    matches!(s, "model" | "noise" | "all")
}

/// Runs the sweep (`args`: `--scheduler ADDR`, `--workers N`) and the single-run
/// table, and writes `docs/ROBUSTNESS.md` under `root`.
pub fn robustness(root: &Path, args: &[String]) -> Result<(), String> {
    if args.iter().any(|a| a == "--table-only") {
        let section = committed_sweep_section(root)?;
        let rows = table(root)?;
        return write(root, &section, &rows);
    }
    let mut sweep_args: Vec<String> = [root.join(SWEEP), "--out".into(), root.join(SWEEP_OUT)]
        .iter()
        .map(|p| p.display().to_string())
        .collect();
    sweep_args.extend_from_slice(args);
    crate::sweep::sweep(root, &sweep_args)?;
    let section = crate::sweep::doc_section(
        root,
        &root.join(SWEEP_OUT),
        &root.join("docs"),
        "robustness",
        &format!("cargo xtask sweep {SWEEP} --replay"),
    )?;
    let rows = table(root)?;
    write(root, &section, &rows)
}

/// The sweep's section of the committed `docs/ROBUSTNESS.md` (from its `## Sweep`
/// heading to the single-run table's), for `--table-only`: the single-run table is
/// regenerated without rerunning the Monte-Carlo sweep.
fn committed_sweep_section(root: &Path) -> Result<String, String> {
    let path = root.join("docs/ROBUSTNESS.md");
    let text = std::fs::read_to_string(&path).map_err(|e| format!("{}: {e}", path.display()))?;
    let start = text
        .find("\n## Sweep ")
        .ok_or_else(|| format!("{}: no sweep section", path.display()))?;
    let end = text[start..]
        .find("\n## The deterministic single-run table")
        .ok_or_else(|| format!("{}: no single-run table", path.display()))?;
    Ok(text[start + 1..start + end].to_string())
}

/// One row of the single-run table: fleet, scenario, worst result over the seeds.
type Row = (&'static str, &'static str, sim::RunResult);

/// The deterministic single-run table (native loop, every fleet and scenario).
fn table(root: &Path) -> Result<Vec<Row>, String> {
    let mut rows = Vec::new();
    for name in comanip_fleet::REFERENCE_FLEETS {
        let path = comanip_fleet::reference_fleet_path(root, name);
        let fleet = comanip_fleet::load(&path).map_err(|e| format!("{}: {e}", path.display()))?;
        for s in sim::SCENARIOS {
            let p = sim::Perturbation::of(s);
            let seeds: &[u64] = if randomised(s) { &SEEDS } else { &SEEDS[..1] };
            let mut worst: Option<sim::RunResult> = None;
            for &seed in seeds {
                let r = sim::run(&fleet.config, fleet.step(), fleet.duration(), &p, seed);
                worst = Some(match worst {
                    None => r,
                    Some(w) => sim::RunResult {
                        steady_len: w.steady_len.max(r.steady_len),
                        steady_ang: w.steady_ang.max(r.steady_ang),
                        max_len: w.max_len.max(r.max_len),
                        failed_steps: w.failed_steps.max(r.failed_steps),
                    },
                });
            }
            let w = worst.ok_or("no run")?;
            eprintln!(
                "xtask: robustness {name:<9} {s:<12} steady {:.4} m {:.4} rad (max after 10 s {:.4} m, {} failed steps)",
                w.steady_len, w.steady_ang, w.max_len, w.failed_steps
            );
            rows.push((name, s, w));
        }
    }
    Ok(rows)
}

/// What the document holds, and whether the sweep has the model error yet.
fn intro(root: &Path) -> Result<String, String> {
    let path = root.join(SWEEP);
    let text = std::fs::read_to_string(&path).map_err(|e| format!("{}: {e}", path.display()))?;
    let model = text
        .lines()
        .any(|l| l.trim_start().starts_with("\"robot[*].arm[*].links[*]\""));
    let mut md = format!(
        "Generated by `cargo xtask robustness` (`--scheduler ADDR` runs its sweep on a Dask\n\
         cluster, `--workers N` on a local one); do not edit by hand. Two parts:\n\n\
         1. **A Monte-Carlo sweep of paper-4** (`{SWEEP}`): the FMU closed loop\n   \
         (`comanip_sweep`, fmpy on Dask) with every perturbation drawn at once in each run, and\n   \
         percentiles 50/95/99/max over the runs. `cargo xtask sweep {SWEEP}` reruns it alone,\n   \
         `… --replay ID` any single run.\n\
         2. **The deterministic single-run table**, kept as the reproducible reference: every\n   \
         reference fleet, one perturbation at a time, worst of three seeds, in the native loop —\n   \
         including the actuator limits and the velocity disturbance, which the FMU loop cannot\n   \
         apply from its master.\n\n\
         In the sweep, the errors are those of the true formation, computed from the plant's\n\
         end-effectors (`ee[e].*`, the plant's own geometry) — not the controller's belief from\n\
         its noisy, delayed measurements, which is `believed_steady_len`.\n"
    );
    if !model {
        md.push_str(
            "\n**Not in this sweep yet: model error.** The plant FMU does not expose its link\n\
             lengths and mounts as parameters yet, so the ±5 % model error (plant geometry off,\n\
             controller nominal) is only in the single-run table below; the two lines that add\n\
             it are in the sweep file, commented out until the plant has those parameters.\n",
        );
    }
    md.push('\n');
    Ok(md)
}

/// Writes `docs/ROBUSTNESS.md`: the sweep's `section`, then the single-run table.
fn write(root: &Path, section: &str, rows: &[Row]) -> Result<(), String> {
    let mut md = String::new();
    md.push_str("# Robustness of the closed loop\n\n");
    md.push_str(&intro(root)?);
    md.push_str(section);
    md.push_str(
        "\n## The deterministic single-run table\n\n\
         The simulation is `fleet/tests/robustness/sim.rs`; `fleet/tests/robustness.rs` guards\n\
         generous bounds. Each reference fleet (`examples/fleets/`, robust mode, its own Δt and duration: three\n\
         laps) runs in the native closed loop with one perturbation between controller and plant:\n\n\
         | scenario | perturbation |\n|---|---|\n\
         | nominal | none (the loop of `cargo xtask demo`) |\n\
         | model | the controller's link lengths and mount coordinates each off by ±5 % (random signs) |\n\
         | noise | Gaussian measurement noise, σ = 2 mm on x, y and σ = 0.2° on ψ and every joint |\n\
         | delay | the controller sees the state of the previous step (one-step delay) |\n\
         | actuators | rate limits 1 m/s², 2 rad/s², steering 1 rad/s, joints 5 rad/s²; saturation 0.3 m/s, 0.6 rad/s, joints 0.6 rad/s |\n\
         | disturbance | a constant world-frame velocity (0.02, −0.01) m/s added to robot 1's motion |\n\
         | all | all of the above at once |\n\n\
         The error is that of the true state, ζ̃ = ζ_d − f(h_true). *Steady* is the maximum over\n\
         the last lap (60 s) of |ζ̃_i| over the length components (P, d_k; m) and the angle\n\
         components (θ_k, φ_k; rad); *max after 10 s* is the largest length error once the initial\n\
         transient is over. Randomised scenarios (model, noise, all) show the worst of seeds\n",
    );
    let _ = writeln!(
        md,
        "{}. *Failed steps* counts controller steps that returned an error (none expected).\n",
        SEEDS.map(|s| s.to_string()).join(", ")
    );
    md.push_str("| fleet | scenario | steady length error (m) | steady angle error (rad) | max length error after 10 s (m) | failed steps |\n");
    md.push_str("|---|---|---:|---:|---:|---:|\n");
    for (name, s, w) in rows {
        let _ = writeln!(
            md,
            "| {name} | {s} | {:.2e} | {:.2e} | {:.2e} | {} |",
            w.steady_len, w.steady_ang, w.max_len, w.failed_steps
        );
    }
    md.push_str(
        "\nReading the table. No scenario diverges or stops the controller, and every steady error\n\
         is bounded:\n\n\
         - *model*: the largest effect, and one the loop cannot remove: the controller closes the\n  \
         loop on its own forward kinematics, which are off by up to 5 % of an arm's reach (≈ 4 cm\n  \
         for the 0.75 m arms). It converges on the formation it believes in; the true formation is\n  \
         off by about that kinematic error. Only an exteroceptive measurement of the end-effectors\n  \
         (or calibration) removes it.\n\
         - *disturbance*: the laws are saturated proportional ones (K1 tanh(K2 ζ̃), k3 tanh(k4 h̃)),\n  \
         without integral action, so a persistent disturbance leaves a steady offset of the order\n  \
         of |d| divided by the gains (≈ 2 cm for 0.022 m/s with the default gains).\n\
         - *delay*: the error of the true state lags by one step: about the formation's speed × Δt\n  \
         (0.21 m/s × 10 ms ≈ 2 mm).\n\
         - *noise*: a ripple of the order of σ (1–2 mm, 1–2 mrad).\n\
         - *actuators*: the limits only slow the initial transient (max after 10 s); the steady\n  \
         commands of these paths are well inside them.\n",
    );
    let path = root.join("docs/ROBUSTNESS.md");
    std::fs::create_dir_all(root.join("docs")).map_err(|e| e.to_string())?;
    std::fs::write(&path, md).map_err(|e| format!("{}: {e}", path.display()))?;
    eprintln!("xtask: wrote {}", path.display());
    Ok(())
}
