//! The controller on a microcontroller: the `examples/firmware` crate
//! under QEMU, compared bit for bit with the host's f32 run, and its footprint.
//!
//! - [`test()`]: builds the core for the embedded targets, builds the Cortex-M4F
//!   firmware, runs it under QEMU (`mps2-an386`, timeout, output to a file),
//!   checks its hash and final end-effector bits against the host f32 closed loop
//!   (and a shorter Cortex-M0 run's, on the `microbit` board)
//!   and its end-effectors within 1 mm of the host f64 run, and checks that the
//!   release firmware (panic-halt) links no `core::panicking` symbol.
//! - [`footprint`]: flash, RAM, painted stack and instructions per controller
//!   step (QEMU `-icount shift=0` + SysTick) for M = 2, 4, 8 and the limits fleet
//!   on the M4F and paper-4 on the Cortex-M0 (the micro:bit, 16 KiB of RAM, the
//!   only Cortex-M0 board QEMU 7.2 emulates); writes the table into
//!   `docs/BENCHMARKS.md` (`--check`: requires it to equal the measurement).
//!
//! Needs `qemu-system-arm`, the rustup targets `thumbv7em-none-eabihf`,
//! `thumbv7m-none-eabi`, `thumbv6m-none-eabi`, `riscv32imac-unknown-none-elf` and
//! the `llvm-tools` component.

use comanip_core::digest::Fnv1a64;
use comanip_core::{FleetConfig, Output};
use std::collections::BTreeMap;
use std::fmt::Write as _;
use std::fs;
use std::path::{Path, PathBuf};
use std::process::Command;

/// Targets the core must build for.
const CORE_TARGETS: [&str; 4] = [
    "thumbv6m-none-eabi",
    "thumbv7m-none-eabi",
    "riscv32imac-unknown-none-elf",
    "thumbv7em-none-eabihf",
];

/// Budgets for paper-4 on the Cortex-M4F in f32.
const BUDGET_INSTRUCTIONS: f64 = 20_000.0;
const BUDGET_FLASH: u64 = 64 * 1024;
const BUDGET_RAM: u64 = 16 * 1024;

/// Steps after the initial one in `cargo xtask test` (60 s of paper-4).
const TEST_STEPS: u32 = 6000;
/// Steps of the Cortex-M0 run in `cargo xtask test` (as its footprint row).
const M0_TEST_STEPS: u32 = 600;
/// Steps of the scaling rows (the generated fleets gen-M of the host benchmarks).
const SCALING_STEPS: u32 = 600;
/// QEMU wall-clock limit per run, s.
const QEMU_TIMEOUT: &str = "300";

const BEGIN: &str = "<!-- footprint:begin -->";
const END: &str = "<!-- footprint:end -->";

/// A QEMU board: machine, CPU, rustup target.
#[derive(Clone, Copy)]
pub(crate) struct Board {
    pub(crate) label: &'static str,
    machine: &'static str,
    cpu: &'static str,
    pub(crate) target: &'static str,
    /// Instructions per SysTick tick under `-icount shift=0` (1 ns each): 40 at the
    /// MPS2 boards' 25 MHz, 62.5 at the micro:bit's 16 MHz.
    pub(crate) instr_per_tick: f64,
}

pub(crate) const M4F: Board = Board {
    label: "Cortex-M4F (mps2-an386)",
    machine: "mps2-an386",
    cpu: "cortex-m4",
    target: "thumbv7em-none-eabihf",
    instr_per_tick: 40.0,
};
pub(crate) const M0: Board = Board {
    label: "Cortex-M0 (microbit)",
    machine: "microbit",
    cpu: "cortex-m0",
    target: "thumbv6m-none-eabi",
    instr_per_tick: 62.5,
};

/// One firmware build: board, fleet file, step count.
pub(crate) struct Build {
    pub(crate) board: Board,
    pub(crate) fleet: PathBuf,
    pub(crate) steps: u32,
}

impl Build {
    pub(crate) fn target_dir(&self, root: &Path) -> PathBuf {
        root.join("target").join("firmware")
    }
    pub(crate) fn build(&self, root: &Path) -> Result<PathBuf, String> {
        self.build_in(root, &self.target_dir(root), None)
    }
    /// As [`Build::build`] with the release profile's `opt-level` set to `opt_level`
    /// (`CARGO_PROFILE_RELEASE_OPT_LEVEL`), in a target directory of its own.
    pub(crate) fn build_at_opt_level(
        &self,
        root: &Path,
        opt_level: &str,
    ) -> Result<PathBuf, String> {
        let dir = root
            .join("target")
            .join(format!("firmware-opt-{opt_level}"));
        self.build_in(root, &dir, Some(opt_level))
    }
    fn build_in(
        &self,
        root: &Path,
        target_dir: &Path,
        opt_level: Option<&str>,
    ) -> Result<PathBuf, String> {
        let dir = root.join("examples").join("firmware");
        let mut cmd = crate::cargo();
        cmd.args([
            "build",
            "--release",
            "--locked",
            "--target",
            self.board.target,
        ])
        .env("CARGO_TARGET_DIR", target_dir)
        .env("COMANIP_FW_FLEET", &self.fleet)
        .env("COMANIP_FW_STEPS", self.steps.to_string())
        .env_remove("RUSTFLAGS")
        .env_remove("CARGO_ENCODED_RUSTFLAGS")
        .env_remove("CARGO_PROFILE_RELEASE_OPT_LEVEL");
        if let Some(o) = opt_level {
            cmd.env("CARGO_PROFILE_RELEASE_OPT_LEVEL", o);
        }
        crate::run(cmd.current_dir(&dir))?;
        Ok(target_dir
            .join(self.board.target)
            .join("release")
            .join("comanip-firmware"))
    }
    /// QEMU running the ELF on the board (icount, semihosting), under a timeout.
    pub(crate) fn qemu(&self, elf: &Path) -> Command {
        let mut cmd = Command::new("timeout");
        cmd.args([
            QEMU_TIMEOUT,
            "qemu-system-arm",
            "-machine",
            self.board.machine,
            "-cpu",
            self.board.cpu,
            "-nographic",
            "-monitor",
            "none",
            "-serial",
            "none",
            "-semihosting-config",
            "enable=on,target=native",
            "-icount",
            "shift=0",
            "-kernel",
        ])
        .arg(elf)
        .stdin(std::process::Stdio::null());
        cmd
    }
    /// Runs the ELF under QEMU ([`Build::qemu`]), output to a file; parses it.
    pub(crate) fn run(&self, root: &Path, elf: &Path, tag: &str) -> Result<Report, String> {
        let out_path = self.target_dir(root).join(format!("{tag}.out"));
        let out =
            fs::File::create(&out_path).map_err(|e| format!("{}: {e}", out_path.display()))?;
        let mut cmd = self.qemu(elf);
        cmd.stdout(out);
        eprintln!("xtask: $ {cmd:?} > {}", out_path.display());
        let st = cmd.status().map_err(|e| {
            format!("cannot start qemu-system-arm (apt-get install qemu-system-arm): {e}")
        })?;
        let text =
            fs::read_to_string(&out_path).map_err(|e| format!("{}: {e}", out_path.display()))?;
        if !st.success() {
            return Err(format!(
                "firmware {tag} under QEMU failed ({st}; 124 = timeout); output:\n{text}"
            ));
        }
        Report::parse(&text).map_err(|e| format!("{tag}: {e}; output:\n{text}"))
    }
}

/// What the firmware printed.
#[derive(Debug)]
pub(crate) struct Report {
    fields: BTreeMap<String, String>,
    ee: Vec<[u32; 3]>,
}

impl Report {
    fn parse(text: &str) -> Result<Self, String> {
        let mut fields = BTreeMap::new();
        let mut ee = Vec::new();
        for line in text.lines() {
            let mut it = line.split_whitespace();
            let Some(key) = it.next() else { continue };
            if key == "ee" {
                let v: Vec<&str> = it.collect();
                let bits = |s: &str| u32::from_str_radix(s, 16).map_err(|e| format!("{line}: {e}"));
                if v.len() != 4 {
                    return Err(format!("bad line {line:?}"));
                }
                ee.push([bits(v[1])?, bits(v[2])?, bits(v[3])?]);
            } else {
                fields.insert(key.to_string(), it.collect::<Vec<_>>().join(" "));
            }
        }
        if fields.get("status").map(String::as_str) != Some("ok") {
            return Err("firmware status is not ok".into());
        }
        Ok(Report { fields, ee })
    }
    pub(crate) fn num(&self, key: &str) -> Result<u64, String> {
        self.fields
            .get(key)
            .ok_or_else(|| format!("missing {key}"))?
            .parse()
            .map_err(|e| format!("{key}: {e}"))
    }
    pub(crate) fn hash(&self) -> Result<u64, String> {
        let h = self.fields.get("hash").ok_or("missing hash")?;
        u64::from_str_radix(h, 16).map_err(|e| format!("hash: {e}"))
    }
    /// Mean instructions per controller step, baseline (empty timed region) removed.
    pub(crate) fn instructions_per_step(&self, per_tick: f64) -> Result<f64, String> {
        let steps = self.num("steps")? + 1;
        let net = self
            .num("ticks_step")?
            .saturating_sub(self.num("ticks_base")?);
        Ok(net as f64 * per_tick / steps as f64)
    }
    fn plant_per_step(&self, per_tick: f64) -> Result<f64, String> {
        let steps = self.num("steps")?;
        Ok(self.num("ticks_plant")? as f64 * per_tick / steps.max(1) as f64)
    }
}

/// The host's f32 closed loop over the firmware's steps: hash and final ee bits.
fn host_f32(cfg: &FleetConfig<f64>, step: f64, steps: u32) -> Result<(u64, Vec<[u32; 3]>), String> {
    let run = comanip_fleet::simulate_config::<f32>(cfg, step, f64::from(steps) * step)
        .map_err(|e| format!("host f32 run: {e}"))?;
    let m = cfg.n_ee();
    let n = cfg.n_robots;
    let mut h = Fnv1a64::new();
    let mut last: Option<&Output<f32>> = None;
    for (_, _, o) in &run {
        h.output(o, m, n);
        last = Some(o);
    }
    let last = last.ok_or("host f32 run: no samples")?;
    let ee = last
        .ee
        .iter()
        .take(m)
        .map(|p| p.map(f32::to_bits))
        .collect();
    Ok((h.value(), ee))
}

/// Worst end-effector distance between the host's f32 and f64 runs, m.
fn f32_vs_f64(cfg: &FleetConfig<f64>, step: f64, steps: u32) -> Result<f64, String> {
    let d = f64::from(steps) * step;
    let a = comanip_fleet::simulate_config::<f64>(cfg, step, d).map_err(|e| e.to_string())?;
    let b = comanip_fleet::simulate_config::<f32>(cfg, step, d).map_err(|e| e.to_string())?;
    let m = cfg.n_ee();
    let mut worst = 0.0f64;
    for (x, y) in a.iter().zip(&b) {
        for e in 0..m {
            let d2: f64 = (0..3)
                .map(|k| (x.2.ee[e][k] - f64::from(y.2.ee[e][k])).powi(2))
                .sum();
            worst = worst.max(d2.sqrt());
        }
    }
    Ok(worst)
}

/// The rustup `llvm-tools` binary `name` (Debian's LLVM cannot read rustc's objects).
pub(crate) fn llvm_tool(name: &str) -> Result<PathBuf, String> {
    let out = Command::new("rustc")
        .args(["--print", "sysroot"])
        .output()
        .map_err(|e| format!("rustc: {e}"))?;
    let sysroot = String::from_utf8_lossy(&out.stdout).trim().to_string();
    let vv = Command::new("rustc")
        .arg("-vV")
        .output()
        .map_err(|e| format!("rustc: {e}"))?;
    let host = String::from_utf8_lossy(&vv.stdout)
        .lines()
        .find_map(|l| l.strip_prefix("host: ").map(str::to_string))
        .ok_or("rustc -vV: no host")?;
    let p = Path::new(&sysroot)
        .join("lib/rustlib")
        .join(host)
        .join("bin")
        .join(name);
    if p.exists() {
        Ok(p)
    } else {
        Err(format!(
            "{} missing: rustup component add llvm-tools",
            p.display()
        ))
    }
}

/// The symbol list `llvm-nm ARGS ELF` prints (the toolchain's llvm-tools).
pub(crate) fn nm(elf: &Path, args: &[&str]) -> Result<String, String> {
    let nm = llvm_tool("llvm-nm")?;
    let out = Command::new(&nm)
        .args(args)
        .arg(elf)
        .output()
        .map_err(|e| format!("{}: {e}", nm.display()))?;
    if !out.status.success() {
        return Err(format!("llvm-nm failed on {}", elf.display()));
    }
    Ok(String::from_utf8_lossy(&out.stdout).into_owned())
}

/// Fails if the linked ELF contains any `core::panicking` symbol.
fn check_no_panics(elf: &Path) -> Result<(), String> {
    let syms = nm(elf, &["-C"])?;
    let bad: Vec<&str> = syms
        .lines()
        .filter(|l| l.contains("core::panicking"))
        .collect();
    if bad.is_empty() {
        eprintln!("xtask: no core::panicking symbol in {}", elf.display());
        Ok(())
    } else {
        Err(format!(
            "the release firmware links panic machinery:\n{}",
            bad.join("\n")
        ))
    }
}

/// Fails if the ELF holds any schema row's description: validating the
/// configuration on the board reads the rows' rules only (`ParamId::rule`), so the
/// texts, which only the host's tools use, must not be linked.
fn check_no_schema_texts(elf: &Path) -> Result<(), String> {
    let bytes = fs::read(elf).map_err(|e| format!("{}: {e}", elf.display()))?;
    let linked: Vec<&str> = comanip_core::PARAMS
        .iter()
        .map(|p| p.desc)
        .filter(|d| bytes.windows(d.len()).any(|w| w == d.as_bytes()))
        .collect();
    if linked.is_empty() {
        eprintln!("xtask: no schema description in {}", elf.display());
        Ok(())
    } else {
        Err(format!(
            "the firmware links {} schema descriptions, e.g. {:?}",
            linked.len(),
            linked.first().unwrap_or(&"")
        ))
    }
}

/// An ELF's flash (vectors + .text + .rodata + .data) and static RAM (.data + .bss +
/// .uninit), B.
pub(crate) fn flash_and_static_ram(elf: &Path) -> Result<(u64, u64), String> {
    let s = sections(elf)?;
    let g = |k: &str| s.get(k).copied().unwrap_or(0);
    Ok((
        g(".vector_table") + g(".text") + g(".rodata") + g(".data"),
        g(".data") + g(".bss") + g(".uninit"),
    ))
}

/// Section sizes (`llvm-size -A`).
fn sections(elf: &Path) -> Result<BTreeMap<String, u64>, String> {
    let size = llvm_tool("llvm-size")?;
    let out = Command::new(&size)
        .arg("-A")
        .arg(elf)
        .output()
        .map_err(|e| format!("{}: {e}", size.display()))?;
    let mut m = BTreeMap::new();
    for line in String::from_utf8_lossy(&out.stdout).lines() {
        let v: Vec<&str> = line.split_whitespace().collect();
        if let [name, sz, _addr] = v.as_slice() {
            if let Ok(sz) = sz.parse::<u64>() {
                m.insert((*name).to_string(), sz);
            }
        }
    }
    Ok(m)
}

/// The fleet file of `name`: `m8` (examples/firmware/fleets), `gen-M` (the generated
/// fleet of M single-arm robots of the host benchmarks, robust mode, written to
/// `target/firmware/gen-M.toml`), `gen-M-paper` (the same fleet in paper mode), or a
/// reference fleet.
pub(crate) fn fleet_file(root: &Path, name: &str) -> Result<PathBuf, String> {
    if name == "m8" {
        return Ok(root.join("examples/firmware/fleets/m8.toml"));
    }
    let generated = name.strip_prefix("gen-").and_then(|rest| {
        let (m, mode) = match rest.strip_suffix("-paper") {
            Some(m) => (m, "paper"),
            None => (rest, "robust"),
        };
        Some((m.parse::<usize>().ok()?, mode))
    });
    if let Some((m, mode)) = generated {
        let text = comanip_fleet::generated::generated_fleet_toml(m, false, mode);
        let dir = root.join("target").join("firmware");
        fs::create_dir_all(&dir).map_err(|e| format!("{}: {e}", dir.display()))?;
        let p = dir.join(format!("{name}.toml"));
        // rewritten only when it changes, so that the firmware is not rebuilt for nothing
        if fs::read_to_string(&p).ok().as_deref() != Some(text.as_str()) {
            fs::write(&p, text).map_err(|e| format!("{}: {e}", p.display()))?;
        }
        return Ok(p);
    }
    Ok(comanip_fleet::reference_fleet_path(&crate::root(), name))
}

/// `cargo xtask test`'s firmware part.
pub fn test(root: &Path) -> Result<(), String> {
    for t in CORE_TARGETS {
        let mut cmd = crate::cargo();
        cmd.args(["build", "--release", "-p", "comanip-core", "--target", t])
            .env("CARGO_TARGET_DIR", root.join("target").join("embedded"));
        crate::run(cmd.current_dir(root))?;
    }
    let fleet_path = fleet_file(root, "paper-4")?;
    let fleet = comanip_fleet::load(&fleet_path).map_err(|e| e.to_string())?;
    // the M4F (FPU) and the Cortex-M0 (soft float) compute the host's f32 bits
    for (board, steps, tag) in [
        (M4F, TEST_STEPS, "test-paper-4"),
        (M0, M0_TEST_STEPS, "test-paper-4-m0"),
    ] {
        let elf = bit_identical(root, board, &fleet_path, steps, tag)?;
        // the 10 ms period's step time is one f32 division (the build script's check)
        if links_double_multiply(&elf)? {
            return Err(format!(
                "{}: the paper-4 firmware links __aeabi_dmul: its step time took the \
                 host's f64 formula instead of the checked f32 division",
                board.label
            ));
        }
    }
    // A 3 ms period is not 1/n s in f32: the build script keeps the host's f64 formula
    // for the step time, and the run is the host's bits all the same.
    let text =
        fs::read_to_string(&fleet_path).map_err(|e| format!("{}: {e}", fleet_path.display()))?;
    let text_3ms = text.replacen("\nstep = 0.01\n", "\nstep = 0.003\n", 1);
    if text_3ms == text {
        return Err(format!(
            "{}: no `step = 0.01` line to change",
            fleet_path.display()
        ));
    }
    let path_3ms = root
        .join("target")
        .join("firmware")
        .join("paper-4-3ms.toml");
    fs::create_dir_all(root.join("target").join("firmware")).map_err(|e| e.to_string())?;
    fs::write(&path_3ms, text_3ms).map_err(|e| format!("{}: {e}", path_3ms.display()))?;
    let elf = bit_identical(root, M4F, &path_3ms, TEST_STEPS, "test-paper-4-3ms")?;
    if !links_double_multiply(&elf)? {
        return Err(
            "the 3 ms paper-4 firmware does not link __aeabi_dmul: its step time \
                    did not take the host's f64 formula"
                .into(),
        );
    }
    let worst = f32_vs_f64(&fleet.config, fleet.step(), TEST_STEPS)?;
    if worst.is_nan() || worst >= 1e-3 {
        return Err(format!(
            "f32 (firmware = host) vs f64 end-effectors: {worst:e} m > 1 mm"
        ));
    }
    eprintln!("xtask: firmware f32 vs host f64 end-effectors: worst {worst:.2e} m (< 1 mm)");
    Ok(())
}

/// Builds the firmware for `board` with the fleet file `fleet_path` and `steps` steps,
/// checks that it links no panic machinery and no schema text, runs it under QEMU, and
/// compares what it printed with the host's f32 closed loop: steps, end-effectors,
/// the hash of every step and the final end-effectors, bit for bit. Returns the ELF.
fn bit_identical(
    root: &Path,
    board: Board,
    fleet_path: &Path,
    steps: u32,
    tag: &str,
) -> Result<PathBuf, String> {
    let fleet = comanip_fleet::load(fleet_path).map_err(|e| e.to_string())?;
    let b = Build {
        board,
        fleet: fleet_path.to_path_buf(),
        steps,
    };
    let elf = b.build(root)?;
    check_no_panics(&elf)?;
    check_no_schema_texts(&elf)?;
    let rep = b.run(root, &elf, tag)?;
    // the firmware's own decimal printing, read back against what it was built with
    let (fw_steps, fw_m) = (rep.num("steps")?, rep.num("m")?);
    if fw_steps != u64::from(steps) || fw_m != fleet.config.n_ee() as u64 {
        return Err(format!(
            "{} firmware printed steps {fw_steps}, m {fw_m}; built with {steps}, {}",
            board.label,
            fleet.config.n_ee()
        ));
    }
    let (hash, ee) = host_f32(&fleet.config, fleet.step(), steps)?;
    let fw_hash = rep.hash()?;
    if fw_hash != hash || rep.ee != ee {
        return Err(format!(
            "{} firmware ({tag}) and host f32 runs differ: hash {fw_hash:016x} vs \
             {hash:016x}, final ee {:x?} vs {ee:x?}",
            board.label, rep.ee
        ));
    }
    eprintln!(
        "xtask: {} firmware f32 run ({tag}) bit-identical to the host's ({} steps, hash \
         {hash:016x})",
        board.label,
        steps + 1
    );
    Ok(elf)
}

/// Whether the ELF links the soft-float double multiply (`__aeabi_dmul`).
fn links_double_multiply(elf: &Path) -> Result<bool, String> {
    Ok(nm(elf, &[])?
        .lines()
        .any(|l| l.split_whitespace().last() == Some("__aeabi_dmul")))
}

/// One row of the footprint table.
struct Row {
    board: &'static str,
    fleet: String,
    m: u64,
    instr: f64,
    plant: f64,
    flash: u64,
    stat: u64,
    stack: u64,
}

/// `cargo xtask footprint [--check]`: measures and writes the table into
/// docs/BENCHMARKS.md; with `check`, requires the committed table to equal the
/// fresh measurement instead (QEMU's instruction counts are deterministic).
pub fn footprint(root: &Path, check: bool) -> Result<(), String> {
    let cases: [(Board, &str, u32); 10] = [
        (M4F, "paper-2", 6000),
        (M4F, "paper-4", 6000),
        (M4F, "limits", 6000),
        (M4F, "m8", 6000),
        (M0, "paper-4", M0_TEST_STEPS),
        (M4F, "gen-2", SCALING_STEPS),
        (M4F, "gen-4", SCALING_STEPS),
        (M4F, "gen-8", SCALING_STEPS),
        (M4F, "gen-16", SCALING_STEPS),
        (M4F, "gen-4-paper", SCALING_STEPS),
    ];
    let mut rows = Vec::new();
    for (board, name, steps) in cases {
        let b = Build {
            board,
            fleet: fleet_file(root, name)?,
            steps,
        };
        let elf = b.build(root)?;
        let rep = b.run(root, &elf, &format!("footprint-{name}-{}", board.target))?;
        let (flash, stat) = flash_and_static_ram(&elf)?;
        rows.push(Row {
            board: board.label,
            fleet: name.to_string(),
            m: rep.num("m")?,
            instr: rep.instructions_per_step(board.instr_per_tick)?,
            plant: rep.plant_per_step(board.instr_per_tick)?,
            flash,
            stat,
            stack: rep.num("stack")?,
        });
    }
    let mut t = String::new();
    let _ = writeln!(
        t,
        "Measured by `cargo xtask footprint` (release firmware, opt-level 2, fat LTO, f32; \
         QEMU 7.2 `-icount shift=0`, SysTick = 40 instructions/tick on MPS2 and 62.5 on the \
         micro:bit, baseline removed; mean over the run's steps; the Cortex-M0 (soft float) \
         and the scaling rows gen-M (the host benchmarks' generated fleets of M single-arm \
         robots, robust mode; gen-4-paper: gen-4 in paper mode) run 600 steps instead of \
         6000).\n"
    );
    let _ = writeln!(
        t,
        "| board | fleet | M | instructions / controller step | instructions / plant step (RK4) | flash (vectors + .text + .rodata + .data), B | static RAM (.data + .bss), B | worst stack (painted), B | RAM total, B |"
    );
    let _ = writeln!(t, "|---|---|---|---|---|---|---|---|---|");
    for r in &rows {
        let _ = writeln!(
            t,
            "| {} | {} | {} | {:.0} | {:.0} | {} | {} | {} | {} |",
            r.board,
            r.fleet,
            r.m,
            r.instr,
            r.plant,
            r.flash,
            r.stat,
            r.stack,
            r.stat + r.stack
        );
    }
    let p4 = rows
        .iter()
        .find(|r| r.fleet == "paper-4" && r.board == M4F.label)
        .ok_or("no paper-4 M4F row")?;
    let _ = writeln!(t, "\n{}", budget_line(p4));
    let benchmarks = root.join("docs").join("BENCHMARKS.md");
    if check {
        check_section(&benchmarks, BEGIN, END, &t)
    } else {
        write_section(&benchmarks, &t)?;
        print!("{t}");
        Ok(())
    }
}

/// The paper-4 budgets and which of them the measurement meets. They are targets
/// of the benchmark, stated in the table, not a test: `--check` fails only when the
/// table is stale.
fn budget_line(p4: &Row) -> String {
    let verdict = |ok: bool| if ok { "met" } else { "**over**" };
    let ram = p4.stat + p4.stack;
    format!(
        "Budgets (paper-4, Cortex-M4F): ≤ {BUDGET_INSTRUCTIONS:.0} instructions / step ({}: {:.0}), \
         flash ≤ {BUDGET_FLASH} B ({}: {} B), RAM (static + stack) ≤ {BUDGET_RAM} B ({}: {ram} B).",
        verdict(p4.instr <= BUDGET_INSTRUCTIONS),
        p4.instr,
        verdict(p4.flash <= BUDGET_FLASH),
        p4.flash,
        verdict(ram <= BUDGET_RAM),
    )
}

/// `Ok` when the text between `begin` and `end` in `path` is `body`; else an error
/// with the fresh measurement.
pub fn check_section(path: &Path, begin: &str, end: &str, body: &str) -> Result<(), String> {
    let committed = fs::read_to_string(path).unwrap_or_default();
    let found = committed
        .split(begin)
        .nth(1)
        .and_then(|s| s.split(end).next())
        .map(|s| s.strip_prefix('\n').unwrap_or(s));
    if found != Some(body) {
        return Err(format!(
            "{} section {begin} is stale: run `cargo xtask footprint` and commit the result; \
             fresh measurement:\n{body}",
            path.display()
        ));
    }
    eprintln!(
        "xtask: {} section {begin} equals a fresh measurement",
        path.display()
    );
    Ok(())
}

/// Replaces the text between the footprint markers (appending them if absent).
fn write_section(path: &Path, body: &str) -> Result<(), String> {
    let old = fs::read_to_string(path).unwrap_or_else(|_| "# Benchmarks\n".to_string());
    let block = format!("{BEGIN}\n{body}{END}");
    let new = match (old.find(BEGIN), old.find(END)) {
        (Some(a), Some(b)) if a < b => format!("{}{block}{}", &old[..a], &old[b + END.len()..]),
        _ => format!("{}\n## Firmware footprint\n\n{block}\n", old.trim_end()),
    };
    fs::write(path, new).map_err(|e| format!("{}: {e}", path.display()))
}
