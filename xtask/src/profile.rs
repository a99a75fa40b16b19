//! `cargo xtask profile-m0 [--check]` (also run by `cargo xtask footprint`): where
//! the Cortex-M0's closed-loop period goes, as a table in `docs/BENCHMARKS.md`.
//!
//! Builds the paper-4 firmware for the micro:bit twice (1 and 3 steps after the
//! initial one), runs each under QEMU with an instruction trace (`-singlestep -d
//! exec,nochain`), attributes every executed address to the ELF symbol that holds
//! it (`llvm-nm -n`) and prints the difference per step: the instructions of one
//! controller step, one plant step and the loop around them, by function and by
//! kind (soft float, memory routines, integer division, the rest), with how often
//! each routine was entered. QEMU's trace of a deterministic program is itself
//! deterministic, so the figures reproduce exactly at the same sources, and
//! `--check` requires the committed table to equal a fresh trace.

use crate::firmware::{fleet_file, nm, Board, Build, M0, M4F};
use std::collections::BTreeMap;
use std::fs;
use std::io::{BufRead, BufReader};
use std::path::Path;

const BEGIN: &str = "<!-- m0-profile:begin -->";
const END: &str = "<!-- m0-profile:end -->";
const HEADING: &str = "### Where the Cortex-M0's period goes";

/// Step counts of the two runs (after the initial step); their difference is
/// `STEPS.1 − STEPS.0` steps.
const STEPS: (u32, u32) = (1, 3);

/// A function symbol: start address (Thumb bit cleared), raw and demangled name.
struct Symbol {
    addr: u32,
    raw: String,
    name: String,
}

/// Per symbol (index into the symbol list): instructions and entries per period.
type PerPeriod = Vec<(usize, u64, u64)>;

/// Per symbol (raw name): instructions executed, and entries (executions of its
/// first address).
type Counts = BTreeMap<String, (u64, u64)>;

/// `llvm-nm -n` of the ELF's text symbols, sorted by address.
fn symbols(elf: &Path) -> Result<Vec<Symbol>, String> {
    let list = |demangle: bool| -> Result<Vec<(u32, String)>, String> {
        let args: &[&str] = match demangle {
            true => &["-n", "--defined-only", "-C"],
            false => &["-n", "--defined-only"],
        };
        Ok(nm(elf, args)?
            .lines()
            .filter_map(|l| {
                let (addr, rest) = l.split_once(' ')?;
                let (kind, name) = rest.split_once(' ')?;
                let code = matches!(kind, "t" | "T" | "W" | "w");
                let a = u32::from_str_radix(addr, 16).ok()?;
                code.then(|| (a & !1, name.to_string()))
            })
            .collect())
    };
    let (raw, demangled) = (list(false)?, list(true)?);
    if raw.len() != demangled.len() {
        return Err("llvm-nm: raw and demangled symbol lists differ".into());
    }
    let mut v: Vec<Symbol> = raw
        .into_iter()
        .zip(demangled)
        .map(|((addr, raw), (_, name))| Symbol { addr, raw, name })
        .collect();
    v.sort_by_key(|s| s.addr);
    Ok(v)
}

/// The symbol holding `pc`: the last one starting at or below it.
fn holder(syms: &[Symbol], pc: u32) -> Option<usize> {
    syms.partition_point(|s| s.addr <= pc).checked_sub(1)
}

/// One traced run: counts per symbol, the symbols, executions per address, the ELF.
struct Traced {
    counts: Counts,
    syms: Vec<Symbol>,
    pcs: BTreeMap<u32, u64>,
    elf: std::path::PathBuf,
}

/// Builds the firmware for `steps`, traces it under QEMU and counts per symbol and
/// per address.
fn counts(root: &Path, board: Board, steps: u32) -> Result<Traced, String> {
    let b = Build {
        board,
        fleet: fleet_file(root, "paper-4")?,
        steps,
    };
    let elf = b.build(root)?;
    let syms = symbols(&elf)?;
    let trace = b
        .target_dir(root)
        .join(format!("profile-{}-{steps}.trace", board.target));
    let mut cmd = b.qemu(&elf);
    cmd.args(["-singlestep", "-d", "exec,nochain", "-D"])
        .arg(&trace)
        .stdout(std::process::Stdio::null());
    eprintln!("xtask: $ {cmd:?}");
    let st = cmd
        .status()
        .map_err(|e| format!("cannot start qemu-system-arm: {e}"))?;
    if !st.success() {
        return Err(format!("traced firmware run failed: {st}"));
    }
    let file = fs::File::open(&trace).map_err(|e| format!("{}: {e}", trace.display()))?;
    let mut c = Counts::new();
    let mut pcs = BTreeMap::new();
    for line in BufReader::new(file).lines() {
        let line = line.map_err(|e| format!("{}: {e}", trace.display()))?;
        // `Trace 0: 0xHOST [FLAGS/PC/…] symbol`
        let pc = line
            .split_once('[')
            .and_then(|(_, r)| r.split('/').nth(1))
            .and_then(|p| u32::from_str_radix(p, 16).ok());
        let Some(pc) = pc else { continue };
        *pcs.entry(pc).or_default() += 1;
        if let Some(s) = holder(&syms, pc).and_then(|i| syms.get(i)) {
            let e = c.entry(s.raw.clone()).or_default();
            e.0 += 1;
            e.1 += u64::from(s.addr == pc);
        }
    }
    let _ = fs::remove_file(&trace);
    // kept per step count: the two runs' ELFs differ
    let kept = b
        .target_dir(root)
        .join(format!("profile-{}-{steps}.elf", board.target));
    fs::copy(&elf, &kept).map_err(|e| format!("{}: {e}", kept.display()))?;
    Ok(Traced {
        counts: c,
        syms,
        pcs,
        elf: kept,
    })
}

/// The kind of a routine, from its name. `__aeabi_lmul` (64-bit multiply) and
/// `__clzsi2` (count leading zeros) are the Cortex-M0's helpers of the soft-float
/// multiply and normalisation (it has neither `umull` nor `clz`).
fn kind(s: &Symbol) -> &'static str {
    let r = s.raw.as_str();
    let mem = ["memcpy", "memmove", "memset", "memclr", "memcmp"];
    let idiv = ["idiv", "uidiv", "ldivmod", "divsi3", "modsi3"];
    let float_helper = r == "__aeabi_lmul" || r == "__clzsi2";
    let float = s.name.contains("compiler_builtins::float")
        || r.starts_with("__aeabi_f")
        || r.starts_with("__aeabi_d")
        || r.starts_with("__aeabi_i2f")
        || r.starts_with("__aeabi_ui2f");
    if mem.iter().any(|m| r.contains(m)) {
        "memory (memcpy, memset…)"
    } else if float || float_helper {
        "soft float (compiler_builtins, with its helpers)"
    } else if r.starts_with("__") && idiv.iter().any(|m| r.contains(m)) {
        "integer division"
    } else {
        "the controller, the plant and the loop"
    }
}

/// A legacy-mangled Rust name as `llvm-nm -C` leaves it, made readable: the hash
/// dropped and the `$..$` escapes decoded.
fn tidy(name: &str) -> String {
    let base = match name.rsplit_once("::h") {
        Some((b, h)) if h.len() == 16 && h.chars().all(|c| c.is_ascii_hexdigit()) => b,
        _ => name,
    };
    let mut t = base
        .strip_prefix('_')
        .filter(|r| r.starts_with('$'))
        .unwrap_or(base)
        .to_string();
    for (from, to) in [
        ("$LT$", "<"),
        ("$GT$", ">"),
        ("$u20$", " "),
        ("$C$", ","),
        ("$RF$", "&"),
        ("..", "::"),
    ] {
        t = t.replace(from, to);
    }
    t
}

/// `cargo xtask profile-m0 [--check]`: writes (or, with `check`, checks) the table.
pub fn profile_m0(root: &Path, check: bool) -> Result<(), String> {
    let a = counts(root, M0, STEPS.0)?;
    let (syms, per_step) = per_period(&a, counts(root, M0, STEPS.1)?);
    let t = table(
        &rows(&syms, &per_step),
        20,
        "`cargo xtask footprint` (`profile-m0` alone)",
        "Cortex-M0",
    );
    let path = root.join("docs").join("BENCHMARKS.md");
    crate::capi_robot::publish(&path, (BEGIN, END), &t, check, HEADING)
}

/// `cargo xtask profile-m4f [N] [--lines]`: the same trace on the Cortex-M4F (mps2-an386),
/// printed with the N (default 40) costliest routines, for optimisation work; no
/// file is written. With `--lines` first the inline-aware tables (`llvm-symbolizer`):
/// the N costliest inlined functions (inclusive) and source lines (exclusive).
pub fn profile_m4f(root: &Path, top: usize, lines: bool) -> Result<(), String> {
    let a = counts(root, M4F, STEPS.0)?;
    let b = counts(root, M4F, STEPS.1)?;
    if lines {
        print!("{}", inlined::tables(&a, &b, top)?);
    }
    let (syms, per_step) = per_period(&a, b);
    let by = "`cargo xtask profile-m4f`";
    print!("{}", table(&rows(&syms, &per_step), top, by, "Cortex-M4F"));
    Ok(())
}

/// The per-period rows with their symbols.
fn rows<'a>(syms: &'a [Symbol], per: &[(usize, u64, u64)]) -> Vec<(&'a Symbol, u64, u64)> {
    per.iter()
        .filter_map(|&(i, ins, ent)| Some((syms.get(i)?, ins, ent)))
        .collect()
}

/// Instructions and entries per closed-loop period and symbol, from the traces `a`
/// and `b` of the two step counts of [`STEPS`].
fn per_period(a: &Traced, b: Traced) -> (Vec<Symbol>, PerPeriod) {
    let by_raw: BTreeMap<&str, usize> = b
        .syms
        .iter()
        .enumerate()
        .map(|(i, s)| (s.raw.as_str(), i))
        .collect();
    let n = u64::from(STEPS.1 - STEPS.0);
    let per_step = b
        .counts
        .iter()
        .filter_map(|(raw, &(ins, ent))| {
            let (ia, ea) = a.counts.get(raw).copied().unwrap_or_default();
            let i = *by_raw.get(raw.as_str())?;
            Some((i, ins.saturating_sub(ia) / n, ent.saturating_sub(ea) / n))
        })
        .filter(|r| r.1 > 0)
        .collect();
    (b.syms, per_step)
}

/// The markdown of the profile: totals by kind, then the `top` costliest routines.
fn table(per_step: &[(&Symbol, u64, u64)], top_n: usize, by: &str, board: &str) -> String {
    use std::fmt::Write as _;
    let total: u64 = per_step.iter().map(|r| r.1).sum();
    let mut kinds: BTreeMap<&str, (u64, u64)> = BTreeMap::new();
    for &(s, ins, ent) in per_step {
        let k = kinds.entry(kind(s)).or_default();
        k.0 += ins;
        k.1 += ent;
    }
    let mut t = String::new();
    let _ = writeln!(
        t,
        "Measured by {by}: the paper-4 firmware of \
         the table above on the {board}, built for a {}- and a {}-step run, each traced by \
         QEMU (`-singlestep -d exec,nochain`); every executed address is attributed to its ELF \
         symbol (`llvm-nm`), and the difference of the two runs per closed-loop period \
         (controller step, plant step, the loop's hash and timing) is {total} instructions. \
         Entries: executions of a routine's first instruction.\n",
        STEPS.0 + 1,
        STEPS.1 + 1
    );
    let _ = writeln!(
        t,
        "| kind | instructions / period | share | entries / period |"
    );
    let _ = writeln!(t, "|---|---|---|---|");
    for (k, (ins, ent)) in &kinds {
        let share = 100.0 * *ins as f64 / total.max(1) as f64;
        let _ = writeln!(t, "| {k} | {ins} | {share:.1} % | {ent} |");
    }
    let mut top = per_step.to_vec();
    top.sort_by_key(|r| (std::cmp::Reverse(r.1), r.0.raw.clone()));
    let _ = writeln!(
        t,
        "\n| routine | kind | instructions / period | entries / period | per entry |"
    );
    let _ = writeln!(t, "|---|---|---|---|---|");
    for &(s, ins, ent) in top.iter().take(top_n) {
        let per = ins.checked_div(ent).unwrap_or(ins);
        let _ = writeln!(
            t,
            "| `{}` | {} | {ins} | {ent} | {per} |",
            tidy(&s.name),
            kind(s)
        );
    }
    t
}

/// Attribution to inlined functions and source lines (`llvm-symbolizer --inlining`
/// on the traced ELFs' debug information): what the per-symbol table cannot show
/// when LTO has inlined the whole step into a few symbols.
mod inlined {
    use super::{Traced, STEPS};
    use std::collections::BTreeMap;
    use std::fmt::Write as _;
    use std::io::Write as _;
    use std::process::{Command, Stdio};

    /// Instructions per inlined function or per source line.
    type ByName = BTreeMap<String, i64>;

    /// Each traced address's execution count and inline chain, innermost first, as
    /// (function, file:line:column).
    type Chains = Vec<(u64, Vec<(String, String)>)>;

    fn chains(t: &Traced) -> Result<Chains, String> {
        let mut child = Command::new("llvm-symbolizer")
            .args(["--inlining", "--functions=short", "-C", "--obj"])
            .arg(&t.elf)
            .stdin(Stdio::piped())
            .stdout(Stdio::piped())
            .spawn()
            .map_err(|e| format!("llvm-symbolizer (Debian package llvm): {e}"))?;
        let input: String = t.pcs.keys().map(|a| format!("{a:#x}\n")).collect();
        child
            .stdin
            .take()
            .ok_or("llvm-symbolizer: no stdin")?
            .write_all(input.as_bytes())
            .map_err(|e| e.to_string())?;
        let out = child.wait_with_output().map_err(|e| e.to_string())?;
        let text = String::from_utf8_lossy(&out.stdout).into_owned();
        let blocks: Vec<&str> = text.trim_end().split("\n\n").collect();
        if blocks.len() != t.pcs.len() {
            return Err("llvm-symbolizer: one answer per address expected".into());
        }
        Ok(t.pcs
            .values()
            .zip(blocks)
            .map(|(&n, b)| {
                let l: Vec<&str> = b.lines().collect();
                let frames = l
                    .chunks(2)
                    .filter_map(|c| {
                        let file = c.get(1)?.rsplit('/').next()?;
                        Some((c.first()?.to_string(), file.to_string()))
                    })
                    .collect();
                (n, frames)
            })
            .collect())
    }

    /// Inclusive counts per function of the inline chains (each function once per
    /// address) and exclusive counts per source line of the innermost function.
    fn by_name(t: &Traced) -> Result<(ByName, ByName), String> {
        let (mut incl, mut excl) = (ByName::new(), ByName::new());
        for (n, frames) in chains(t)? {
            let n = i64::try_from(n).unwrap_or(i64::MAX);
            if let Some((f, line)) = frames.first() {
                *excl.entry(format!("`{f}` {line}")).or_default() += n;
            }
            let mut seen: Vec<&str> = Vec::new();
            for (f, _) in &frames {
                if !seen.contains(&f.as_str()) {
                    seen.push(f);
                    *incl.entry(format!("`{f}`")).or_default() += n;
                }
            }
        }
        Ok((incl, excl))
    }

    /// The two tables, the `top` largest rows each, per period (the difference of
    /// the runs `a` and `b` divided by their step difference).
    pub(super) fn tables(a: &Traced, b: &Traced, top: usize) -> Result<String, String> {
        let ((ia, ea), (ib, eb)) = (by_name(a)?, by_name(b)?);
        let n = i64::from(STEPS.1 - STEPS.0);
        let mut t = String::new();
        for (title, x, y) in [
            ("inlined function (inclusive)", &ia, &ib),
            (
                "source line of the innermost function (exclusive)",
                &ea,
                &eb,
            ),
        ] {
            let mut rows: Vec<(i64, &String)> = y
                .iter()
                .map(|(k, v)| ((v - x.get(k).copied().unwrap_or(0)) / n, k))
                .filter(|r| r.0 > 0)
                .collect();
            rows.sort_by(|p, q| q.0.cmp(&p.0).then(p.1.cmp(q.1)));
            let _ = writeln!(t, "\n| {title} | instructions / period |\n|---|---|");
            for (v, k) in rows.iter().take(top) {
                let _ = writeln!(t, "| {k} | {v} |");
            }
        }
        Ok(t)
    }
}
