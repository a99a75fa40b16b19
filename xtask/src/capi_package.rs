//! The C API's staticlibs as a C toolchain consumes them: only the `comanip_*`
//! functions global.
//!
//! Cargo's staticlib holds the whole Rust runtime as ordinary archive members,
//! with hundreds of global symbols: mangled Rust functions and, from
//! `compiler_builtins`, weak C names (`sinf`, `memcpy`, `pow`, …) that a C
//! program's own libm or libc would otherwise lose to. [`hide_symbols`] links the
//! archive into one relocatable object (`ld -r`, so the library's internal
//! references are resolved inside it), makes every symbol but `comanip_*` local
//! (`objcopy --keep-global-symbol`), drops the embedded LLVM bitcode (which the
//! system's binutils plugins cannot read) and archives the object again.

use std::fs;
use std::path::{Path, PathBuf};
use std::process::Command;

use crate::run_output;

/// The MCU target of the C API.
pub const MCU_TARGET: &str = "thumbv7em-none-eabihf";

/// binutils of the host (`""`) or of the MCU (`"arm-none-eabi-"`).
pub fn binutils_prefix(triple: Option<&str>) -> &'static str {
    match triple {
        Some(MCU_TARGET) => "arm-none-eabi-",
        _ => "",
    }
}

/// Writes `out/libcomanip_capi.a`: `staticlib` with only `comanip_*` global
/// (see the module documentation); `prefix` selects the binutils. Returns its path.
pub fn hide_symbols(staticlib: &Path, out: &Path, prefix: &str) -> Result<PathBuf, String> {
    fs::create_dir_all(out).map_err(|e| format!("{}: {e}", out.display()))?;
    let whole = out.join("comanip_capi_whole.o");
    let object = out.join("comanip_capi.o");
    let lib = out.join("libcomanip_capi.a");
    run_output(
        Command::new(format!("{prefix}ld"))
            .args(["-r", "-z", "noexecstack", "--whole-archive"])
            .arg(staticlib)
            .arg("-o")
            .arg(&whole),
    )?;
    run_output(
        Command::new(format!("{prefix}objcopy"))
            .args(["--wildcard", "--keep-global-symbol=comanip_*"])
            .args(["--remove-section=.llvmbc", "--remove-section=.llvmcmd"])
            .arg(&whole)
            .arg(&object),
    )?;
    let _ = fs::remove_file(&whole);
    let _ = fs::remove_file(&lib);
    run_output(
        Command::new(format!("{prefix}ar"))
            .arg("rcs")
            .arg(&lib)
            .arg(&object),
    )?;
    let _ = fs::remove_file(&object);
    Ok(lib)
}

/// The global symbols `lib` defines (`nm -g --defined-only`).
pub fn global_symbols(lib: &Path, prefix: &str) -> Result<Vec<String>, String> {
    let o = run_output(
        Command::new(format!("{prefix}nm"))
            .args(["-g", "--defined-only"])
            .arg(lib),
    )?;
    Ok(String::from_utf8_lossy(&o.stdout)
        .lines()
        .filter_map(|l| {
            let f: Vec<&str> = l.split_whitespace().collect();
            match f.as_slice() {
                [_, _, name] => Some(name.to_string()),
                _ => None,
            }
        })
        .collect())
}
