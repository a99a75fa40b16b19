//! `cargo xtask decentralized [--check]`: `docs/DECENTRALIZED.md` (DESIGN §12.5).
//!
//! Packages the decentralized FMUs of paper-4 and of the limits fleet (linux64) into
//! `target/decentralized/<fleet>/` and runs `python -m comanip_plots.decentral_report
//! table`: the d × p table of paper-4 in the multi-rate fmpy loop and the 2 s
//! coordinator silence (about two minutes). The document carries a stamp of its inputs
//! ([`INPUTS`]); `--check` (in `cargo xtask test lint`) only recomputes that stamp,
//! so a change of an input without regenerating the document fails the lint.

use crate::cross::{self, Platform};
use std::path::Path;

/// The document (relative to the workspace root).
pub const DOC: &str = "docs/DECENTRALIZED.md";

/// The files the document's numbers come from.
pub const INPUTS: [&str; 9] = [
    "examples/fleets/paper-4.toml",
    "examples/fleets/limits.toml",
    "controller-core/src/coordinator.rs",
    "controller-core/src/robot_controller.rs",
    "fmu/src/coordinator.rs",
    "fmu/src/robot.rs",
    "fmu/src/network.rs",
    "python/comanip_plots/decentral.py",
    "python/comanip_plots/decentral_report.py",
];

/// FNV-1a (64 bit) over every input's path and bytes, as 16 hex digits.
pub fn stamp(root: &Path) -> Result<String, String> {
    let mut h = comanip_core::digest::Fnv1a64::new();
    for f in INPUTS {
        let bytes = std::fs::read(root.join(f)).map_err(|e| format!("{f}: {e}"))?;
        for b in f.bytes().chain([0]).chain(bytes) {
            h.byte(b);
        }
    }
    Ok(format!("{:016x}", h.value()))
}

/// The stamp written in the document, if any.
fn written_stamp(text: &str) -> Option<&str> {
    let start = text.find("<!-- inputs: ")? + "<!-- inputs: ".len();
    let end = text.get(start..)?.find(" -->")?;
    text.get(start..start + end)
}

/// Regenerates the document, or with `check` only compares its stamp.
pub fn decentralized(root: &Path, check: bool) -> Result<(), String> {
    let want = stamp(root)?;
    let path = root.join(DOC);
    if check {
        let text = std::fs::read_to_string(&path).map_err(|e| format!("{DOC}: {e}"))?;
        return match written_stamp(&text) {
            Some(s) if s == want => Ok(()),
            _ => Err(format!(
                "{DOC} is stale (its inputs changed): run `cargo xtask decentralized`"
            )),
        };
    }
    let built = cross::build(root, &[Platform::Linux64], false)?;
    let release = crate::fmu::Release::new(root, &built)?;
    let dir = cross::target_dir(root).join("decentralized");
    for name in ["paper-4", "limits"] {
        let fleet = comanip_fleet::reference_fleet_path(root, name);
        crate::fmu::package_with(&release, &fleet, &dir.join(name))?;
    }
    let mut cmd = crate::demo::python(root)?;
    cmd.args(["-m", "comanip_plots.decentral_report", "table", "--fmus"])
        .arg(dir.join("paper-4"))
        .arg("--limits-fmus")
        .arg(dir.join("limits"))
        .arg("--out")
        .arg(&path)
        .args(["--stamp", &want]);
    crate::run(&mut cmd)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn stamp_is_read_back_and_follows_the_inputs() {
        let text = "# x\n\n<!-- inputs: 0123456789abcdef -->\n";
        assert_eq!(written_stamp(text), Some("0123456789abcdef"));
        assert_eq!(written_stamp("no stamp"), None);
        let root = crate::root();
        let a = stamp(&root).unwrap();
        assert_eq!(a.len(), 16);
        assert_eq!(a, stamp(&root).unwrap());
    }
}
