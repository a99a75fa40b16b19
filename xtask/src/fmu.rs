//! `cargo xtask fmu|test|bless` for the FMI 2.0 FMUs (issue 3).
//!
//! - [`package`]: builds `comanip-fmu` (release) and writes `controller.fmu` and
//!   `plant.fmu` for a fleet file: `modelDescription.xml` generated from the
//!   models' variable tables, the one shared library as
//!   `binaries/<platform>/{controller,plant}.so`, the fleet as `resources/fleet.toml`.
//! - [`test`]: packages the four reference fleets into `target/fmu-test/<fleet>/`,
//!   writes the native closed loop of each (`native.csv`), generates the C
//!   declarations of the exports with cbindgen (`abi/comanip_fmu.h`), creates
//!   `.venv` (tests/requirements.txt, python/comanip_sweep/requirements.txt) when
//!   missing and runs pytest on `tests/`.
//! - [`bless`]: the same, then regenerates `tests/baselines/` and prints the changes.

use std::path::{Path, PathBuf};
use std::process::Command;

/// The reference fleets (SPEC §8), in `examples/fleets/`.
pub const FLEETS: [&str; 4] = ["paper-2", "paper-3", "paper-4", "dual-arm"];

/// Duration of the native reference loop written for the tests, s.
const NATIVE_DURATION: f64 = 30.0;

fn target_dir(root: &Path) -> PathBuf {
    std::env::var_os("CARGO_TARGET_DIR")
        .map(PathBuf::from)
        .unwrap_or_else(|| root.join("target"))
}

fn platform_dir() -> &'static str {
    match (std::env::consts::OS, std::env::consts::ARCH) {
        ("linux", "x86") => "linux32",
        ("linux", _) => "linux64",
        ("macos", _) => "darwin64",
        ("windows", "x86") => "win32",
        ("windows", _) => "win64",
        _ => "linux64",
    }
}

/// Builds the shared library (release) and returns its path.
fn build_library(root: &Path) -> Result<PathBuf, String> {
    let cargo = std::env::var("CARGO").unwrap_or_else(|_| "cargo".into());
    crate::run(Command::new(cargo).current_dir(root).args([
        "build",
        "--release",
        "-p",
        "comanip-fmu",
        "--lib",
    ]))?;
    let name = format!(
        "{}comanip_fmu{}",
        std::env::consts::DLL_PREFIX,
        std::env::consts::DLL_SUFFIX
    );
    let so = target_dir(root).join("release").join(name);
    if so.is_file() {
        Ok(so)
    } else {
        Err(format!("{} not built", so.display()))
    }
}

/// Writes `out/controller.fmu` and `out/plant.fmu` for `fleet`.
pub fn package(fleet: &Path, out: &Path) -> Result<(), String> {
    let so = build_library(&crate::root())?;
    package_with(&so, fleet, out)
}

fn package_with(so: &Path, fleet: &Path, out: &Path) -> Result<(), String> {
    let text = std::fs::read_to_string(fleet)
        .map_err(|e| format!("cannot read {}: {e}", fleet.display()))?;
    let parsed = comanip_fleet::parse(&text).map_err(|e| format!("{}: {e}", fleet.display()))?;
    for w in &parsed.warnings {
        eprintln!("warning: {}: {w}", fleet.display());
    }
    let binary = std::fs::read(so).map_err(|e| format!("cannot read {}: {e}", so.display()))?;
    std::fs::create_dir_all(out).map_err(|e| format!("{}: {e}", out.display()))?;
    for kind in [comanip_fmu::Kind::Controller, comanip_fmu::Kind::Plant] {
        let id = kind.identifier();
        let xml = comanip_fmu::model_description(kind, &text)?;
        let ext = std::env::consts::DLL_SUFFIX;
        let entries: Vec<(String, &[u8])> = vec![
            ("modelDescription.xml".into(), xml.as_bytes()),
            (format!("binaries/{}/{id}{ext}", platform_dir()), &binary),
            ("resources/fleet.toml".into(), text.as_bytes()),
        ];
        let path = out.join(format!("{id}.fmu"));
        std::fs::write(&path, zip_stored(&entries))
            .map_err(|e| format!("{}: {e}", path.display()))?;
        println!("wrote {}", path.display());
    }
    Ok(())
}

// ---- a minimal ZIP writer (stored entries, CRC-32; deterministic) ----

fn crc32(data: &[u8]) -> u32 {
    let mut table = [0u32; 256];
    for (i, t) in table.iter_mut().enumerate() {
        let mut c = i as u32;
        for _ in 0..8 {
            c = if c & 1 != 0 {
                0xEDB8_8320 ^ (c >> 1)
            } else {
                c >> 1
            };
        }
        *t = c;
    }
    let mut c = !0u32;
    for &b in data {
        c = table[((c ^ u32::from(b)) & 0xff) as usize] ^ (c >> 8);
    }
    !c
}

fn zip_stored(entries: &[(String, &[u8])]) -> Vec<u8> {
    let mut out = Vec::new();
    let mut central = Vec::new();
    const DOS_DATE: u16 = (2024 - 1980) << 9 | 1 << 5 | 1; // 2024-01-01
    for (name, data) in entries {
        let crc = crc32(data);
        let offset = out.len() as u32;
        let n = name.as_bytes();
        let len = data.len() as u32;
        let put16 = |v: &mut Vec<u8>, x: u16| v.extend_from_slice(&x.to_le_bytes());
        let put32 = |v: &mut Vec<u8>, x: u32| v.extend_from_slice(&x.to_le_bytes());
        // local file header
        put32(&mut out, 0x0403_4b50);
        put16(&mut out, 20); // version needed
        put16(&mut out, 0x0800); // flags: UTF-8 names
        put16(&mut out, 0); // stored
        put16(&mut out, 0); // time
        put16(&mut out, DOS_DATE);
        put32(&mut out, crc);
        put32(&mut out, len);
        put32(&mut out, len);
        put16(&mut out, n.len() as u16);
        put16(&mut out, 0);
        out.extend_from_slice(n);
        out.extend_from_slice(data);
        // central directory entry
        put32(&mut central, 0x0201_4b50);
        put16(&mut central, 0x031e); // made by: Unix, 3.0
        put16(&mut central, 20);
        put16(&mut central, 0x0800);
        put16(&mut central, 0);
        put16(&mut central, 0);
        put16(&mut central, DOS_DATE);
        put32(&mut central, crc);
        put32(&mut central, len);
        put32(&mut central, len);
        put16(&mut central, n.len() as u16);
        put16(&mut central, 0); // extra
        put16(&mut central, 0); // comment
        put16(&mut central, 0); // disk
        put16(&mut central, 0); // internal attrs
        put32(&mut central, 0o100644 << 16); // external attrs: -rw-r--r--
        put32(&mut central, offset);
        central.extend_from_slice(n);
    }
    let cd_offset = out.len() as u32;
    let cd_len = central.len() as u32;
    out.extend_from_slice(&central);
    out.extend_from_slice(&0x0605_4b50u32.to_le_bytes());
    out.extend_from_slice(&[0, 0, 0, 0]);
    out.extend_from_slice(&(entries.len() as u16).to_le_bytes());
    out.extend_from_slice(&(entries.len() as u16).to_le_bytes());
    out.extend_from_slice(&cd_len.to_le_bytes());
    out.extend_from_slice(&cd_offset.to_le_bytes());
    out.extend_from_slice(&[0, 0]);
    out
}

// ---- test support ----

/// Native closed loop of a fleet as CSV with the FMU variable names.
fn native_csv(fleet_path: &Path, out: &Path) -> Result<(), String> {
    let fleet = comanip_fleet::load(fleet_path).map_err(|e| e.to_string())?;
    let samples = comanip_fleet::simulate(&fleet, fleet.step, NATIVE_DURATION)
        .map_err(|e| format!("{}: {e}", fleet_path.display()))?;
    let file = std::fs::File::create(out).map_err(|e| format!("{}: {e}", out.display()))?;
    comanip_fleet::write_csv(&fleet.config, &samples, std::io::BufWriter::new(file))
        .map_err(|e| format!("{}: {e}", out.display()))
}

/// C declarations of the exports, generated by cbindgen from `fmu/src`.
fn abi_header(root: &Path, out: &Path) -> Result<(), String> {
    let mut cfg = cbindgen::Config {
        language: cbindgen::Language::C,
        include_guard: Some("COMANIP_FMU_EXPORTS_H".into()),
        autogen_warning: Some(
            "/* Generated by cbindgen from fmu/src (cargo xtask test). */".into(),
        ),
        ..Default::default()
    };
    // The callback struct is the standard's: use its name and definition.
    cfg.export.rename.insert(
        "Fmi2CallbackFunctions".into(),
        "fmi2CallbackFunctions".into(),
    );
    cfg.export.exclude = vec![
        "Fmi2CallbackFunctions".into(),
        "Fmi2CallbackLogger".into(),
        "dladdr".into(),
        "DlInfo".into(),
    ];
    cfg.usize_is_size_t = true;
    cfg.export.item_types = vec![cbindgen::ItemType::Functions, cbindgen::ItemType::Typedefs];
    cfg.no_includes = true;
    cfg.sys_includes = vec!["stddef.h".into()];
    cbindgen::Builder::new()
        .with_crate(root.join("fmu"))
        .with_config(cfg)
        .generate()
        .map_err(|e| format!("cbindgen: {e}"))?
        .write_to_file(out);
    Ok(())
}

/// The requirement files of the project's venv: the test suite's and the sweep package's.
const REQUIREMENTS: [&str; 2] = [
    "tests/requirements.txt",
    "python/comanip_sweep/requirements.txt",
];

/// The project's Python (`.venv/bin/python`): creates the venv if missing and
/// (re)installs [`REQUIREMENTS`] whenever they differ from what was last installed
/// (a copy is kept in `.venv/requirements.installed`).
pub(crate) fn venv_python(root: &Path) -> Result<PathBuf, String> {
    let venv = root.join(".venv");
    let py = venv.join("bin").join("python");
    if !py.is_file() {
        crate::run(Command::new("python3").arg("-m").arg("venv").arg(&venv))?;
    }
    let mut wanted = String::new();
    for r in REQUIREMENTS {
        let path = root.join(r);
        wanted +=
            &std::fs::read_to_string(&path).map_err(|e| format!("{}: {e}", path.display()))?;
    }
    let stamp = venv.join("requirements.installed");
    if std::fs::read_to_string(&stamp).ok().as_deref() != Some(wanted.as_str()) {
        let mut pip = Command::new(&py);
        pip.args(["-m", "pip", "install", "-q"]);
        for r in REQUIREMENTS {
            pip.arg("-r").arg(root.join(r));
        }
        crate::run(&mut pip)?;
        std::fs::write(&stamp, &wanted).map_err(|e| format!("{}: {e}", stamp.display()))?;
    }
    Ok(py)
}

/// Packages the reference fleets and writes native results and the ABI header
/// under `target/fmu-test`; returns that directory.
fn prepare(root: &Path) -> Result<PathBuf, String> {
    let so = build_library(root)?;
    let dir = target_dir(root).join("fmu-test");
    for f in FLEETS {
        let fleet = root.join("examples/fleets").join(format!("{f}.toml"));
        let out = dir.join(f);
        package_with(&so, &fleet, &out)?;
        native_csv(&fleet, &out.join("native.csv"))?;
    }
    // Test-only fleets (e.g. the `external` trajectory kind) from tests/fleets/.
    let extra = root.join("tests/fleets");
    let mut names: Vec<PathBuf> = std::fs::read_dir(&extra)
        .map_err(|e| format!("{}: {e}", extra.display()))?
        .filter_map(|e| e.ok().map(|e| e.path()))
        .filter(|p| p.extension().is_some_and(|x| x == "toml"))
        .collect();
    names.sort();
    for fleet in names {
        let stem = fleet.file_stem().map(|s| s.to_string_lossy().into_owned());
        let stem = stem.ok_or_else(|| format!("{}: no file name", fleet.display()))?;
        package_with(&so, &fleet, &dir.join(stem))?;
    }
    std::fs::create_dir_all(dir.join("abi")).map_err(|e| e.to_string())?;
    abi_header(root, &dir.join("abi/comanip_fmu.h"))?;
    Ok(dir)
}

fn pytest(root: &Path, dir: &Path, args: &[&str], bless: bool) -> Result<(), String> {
    let py = venv_python(root)?;
    let mut cmd = Command::new(py);
    cmd.current_dir(root)
        .args(["-m", "pytest", "-q"])
        .args(args)
        .env("COMANIP_FMU_DIR", dir)
        .env("COMANIP_FMU_LIB", build_library(root)?);
    if bless {
        cmd.env("COMANIP_BLESS", "1");
    }
    crate::run(&mut cmd)
}

/// `cargo xtask test` (FMU part): build, package, then pytest on `tests/`.
pub fn test(root: &Path) -> Result<(), String> {
    let dir = prepare(root)?;
    pytest(root, &dir, &["tests"], false)
}

/// `cargo xtask bless`: regenerates `tests/baselines/*.csv` and prints the changes.
pub fn bless(root: &Path) -> Result<(), String> {
    let dir = prepare(root)?;
    pytest(root, &dir, &["-s", "tests/test_fmu_baselines.py"], true)
}
