//! Building the FMU library for the platforms an FMU ships (DESIGN §7):
//!
//! - `linux64`: cargo-zigbuild (PyPI `cargo-zigbuild` + `ziglang`, pinned in
//!   `xtask/requirements-cross.txt`) for `x86_64-unknown-linux-gnu.2.17`, so the
//!   library needs GLIBC ≤ 2.17 and links its unwinder statically;
//! - `win64`: `x86_64-pc-windows-gnu` with mingw-w64 (Debian
//!   `gcc-mingw-w64-x86-64`), a DLL that imports only Windows system DLLs.
//!
//! Both use the `fmu` cargo profile (no debug info, stripped; `fmu-debug` keeps
//! debug info) and remap the workspace, cargo home and toolchain paths, so no
//! absolute path of this machine ends up in a binary.

use std::path::{Path, PathBuf};
use std::process::Command;

/// A platform folder of an FMU's `binaries/`.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Platform {
    /// x86_64 Linux, glibc ≥ 2.17.
    Linux64,
    /// x86_64 Windows 10 or later.
    Win64,
}

/// Every platform `cargo xtask fmu` can build, in `binaries/` order.
pub const PLATFORMS: [Platform; 2] = [Platform::Linux64, Platform::Win64];

impl Platform {
    /// The FMI 2.0 platform folder name.
    pub fn name(self) -> &'static str {
        match self {
            Platform::Linux64 => "linux64",
            Platform::Win64 => "win64",
        }
    }
    /// The cargo target triple (the directory under `target/`).
    pub fn triple(self) -> &'static str {
        match self {
            Platform::Linux64 => "x86_64-unknown-linux-gnu",
            Platform::Win64 => "x86_64-pc-windows-gnu",
        }
    }
    /// The shared library's file extension in an FMU (with the dot).
    pub fn suffix(self) -> &'static str {
        match self {
            Platform::Linux64 => ".so",
            Platform::Win64 => ".dll",
        }
    }
    fn artifact(self) -> &'static str {
        match self {
            Platform::Linux64 => "libcomanip_fmu.so",
            Platform::Win64 => "comanip_fmu.dll",
        }
    }
}

/// Parses `linux64,win64`; an unknown name is an error listing the known ones.
pub fn parse_platforms(list: &str) -> Result<Vec<Platform>, String> {
    let mut out = Vec::new();
    for name in list.split(',').map(str::trim).filter(|s| !s.is_empty()) {
        let p = PLATFORMS
            .into_iter()
            .find(|p| p.name() == name)
            .ok_or_else(|| {
                let known: Vec<_> = PLATFORMS.iter().map(|p| p.name()).collect();
                format!("unknown platform {name:?} (known: {})", known.join(", "))
            })?;
        if !out.contains(&p) {
            out.push(p);
        }
    }
    if out.is_empty() {
        return Err("--platforms: empty list".into());
    }
    Ok(out)
}

/// A built library.
pub struct Built {
    /// Its platform.
    pub platform: Platform,
    /// Path of the library under `target/`.
    pub path: PathBuf,
}

/// The cargo target directory (`CARGO_TARGET_DIR` or `<root>/target`).
pub fn target_dir(root: &Path) -> PathBuf {
    std::env::var_os("CARGO_TARGET_DIR")
        .map(PathBuf::from)
        .unwrap_or_else(|| root.join("target"))
}

/// `<root>/.venv/bin` first, then the inherited `PATH` (where the pip-installed
/// cross tools live).
fn tool_path(root: &Path) -> std::ffi::OsString {
    let mut dirs = vec![root.join(".venv").join("bin")];
    if let Some(p) = std::env::var_os("PATH") {
        dirs.extend(std::env::split_paths(&p));
    }
    std::env::join_paths(dirs).unwrap_or_default()
}

/// Whether `cmd` starts and succeeds (output discarded).
fn works(cmd: &mut Command) -> bool {
    cmd.output().is_ok_and(|o| o.status.success())
}

const PIP_HINT: &str = "install the PyPI packages cargo-zigbuild and ziglang pinned in \
    xtask/requirements-cross.txt: `.venv/bin/pip install -r xtask/requirements-cross.txt` \
    (.ci/run does)";

/// Checks that the cross toolchain of `p` is installed, looking for programs
/// on `path`; the error names the package that provides what is missing.
fn check_tools(p: Platform, path: &std::ffi::OsStr) -> Result<(), String> {
    let found = |prog: &str, args: &[&str]| works(Command::new(prog).args(args).env("PATH", path));
    match p {
        Platform::Linux64 => {
            if !found("cargo-zigbuild", &["--version"]) {
                return Err(format!("linux64: cargo-zigbuild not found; {PIP_HINT}"));
            }
            if !found("zig", &["version"]) && !found("python3", &["-m", "ziglang", "version"]) {
                return Err(format!("linux64: zig not found; {PIP_HINT}"));
            }
        }
        Platform::Win64 => {
            if !found("x86_64-w64-mingw32-gcc", &["--version"]) {
                return Err(
                    "win64: x86_64-w64-mingw32-gcc not found: install the Debian \
                            package gcc-mingw-w64-x86-64 (.ci/run does)"
                        .into(),
                );
            }
        }
    }
    let std_dir = rustc_sysroot()?
        .join("lib/rustlib")
        .join(p.triple())
        .join("lib");
    if !std_dir.is_dir() {
        return Err(format!(
            "{}: the Rust standard library for {} is missing: `rustup target add {}`",
            p.name(),
            p.triple(),
            p.triple()
        ));
    }
    Ok(())
}

fn rustc_sysroot() -> Result<PathBuf, String> {
    let rustc = std::env::var("RUSTC").unwrap_or_else(|_| "rustc".into());
    let out = Command::new(&rustc)
        .current_dir(crate::root())
        .args(["--print", "sysroot"])
        .output()
        .map_err(|e| format!("cannot run {rustc}: {e}"))?;
    Ok(PathBuf::from(String::from_utf8_lossy(&out.stdout).trim()))
}

/// `CARGO_HOME` (default `$HOME/.cargo`).
fn cargo_home() -> Option<PathBuf> {
    std::env::var_os("CARGO_HOME")
        .map(PathBuf::from)
        .or_else(|| std::env::var_os("HOME").map(|h| PathBuf::from(h).join(".cargo")))
}

/// The rustc flags of a release build of `p`: path remapping (workspace, cargo
/// home with its registry sources, toolchain) and, for win64, no PE timestamp.
fn rustflags(root: &Path, p: Platform) -> Result<Vec<String>, String> {
    let mut remaps = vec![(root.to_path_buf(), "/comanip".to_string())];
    if let Some(home) = cargo_home() {
        remaps.push((home, "/cargo".into()));
    }
    remaps.push((rustc_sysroot()?, "/rust".into()));
    let mut flags: Vec<String> = remaps
        .into_iter()
        .map(|(from, to)| format!("--remap-path-prefix={}={to}", from.display()))
        .collect();
    if p == Platform::Win64 {
        flags.push("-Clink-arg=-Wl,--no-insert-timestamp".into());
    }
    Ok(flags)
}

/// Builds `comanip-fmu` for each platform (profile `fmu`, or `fmu-debug` with
/// `debug`) and returns the libraries.
pub fn build(root: &Path, platforms: &[Platform], debug: bool) -> Result<Vec<Built>, String> {
    let profile = if debug { "fmu-debug" } else { "fmu" };
    let mut built = Vec::new();
    for &p in platforms {
        check_tools(p, &tool_path(root))?;
        let mut cmd = match p {
            Platform::Linux64 => {
                let mut c = Command::new("cargo-zigbuild");
                c.arg("zigbuild")
                    .args(["--target", &format!("{}.2.17", p.triple())]);
                c
            }
            Platform::Win64 => {
                let mut c = crate::cargo();
                c.arg("build").args(["--target", p.triple()]);
                c
            }
        };
        cmd.args([
            "--profile",
            profile,
            "-p",
            "comanip-fmu",
            "--lib",
            "--locked",
        ])
        .env("PATH", tool_path(root))
        .env("CARGO_ENCODED_RUSTFLAGS", rustflags(root, p)?.join("\x1f"))
        .env_remove("RUSTFLAGS");
        crate::run(&mut cmd)?;
        let path = target_dir(root)
            .join(p.triple())
            .join(profile)
            .join(p.artifact());
        if !path.is_file() {
            return Err(format!("{}: {} not built", p.name(), path.display()));
        }
        built.push(Built { platform: p, path });
    }
    Ok(built)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn platform_lists() {
        assert_eq!(parse_platforms("linux64,win64").unwrap(), PLATFORMS);
        assert_eq!(
            parse_platforms(" win64 , win64").unwrap(),
            [Platform::Win64]
        );
        let e = parse_platforms("linux64,darwin64").unwrap_err();
        assert!(
            e.contains("darwin64") && e.contains("known: linux64, win64"),
            "{e}"
        );
        assert!(parse_platforms(",").is_err());
    }

    #[test]
    fn missing_tools_name_their_package() {
        let empty = std::ffi::OsStr::new("/nonexistent");
        let e = check_tools(Platform::Win64, empty).unwrap_err();
        assert!(e.contains("gcc-mingw-w64-x86-64"), "{e}");
        let e = check_tools(Platform::Linux64, empty).unwrap_err();
        assert!(
            e.contains("cargo-zigbuild") && e.contains("requirements-cross.txt"),
            "{e}"
        );
    }
}
