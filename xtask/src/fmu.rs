//! `cargo xtask fmu|test|bless` for the FMI 2.0 FMUs (DESIGN §7).
//!
//! - [`package`]: builds `comanip-fmu` for each platform ([`crate::cross`]) and
//!   writes `controller.fmu`, `plant.fmu` and `closed-loop.ssp` for a fleet file,
//!   and the decentralized `coordinator.fmu`, `robot-<i>.fmu`, `network.fmu`
//!   (DESIGN §12.3): `modelDescription.xml` generated from the models' variable
//!   tables, the libraries as `binaries/<platform>/<identifier>.{so,dll}`, the fleet as
//!   `resources/fleet.toml`, `documentation/index.html` and `model.png`
//!   ([`crate::fmu_doc`]). Deflated, every entry stamped with the build time of
//!   [`crate::stamp`]: the same inputs give byte-identical files.
//! - [`test()`]: packages the reference fleets into `target/fmu-test/<fleet>/`,
//!   writes the native closed loop of each (`native.csv`), generates the C
//!   declarations of the exports with cbindgen (`abi/comanip_fmu.h`), creates
//!   `.venv` (tests/requirements.txt, python/comanip_sweep/requirements.txt) when
//!   missing and runs pytest on `tests/`.
//! - [`bless`]: the same, then regenerates `tests/baselines/` and prints the changes.

use crate::cross::{self, Built, Platform};
use crate::zip::{self, Entry};
use comanip_fmu::Kind;
use std::path::{Path, PathBuf};
use std::process::Command;

/// Duration of the native reference loop written for the tests, s.
const NATIVE_DURATION: f64 = 30.0;

/// What every FMU of one release shares: the libraries and the build time.
pub struct Release {
    /// (platform, library bytes), in `binaries/` order.
    libs: Vec<(Platform, Vec<u8>)>,
    /// Unix time stamped on the ZIP entries and `generationDateAndTime`.
    epoch: i64,
}

impl Release {
    /// Reads the built libraries and takes the build time from [`crate::stamp`].
    pub fn new(root: &Path, built: &[Built]) -> Result<Release, String> {
        let libs = built
            .iter()
            .map(|b| {
                std::fs::read(&b.path)
                    .map(|bytes| (b.platform, bytes))
                    .map_err(|e| format!("cannot read {}: {e}", b.path.display()))
            })
            .collect::<Result<_, _>>()?;
        let epoch = crate::stamp::source_date_epoch(root)?;
        Ok(Release { libs, epoch })
    }
}

/// Writes `out/controller.fmu`, `out/plant.fmu`, `out/closed-loop.ssp` and the
/// decentralized `out/coordinator.fmu`, `out/robot-<i>.fmu`, `out/network.fmu` for
/// `fleet` with binaries for `platforms` (`debug`: keep debug info).
pub fn package(
    fleet: &Path,
    out: &Path,
    platforms: &[Platform],
    debug: bool,
) -> Result<(), String> {
    let root = crate::root();
    let built = cross::build(&root, platforms, debug)?;
    package_with(&Release::new(&root, &built)?, fleet, out)
}

/// The two models of a fleet file, ready to be written.
pub struct Models {
    /// The fleet file's text (`resources/fleet.toml`).
    pub text: String,
    /// The parsed fleet.
    pub fleet: comanip_fleet::Fleet,
    /// (kind, variable table, GUID) of every model ([`Kind::all`]).
    pub models: Vec<(Kind, Vec<comanip_fmu::model::Var>, String)>,
}

impl Models {
    /// Parses `fleet` and builds every model (warnings of the fleet are printed).
    pub fn load(fleet: &Path) -> Result<Models, String> {
        let text = std::fs::read_to_string(fleet)
            .map_err(|e| format!("cannot read {}: {e}", fleet.display()))?;
        let parsed =
            comanip_fleet::parse(&text).map_err(|e| format!("{}: {e}", fleet.display()))?;
        for w in &parsed.warnings {
            eprintln!("warning: {}: {w}", fleet.display());
        }
        let mut models = Vec::new();
        for kind in Kind::all(parsed.config.n_robots) {
            let (m, guid) = comanip_fmu::build(kind, &parsed, &text).map_err(|e| e.to_string())?;
            models.push((kind, m.table().to_vec(), guid));
        }
        Ok(Models {
            text,
            fleet: parsed,
            models,
        })
    }
}

/// Writes the FMUs and the SSP of `fleet` into `out` with the libraries of `rel`.
pub fn package_with(rel: &Release, fleet: &Path, out: &Path) -> Result<(), String> {
    let m = Models::load(fleet)?;
    std::fs::create_dir_all(out).map_err(|e| format!("{}: {e}", out.display()))?;
    let date = crate::stamp::iso8601(rel.epoch);
    let icon = crate::fmu_doc::icon_png(&m.fleet);
    let mut fmus = Vec::new();
    for (kind, _, _) in &m.models {
        let id = kind.identifier();
        let mut entries = vec![
            Entry::deflated(
                "modelDescription.xml",
                comanip_fmu::model_description(*kind, &m.text, Some(&date))?,
            ),
            Entry::deflated("model.png", icon.clone()),
            Entry::deflated(
                "documentation/index.html",
                crate::fmu_doc::index_html(*kind, &m, &date),
            ),
        ];
        for (p, lib) in &rel.libs {
            let name = format!("binaries/{}/{id}{}", p.name(), p.suffix());
            entries.push(Entry::deflated(name, lib.clone()));
        }
        entries.push(Entry::deflated("resources/fleet.toml", m.text.clone()));
        let bytes = zip::zip(&entries, rel.epoch)?;
        let path = out.join(format!("{id}.fmu"));
        std::fs::write(&path, &bytes).map_err(|e| format!("{}: {e}", path.display()))?;
        println!("wrote {} ({} bytes)", path.display(), bytes.len());
        fmus.push((*kind, bytes));
    }
    let ssp = crate::ssp::ssp(&m, &fmus, rel.epoch)?;
    let path = out.join("closed-loop.ssp");
    std::fs::write(&path, ssp).map_err(|e| format!("{}: {e}", path.display()))?;
    println!("wrote {}", path.display());
    Ok(())
}

// ---- test support ----

/// Native closed loop of a fleet as CSV with the FMU variable names.
fn native_csv(fleet_path: &Path, out: &Path) -> Result<(), String> {
    let fleet = comanip_fleet::load(fleet_path).map_err(|e| e.to_string())?;
    let samples = comanip_fleet::simulate(&fleet, fleet.step(), NATIVE_DURATION)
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
    cfg.export.exclude = vec!["Fmi2CallbackFunctions".into(), "Fmi2CallbackLogger".into()];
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

/// Packages the reference fleets (both platforms) and writes native results and
/// the ABI header under `target/fmu-test`; returns that directory and the
/// linux64 library. Every test part that needs FMUs calls this: the libraries
/// are built once (cargo keeps them fresh) and shared.
pub fn prepare(root: &Path) -> Result<(PathBuf, PathBuf), String> {
    let built = cross::build(root, &cross::PLATFORMS, false)?;
    let rel = Release::new(root, &built)?;
    let dir = cross::target_dir(root).join("fmu-test");
    for f in comanip_fleet::REFERENCE_FLEETS {
        let fleet = comanip_fleet::reference_fleet_path(&crate::root(), f);
        let out = dir.join(f);
        package_with(&rel, &fleet, &out)?;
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
        package_with(&rel, &fleet, &dir.join(stem))?;
    }
    std::fs::create_dir_all(dir.join("abi")).map_err(|e| e.to_string())?;
    abi_header(root, &dir.join("abi/comanip_fmu.h"))?;
    let linux = built
        .iter()
        .find(|b| b.platform == Platform::Linux64)
        .map(|b| b.path.clone())
        .ok_or("no linux64 library built")?;
    Ok((dir, linux))
}

/// Runs pytest with `args` on the FMUs of [`prepare`].
pub fn pytest(root: &Path, args: &[&str], bless: bool) -> Result<(), String> {
    let (dir, lib) = prepare(root)?;
    let py = venv_python(root)?;
    let mut cmd = Command::new(py);
    cmd.current_dir(root)
        .args(["-m", "pytest", "-q"])
        .args(args)
        .env("COMANIP_FMU_DIR", &dir)
        .env("COMANIP_FMU_LIB", lib);
    // The reproducibility test runs this very binary again for a second build.
    if let Ok(exe) = std::env::current_exe() {
        cmd.env("COMANIP_XTASK", exe);
    }
    if bless {
        cmd.env("COMANIP_BLESS", "1");
    }
    crate::run(&mut cmd)
}

/// The test files of the `platforms` part ([`crate::platforms`]), left out of the `fmu` part.
pub const PLATFORM_TESTS: &str = "tests/test_platforms.py";

/// `cargo xtask test` (FMU part): build, package, then pytest on `tests/`.
pub fn test(root: &Path) -> Result<(), String> {
    let ignore = format!("--ignore={PLATFORM_TESTS}");
    pytest(root, &["tests", &ignore], false)
}

/// `cargo xtask bless`: regenerates `tests/baselines/*.csv` and prints the changes.
pub fn bless(root: &Path) -> Result<(), String> {
    pytest(root, &["-s", "tests/test_fmu_baselines.py"], true)
}
