//! `cargo xtask footprint` (`footprint-opt` alone): what the firmware's build
//! settings trade, speed against flash. Builds the paper-4 firmware for the
//! Cortex-M4F at opt-level 2 (the firmware profile's), "s" and "z", each in a target
//! directory of its own (`CARGO_PROFILE_RELEASE_OPT_LEVEL`; fat LTO, one codegen unit,
//! panic = abort as the profile has them; level 2 is the footprint table's own build), runs each under QEMU as the footprint table
//! does, and writes instructions per step, the image's flash and the controller's own
//! code (the text of the `comanip_core` and `nalgebra` functions, `llvm-nm`) into
//! `docs/BENCHMARKS.md`, against the targets of ≤ 10,000 instructions, a
//! 40 KiB image and 24 KiB of controller code (`--check`: the committed table must
//! equal a fresh measurement; QEMU's counts are deterministic).

use crate::firmware::{flash_and_static_ram, fleet_file, nm, Build, M4F};
use std::fmt::Write as _;
use std::path::Path;

const BEGIN: &str = "<!-- firmware-opt:begin -->";
const END: &str = "<!-- firmware-opt:end -->";
const HEADING: &str = "### Speed against flash: the build settings";

/// The levels measured: the firmware profile's, then the two that optimise for size.
const LEVELS: [&str; 3] = ["2", "s", "z"];
/// Steps after the initial one (as the footprint table's paper-4 row).
const STEPS: u32 = 6000;
/// The targets the table is read against, B and instructions per step.
const TARGET_INSTRUCTIONS: f64 = 10_000.0;
const TARGET_FLASH: u64 = 40 * 1024;
const TARGET_CODE: u64 = 24 * 1024;

/// One build setting's measurement.
struct Row {
    level: &'static str,
    /// The run's output hash: the same bits at every level.
    hash: u64,
    instr: f64,
    flash: u64,
    code: u64,
}

/// Text bytes of the controller's own functions in `elf`: every function symbol whose
/// demangled name names `comanip_core` or `nalgebra` (what they inline is theirs).
fn controller_code(elf: &Path) -> Result<u64, String> {
    let text = nm(elf, &["--print-size", "--radix=d", "-C", "--defined-only"])?;
    Ok(text
        .lines()
        .filter_map(|l| {
            let mut it = l.splitn(4, ' ');
            let (_addr, size, kind, name) = (it.next()?, it.next()?, it.next()?, it.next()?);
            let function = matches!(kind, "t" | "T" | "w" | "W");
            let own = name.contains("comanip_core") || name.contains("nalgebra");
            (function && own)
                .then(|| size.parse::<u64>().ok())
                .flatten()
        })
        .sum())
}

fn measure(root: &Path, level: &'static str) -> Result<Row, String> {
    let b = Build {
        board: M4F,
        fleet: fleet_file(root, "paper-4")?,
        steps: STEPS,
    };
    // The profile's own level is the footprint table's build (target/firmware).
    let elf = match level {
        "2" => b.build(root)?,
        _ => b.build_at_opt_level(root, level)?,
    };
    let rep = b.run(root, &elf, &format!("opt-{level}-paper-4"))?;
    Ok(Row {
        level,
        hash: rep.hash()?,
        instr: rep.instructions_per_step(M4F.instr_per_tick)?,
        flash: flash_and_static_ram(&elf)?.0,
        code: controller_code(&elf)?,
    })
}

fn table(rows: &[Row]) -> String {
    let mut t = String::new();
    let _ = writeln!(
        t,
        "Measured by `cargo xtask footprint` (`footprint-opt` alone): the paper-4 firmware on \
         the {} as the table above builds and runs it ({STEPS} steps), at each opt-level of \
         the release profile (`CARGO_PROFILE_RELEASE_OPT_LEVEL`; fat LTO, one codegen unit, \
         panic = abort); every level's run gives the same hash. Controller code: the text of the functions whose names are \
         `comanip_core`'s or `nalgebra`'s (`llvm-nm`).\n",
        M4F.label
    );
    let _ = writeln!(
        t,
        "| opt-level | instructions / controller step | flash (vectors + .text + .rodata + .data), B | controller code, B |\n\
         |---|---|---|---|"
    );
    for r in rows {
        let _ = writeln!(
            t,
            "| {} | {:.0} | {} | {} |",
            r.level, r.instr, r.flash, r.code
        );
    }
    let both = rows
        .iter()
        .filter(|r| {
            r.instr <= TARGET_INSTRUCTIONS && r.flash <= TARGET_FLASH && r.code <= TARGET_CODE
        })
        .map(|r| format!("\"{}\"", r.level))
        .collect::<Vec<_>>();
    let smallest = rows.iter().map(|r| r.flash).min().unwrap_or(0);
    let _ = writeln!(
        t,
        "\nTargets: ≤ {TARGET_INSTRUCTIONS:.0} instructions per step with a ≤ {TARGET_FLASH} B \
         image and ≤ {TARGET_CODE} B of controller code at the same settings: {} (smallest \
         image {smallest} B).",
        if both.is_empty() {
            "no opt-level meets them".to_string()
        } else {
            format!("met at {}", both.join(", "))
        }
    );
    t
}

/// Measures every level and writes (or with `check`, checks) the table.
pub fn opt_levels(root: &Path, check: bool) -> Result<(), String> {
    let rows = LEVELS
        .iter()
        .map(|&l| measure(root, l))
        .collect::<Result<Vec<_>, _>>()?;
    // The build settings change the code, never the arithmetic: every level's run
    // prints the same hash.
    if let Some(r) = rows.iter().find(|r| r.hash != rows[0].hash) {
        return Err(format!(
            "paper-4 firmware at opt-level {} hashes {:016x}, at {} {:016x}",
            r.level, r.hash, rows[0].level, rows[0].hash
        ));
    }
    let t = table(&rows);
    let path = root.join("docs").join("BENCHMARKS.md");
    crate::capi_robot::publish(&path, (BEGIN, END), &t, check, HEADING)
}
