//! C API tasks: `header` regenerates the committed C files, `test`
//! checks and exercises the C API end to end.
//!
//! Generated, committed files:
//! - `c-api/include/comanip.h` — cbindgen from `c-api/src` with `c-api/cbindgen.toml`;
//! - `examples/c/paper3_fleet.h` — the `paper-3` fleet as C assignments, generated
//!   from `examples/fleets/paper-3.toml` by the fleet loader, so the C example and
//!   the native Rust loop always run the same fleet.
//!
//! `test` fails if either is stale, then: compiles the header alone as C99 and
//! C++17 (`-Wall -Wextra -Werror -pedantic`); builds the library (release) for the
//! host and `thumbv7em-none-eabihf` (`--no-default-features --features all-shapes`); checks `nm -u` of
//! the .so (only libc/libm/ld/libgcc_s symbols) and `nm -D --defined-only`
//! (exactly the functions declared in the header); makes the staticlibs that
//! export only `comanip_*` (`capi_package`) and checks them with `nm`; writes the
//! packages (CMake, pkg-config); builds and runs the C test
//! `c-api/ctest/test_capi.c` (against the .so) and, if installed, under valgrind
//! memcheck (0 errors required); runs `c-api/ctest/own_libm.c` (host and QEMU);
//! builds `examples/c/host.c` and `examples/c/firmware_main.c` against the host
//! staticlib, runs them, compares the host's closed loop with the native Rust loop
//! (`comanip_fleet::simulate`) to 1e-12; runs the firmware on QEMU's Cortex-M4F;
//! builds `examples/c/cmake` with CMake and the header example with pkg-config.

use std::collections::BTreeSet;
use std::fs;
use std::path::{Path, PathBuf};
use std::process::Command;

use crate::capi_package::MCU_TARGET;
use crate::run_output;

const HEADER: &str = "c-api/include/comanip.h";
const CONFIG_RS: &str = "c-api/src/config.rs";
const FLEET_TOML: &str = "examples/fleets/paper-3.toml";
const FLEET_H: &str = "examples/c/paper3_fleet.h";
const CFLAGS: &[&str] = &["-Wall", "-Wextra", "-Werror", "-pedantic"];
/// What a C program linking the host staticlib adds (`rustc --print native-static-libs`).
const HOST_LIBS: &[&str] = &[
    "-lgcc_s",
    "-lutil",
    "-lrt",
    "-lpthread",
    "-lm",
    "-ldl",
    "-lc",
];
/// Closed-loop agreement required between the C example and the native loop (double).
const TOLERANCE: f64 = 1e-12;

/// Regenerates `c-api/src/config.rs` (from the schema), then `c-api/include/comanip.h`
/// (cbindgen reads the sources) and `examples/c/paper3_fleet.h`.
pub fn header(root: &Path) -> Result<(), String> {
    write(&root.join(CONFIG_RS), &crate::capi_gen::formatted_source()?)?;
    let h = generate_header(root)?;
    write(&root.join(HEADER), &h)?;
    let f = generate_fleet_header(root)?;
    write(&root.join(FLEET_H), &f)?;
    println!("wrote {CONFIG_RS}, {HEADER} and {FLEET_H}");
    Ok(())
}

/// The whole C API check (see the module documentation).
pub fn test(root: &Path) -> Result<(), String> {
    let header_text = generated_files_up_to_date(root)?;
    let out = root.join("target/capi");
    fs::create_dir_all(&out).map_err(|e| format!("{}: {e}", out.display()))?;
    let include = root.join("c-api/include");
    header_compiles(&out, &include)?;
    let libs = build_libraries(root)?;
    symbols(root, &libs.so)?;
    let (host_a, mcu_a) = hidden_staticlibs(root, &libs, &out)?;
    let packages = write_packages(root, &out, &host_a, mcu_a.as_deref())?;
    c_test(root, &out, &include, &libs.release)?;
    crate::capi_robot::c_test(root, &out, &include, &libs.release)?;
    one_shape_library(root)?;
    header_example(&header_text, &include, &libs.release, &out)?;
    own_libm_host(root, &out, &include, &host_a)?;
    let [host, firmware_main] = build_examples(root, &out, &include, &host_a)?;
    run_firmware_main(&firmware_main)?;
    if let Some(mcu_a) = mcu_a {
        mcu_firmware(root, &include, &mcu_a, &out)?;
    }
    let c_csv = run_host(&host, &out)?;
    host_loop_equals_native(root, &out, &c_csv)?;
    cmake_and_pkg_config(root, &out, &packages, &header_text, &c_csv)?;
    cmake_mcu(root, &out, &packages)?;
    println!("capi: all C API checks passed");
    Ok(())
}

/// A library with one robot shape's solve (`c-api/tests/shapes.rs`, which has no test
/// in the default build): it refuses a fleet or robot of another shape with
/// `COMANIP_SHAPE_NOT_BUILT` and steps a fleet of its shape as the full controller.
fn one_shape_library(root: &Path) -> Result<(), String> {
    run_output(crate::cargo().current_dir(root).args([
        "test",
        "-p",
        "comanip-capi",
        "--no-default-features",
        "--features",
        "std,shape-3x6",
        "--test",
        "shapes",
    ]))?;
    println!("capi: the one-shape library refuses other shapes and steps its own");
    Ok(())
}

/// The committed generated files are up to date and every header item has a doc
/// comment; returns the header's text.
fn generated_files_up_to_date(root: &Path) -> Result<String, String> {
    for (path, text) in [
        (CONFIG_RS, crate::capi_gen::formatted_source()?),
        (HEADER, generate_header(root)?),
        (FLEET_H, generate_fleet_header(root)?),
    ] {
        let committed = fs::read_to_string(root.join(path)).unwrap_or_default();
        if committed != text {
            return Err(format!(
                "{path} is stale: run `cargo xtask capi-header` and commit the result"
            ));
        }
    }
    println!("capi: {HEADER} and {FLEET_H} are up to date");
    let header_text =
        fs::read_to_string(root.join(HEADER)).map_err(|e| format!("{HEADER}: {e}"))?;
    let n_docs = documented(&header_text)?;
    println!("capi: every one of the header's {n_docs} items has a doc comment");
    Ok(header_text)
}

/// The header alone compiles as C99 and C++17, warnings as errors.
fn header_compiles(out: &Path, include: &Path) -> Result<(), String> {
    let probe = out.join("header_probe.c");
    write(
        &probe,
        "#include \"comanip.h\"\nint main(void) { return (int)sizeof(comanip_controller_t) == 0; }\n",
    )?;
    let probe_cpp = out.join("header_probe.cpp");
    write(
        &probe_cpp,
        "#include \"comanip.h\"\nint main() { comanip_controller_f_t c; return comanip_rearm_f(&c) == COMANIP_OK; }\n",
    )?;
    run_output(
        Command::new("gcc")
            .args(["-std=c99", "-fsyntax-only"])
            .args(CFLAGS)
            .arg("-I")
            .arg(include)
            .arg(&probe),
    )?;
    run_output(
        Command::new("g++")
            .args(["-std=c++17", "-fsyntax-only"])
            .args(CFLAGS)
            .arg("-I")
            .arg(include)
            .arg(&probe_cpp),
    )?;
    println!("capi: header compiles as C99 and C++17 with -Wall -Wextra -Werror -pedantic");
    Ok(())
}

/// Where [`build_libraries`] put the C API libraries.
struct Libraries {
    /// The host release directory, `<target_dir>/release`.
    release: PathBuf,
    /// The host shared library.
    so: PathBuf,
    /// The host static library.
    staticlib: PathBuf,
    /// The thumbv7em-none-eabihf static library (`capi_robot::build_staticlib`).
    mcu_staticlib: PathBuf,
}

/// Builds the library for the host (release) and the MCU target (no_std).
fn build_libraries(root: &Path) -> Result<Libraries, String> {
    run_output(crate::cargo().current_dir(root).args([
        "build",
        "-p",
        "comanip-capi",
        "--release",
    ]))?;
    let mcu_staticlib = crate::capi_robot::build_staticlib(root)?;
    let target_dir = std::env::var_os("CARGO_TARGET_DIR")
        .map(PathBuf::from)
        .unwrap_or_else(|| root.join("target"));
    let release = target_dir.join("release");
    let so = release.join("libcomanip_capi.so");
    let staticlib = release.join("libcomanip_capi.a");
    println!(
        "capi: built {} and the thumbv7em-none-eabihf staticlib",
        so.display()
    );
    Ok(Libraries {
        mcu_staticlib,
        release,
        so,
        staticlib,
    })
}

/// The host and (if `arm-none-eabi-ld` is installed) MCU staticlibs with only the
/// API global (`capi_package::hide_symbols`) in `out/lib/<target>/`; checks with
/// `nm` that each defines exactly the header's functions as global symbols.
fn hidden_staticlibs(
    root: &Path,
    libs: &Libraries,
    out: &Path,
) -> Result<(PathBuf, Option<PathBuf>), String> {
    use crate::capi_package::{binutils_prefix, global_symbols, hide_symbols};
    let header = fs::read_to_string(root.join(HEADER)).map_err(|e| format!("{HEADER}: {e}"))?;
    let declared = declared_functions(&header);
    let mcu_lib = &libs.mcu_staticlib;
    let mut hidden = [None, None];
    for (slot, (name, lib, triple)) in hidden.iter_mut().zip([
        ("host", &libs.staticlib, None),
        (MCU_TARGET, mcu_lib, Some(MCU_TARGET)),
    ]) {
        let prefix = binutils_prefix(triple);
        if !which(&format!("{prefix}ld")) {
            println!("capi: {prefix}ld missing; {name} staticlib not checked");
            continue;
        }
        let a = hide_symbols(lib, &out.join("lib").join(name), prefix)?;
        let globals: BTreeSet<String> = global_symbols(&a, prefix)?.into_iter().collect();
        if globals != declared {
            let extra: Vec<_> = globals.difference(&declared).take(20).collect();
            let missing: Vec<_> = declared.difference(&globals).collect();
            return Err(format!(
                "{}: global symbols differ from the header: extra {extra:?}…, missing {missing:?}",
                a.display()
            ));
        }
        println!(
            "capi: {name} staticlib: nm -g --defined-only: exactly the {} functions of the header",
            globals.len()
        );
        *slot = Some(a);
    }
    match hidden {
        [Some(h), m] => Ok((h, m)),
        _ => Err("binutils (ld, objcopy, ar, nm) are required".into()),
    }
}

/// `cargo xtask capi-package`: builds the libraries and writes the packages
/// (`capi_package::package`) for the host and thumbv7em to `target/capi/package/`.
pub fn package_command(root: &Path) -> Result<(), String> {
    let out = root.join("target/capi");
    let libs = build_libraries(root)?;
    let (host_a, mcu_a) = hidden_staticlibs(root, &libs, &out)?;
    for dir in write_packages(root, &out, &host_a, mcu_a.as_deref())? {
        println!("capi: wrote package {}", dir.display());
    }
    Ok(())
}

/// The packages of the host and (if built) MCU staticlibs in `out/package/<target>`.
fn write_packages(
    root: &Path,
    out: &Path,
    host_a: &Path,
    mcu_a: Option<&Path>,
) -> Result<Vec<PathBuf>, String> {
    use crate::capi_package::{package, HOST_LIBS};
    let mut dirs = Vec::new();
    let host = out.join("package/host");
    package(root, host_a, &host, "host", HOST_LIBS)?;
    dirs.push(host);
    if let Some(a) = mcu_a {
        let mcu = out.join("package").join(MCU_TARGET);
        package(root, a, &mcu, MCU_TARGET, &["m"])?;
        dirs.push(mcu);
    }
    Ok(dirs)
}

/// Cross-builds `examples/c/cmake-mcu` (its toolchain file, `find_package(comanip)`
/// from the thumbv7em-none-eabihf package), runs it under QEMU and requires the
/// output of the gcc-built firmware (`mcu_firmware`, `firmware_qemu.txt`).
fn cmake_mcu(root: &Path, out: &Path, packages: &[PathBuf]) -> Result<(), String> {
    let (Some(mcu), true) = (
        packages.get(1),
        which("cmake") && which("arm-none-eabi-gcc"),
    ) else {
        println!("capi: no thumbv7em package, cmake or arm-none-eabi-gcc; MCU CMake build skipped");
        return Ok(());
    };
    let src = root.join("examples/c/cmake-mcu");
    let build = out.join("cmake-mcu-build");
    let _ = fs::remove_dir_all(&build);
    run_output(
        Command::new("cmake")
            .arg("-S")
            .arg(&src)
            .arg("-B")
            .arg(&build)
            .arg(format!(
                "-DCMAKE_TOOLCHAIN_FILE={}",
                src.join("arm-none-eabi.cmake").display()
            ))
            .arg(format!("-DCMAKE_PREFIX_PATH={}", mcu.display())),
    )?;
    run_output(Command::new("cmake").arg("--build").arg(&build))?;
    let (ok, text) = run_qemu(&build.join("comanip_mcu.elf"), &build.join("qemu.txt"))?;
    let want = fs::read_to_string(out.join("firmware_qemu.txt")).map_err(|e| e.to_string())?;
    if !ok || text != want {
        return Err(format!(
            "the CMake-built MCU firmware's QEMU output differs from the gcc build's:\n{text}"
        ));
    }
    println!(
        "capi: examples/c/cmake-mcu (toolchain file, find_package(comanip), thumbv7em package) \
         cross-builds; QEMU output = gcc build's"
    );
    Ok(())
}

/// Builds `examples/c/cmake` (plain CMake, `find_package(comanip)` from the host
/// package) and requires its output to equal the gcc-built host example's `c_csv`;
/// compiles and runs the header's example with `pkg-config --cflags --libs comanip`.
fn cmake_and_pkg_config(
    root: &Path,
    out: &Path,
    packages: &[PathBuf],
    header: &str,
    c_csv: &str,
) -> Result<(), String> {
    let host = packages.first().ok_or("no host package")?;
    if !which("cmake") || !which("pkg-config") {
        println!("capi: cmake or pkg-config missing; package checks skipped");
        return Ok(());
    }
    let build = out.join("cmake-build");
    let _ = fs::remove_dir_all(&build);
    run_output(
        Command::new("cmake")
            .arg("-S")
            .arg(root.join("examples/c/cmake"))
            .arg("-B")
            .arg(&build)
            .arg(format!("-DCMAKE_PREFIX_PATH={}", host.display())),
    )?;
    run_output(Command::new("cmake").arg("--build").arg(&build))?;
    let o = run_output(&mut Command::new(build.join("comanip_host")))?;
    if String::from_utf8_lossy(&o.stdout) != c_csv {
        return Err("the CMake-built host example's output differs from the gcc build's".into());
    }
    println!(
        "capi: examples/c/cmake (find_package(comanip), host package) builds; output = gcc build's"
    );
    let pc = run_output(
        Command::new("pkg-config")
            .env("PKG_CONFIG_PATH", host.join("lib/pkgconfig"))
            .args(["--cflags", "--libs", "comanip"]),
    )?;
    let flags = String::from_utf8_lossy(&pc.stdout).into_owned();
    let src = out.join("header_example.c");
    write(&src, &header_example_code(header)?)?;
    let exe = out.join("header_example_pc");
    run_output(
        Command::new("gcc")
            .args(["-std=c99", "-O1"])
            .args(CFLAGS)
            .arg(&src)
            .args(flags.split_whitespace())
            .arg("-o")
            .arg(&exe),
    )?;
    run_output(&mut Command::new(&exe))?;
    println!(
        "capi: the header's example builds with `pkg-config --cflags --libs comanip` ({}) and runs",
        flags.trim()
    );
    Ok(())
}

/// Builds the C test against the shared library in `release` and runs it, plain
/// and under valgrind.
fn c_test(root: &Path, out: &Path, include: &Path, release: &Path) -> Result<(), String> {
    let test_bin = out.join("test_capi");
    run_output(
        Command::new("gcc")
            .args(["-std=c99", "-g", "-O1"])
            .args(CFLAGS)
            .arg("-I")
            .arg(include)
            .arg(root.join("c-api/ctest/test_capi.c"))
            .arg("-o")
            .arg(&test_bin)
            .arg("-L")
            .arg(release)
            .arg(format!("-Wl,-rpath,{}", release.display()))
            .args(["-lcomanip_capi", "-lm"]),
    )?;
    // Cargo's LD_LIBRARY_PATH (xtask's own target/debug/deps) must not shadow the
    // rpath: it may hold a stale debug build of the library.
    let o = run_output(Command::new(&test_bin).env_remove("LD_LIBRARY_PATH"))?;
    print!("{}", String::from_utf8_lossy(&o.stdout));
    memcheck(out, &test_bin)
}

/// If valgrind is installed: runs `test_bin` under memcheck, 0 errors required.
fn memcheck(out: &Path, test_bin: &Path) -> Result<(), String> {
    memcheck_args(out, test_bin, &[])
}

/// [`memcheck`] of `test_bin` with arguments `args` (log: `<name>.valgrind.log`,
/// `valgrind.log` for test_capi).
pub(crate) fn memcheck_args(out: &Path, test_bin: &Path, args: &[PathBuf]) -> Result<(), String> {
    if !which("valgrind") {
        println!("capi: valgrind not installed; memcheck skipped");
        return Ok(());
    }
    let name = test_bin
        .file_name()
        .and_then(|n| n.to_str())
        .unwrap_or("test");
    let log = if name == "test_capi" {
        out.join("valgrind.log")
    } else {
        out.join(format!("{name}.valgrind.log"))
    };
    let o = run_output(
        Command::new("valgrind")
            .env_remove("LD_LIBRARY_PATH")
            .args([
                "--tool=memcheck",
                "--error-exitcode=99",
                "--leak-check=full",
                "--track-origins=yes",
            ])
            .arg(format!("--log-file={}", log.display()))
            .arg(test_bin)
            .args(args),
    );
    let text = fs::read_to_string(&log).unwrap_or_default();
    let summary = text
        .lines()
        .find(|l| l.contains("ERROR SUMMARY"))
        .unwrap_or("no ERROR SUMMARY line")
        .to_string();
    o.map_err(|e| format!("valgrind: {e}\n{text}"))?;
    if !summary.contains("ERROR SUMMARY: 0 errors") {
        return Err(format!("valgrind: {summary}\n{text}"));
    }
    let summary = summary.split("== ").last().unwrap_or(&summary).trim();
    println!("capi: valgrind memcheck of {name}: {summary}");
    Ok(())
}

/// Builds `examples/c/host.c` and `examples/c/firmware_main.c` against the host
/// staticlib; returns their executables in that order.
fn build_examples(
    root: &Path,
    out: &Path,
    include: &Path,
    staticlib: &Path,
) -> Result<[PathBuf; 2], String> {
    let examples = root.join("examples/c");
    let names = ["host", "firmware_main"];
    for name in names {
        run_output(
            Command::new("gcc")
                .args(["-std=c99", "-O2"])
                .args(CFLAGS)
                .arg("-I")
                .arg(include)
                .arg(examples.join(format!("{name}.c")))
                .arg(staticlib)
                .args(HOST_LIBS)
                .arg("-o")
                .arg(out.join(name)),
        )?;
    }
    Ok(names.map(|name| out.join(name)))
}

/// Runs the host build of the C firmware example and prints its last line.
fn run_firmware_main(exe: &Path) -> Result<(), String> {
    let fw = run_output(&mut Command::new(exe))?;
    println!(
        "capi: firmware_main: {}",
        String::from_utf8_lossy(&fw.stdout)
            .lines()
            .last()
            .unwrap_or("")
    );
    Ok(())
}

/// Runs the C host example; returns its closed-loop CSV (also written to
/// `host.csv` in `out`).
fn run_host(exe: &Path, out: &Path) -> Result<String, String> {
    let host = run_output(&mut Command::new(exe))?;
    let c_csv = String::from_utf8_lossy(&host.stdout).into_owned();
    write(&out.join("host.csv"), &c_csv)?;
    Ok(c_csv)
}

/// Runs the same closed loop natively (`native.csv` in `out`) and requires the C
/// host's CSV to agree with it to [`TOLERANCE`].
fn host_loop_equals_native(root: &Path, out: &Path, c_csv: &str) -> Result<(), String> {
    let (native, n_steps) = native_csv(root)?;
    write(&out.join("native.csv"), &native)?;
    let worst = compare_csv(c_csv, &native)?;
    if worst.is_nan() || worst > TOLERANCE {
        return Err(format!(
            "C host loop differs from the native loop by {worst:e} (> {TOLERANCE:e}); see target/capi/{{host,native}}.csv"
        ));
    }
    println!(
        "capi: C host closed loop = native Rust loop over {n_steps} steps (max |diff| = {worst:e} <= {TOLERANCE:e})"
    );
    Ok(())
}

/// The paper-3 fleet's native closed loop (`comanip_fleet::simulate`) as the C
/// host's CSV rows (t, V, per robot pose and joints, per robot commands, `{:e}`),
/// and the number of samples.
fn native_csv(root: &Path) -> Result<(String, usize), String> {
    let fleet = comanip_fleet::load(&root.join(FLEET_TOML)).map_err(|e| e.to_string())?;
    let samples = comanip_fleet::simulate(&fleet, fleet.step(), fleet.duration())
        .map_err(|e| format!("native loop: {e}"))?;
    let mut native = String::new();
    for s in &samples {
        let mut row = vec![s.t, s.output.lyapunov];
        for (st, rc) in s.states.iter().zip(fleet.config.robots()) {
            row.extend(st.pose);
            for q in st.q.iter().take(rc.n_arms) {
                row.extend(q);
            }
        }
        for (c, rc) in s.output.commands.iter().zip(fleet.config.robots()) {
            row.extend([c.u, c.u_lat, c.omega, c.delta]);
            for dq in c.dq.iter().take(rc.n_arms) {
                row.extend(dq);
            }
        }
        let line: Vec<String> = row.iter().map(|x| format!("{x:e}")).collect();
        native.push_str(&line.join(","));
        native.push('\n');
    }
    Ok((native, samples.len()))
}

/// If `arm-none-eabi-gcc` and `qemu-system-arm` are installed: links
/// `examples/c/firmware_main.c` with the thumbv7em-none-eabihf staticlib (the C
/// firmware carries no Rust runtime beyond the library) and runs it on QEMU's
/// Cortex-M4F board `mps2-an386` with semihosting; then the same for
/// `c-api/ctest/own_libm.c` (the program's own libm stays its own).
fn mcu_firmware(root: &Path, include: &Path, staticlib: &Path, out: &Path) -> Result<(), String> {
    if !which("arm-none-eabi-gcc") || !which("qemu-system-arm") {
        println!("capi: arm-none-eabi-gcc or qemu-system-arm missing; MCU firmware run skipped");
        return Ok(());
    }
    let elf = out.join("firmware.elf");
    let main = root.join("examples/c/firmware_main.c");
    link_mcu(root, &[include], &[main], &[staticlib.to_path_buf()], &elf)?;
    let (ok, text) = run_qemu(&elf, &out.join("firmware_qemu.txt"))?;
    let last = text.lines().last().unwrap_or("").to_string();
    if !ok || !last.starts_with("firmware_main: 6000 ticks") {
        return Err(format!("firmware under QEMU failed:\n{text}"));
    }
    println!("capi: firmware_main on QEMU mps2-an386 (Cortex-M4F, thumbv7em staticlib): {last}");
    let size = run_output(Command::new("arm-none-eabi-size").arg("-A").arg(&elf))?;
    let sec = |name: &str| -> u64 {
        String::from_utf8_lossy(&size.stdout)
            .lines()
            .find_map(|l| {
                let f: Vec<&str> = l.split_whitespace().collect();
                (f.first() == Some(&name)).then(|| f.get(1).and_then(|x| x.parse().ok()))?
            })
            .unwrap_or(0)
    };
    let flash: u64 = [".isr_vector", ".text", ".rodata", ".ARM.exidx", ".data"]
        .iter()
        .map(|s| sec(s))
        .sum();
    println!(
        "capi: firmware_main.elf: flash {flash} B (vectors + .text + .rodata + .ARM.exidx + .data), \
         static RAM {} B (.data {} + .bss {}), stack from the top of RAM",
        sec(".data") + sec(".bss"),
        sec(".data"),
        sec(".bss")
    );
    // c-api/README.md publishes these sizes: they must be the ones measured here.
    let readme = fs::read_to_string(root.join("c-api/README.md")).map_err(|e| e.to_string())?;
    for (what, v) in [("flash", flash), ("static RAM", sec(".data") + sec(".bss"))] {
        let stated = format!("{what} {} B", thousands(v));
        if !readme.replace('\n', " ").contains(&stated) {
            return Err(format!(
                "c-api/README.md does not state the firmware's \"{stated}\""
            ));
        }
    }
    let own = own_libm_archive(root, out, "arm-none-eabi-", MCU_CFLAGS)?;
    let elf = out.join("own_libm.elf");
    let main = root.join("c-api/ctest/own_libm.c");
    link_mcu(
        root,
        &[include],
        &[main],
        &[staticlib.to_path_buf(), own],
        &elf,
    )?;
    let (ok, text) = run_qemu(&elf, &out.join("own_libm_qemu.txt"))?;
    if !ok {
        return Err(format!("own_libm under QEMU failed:\n{text}"));
    }
    println!(
        "capi: QEMU Cortex-M4F: {}",
        text.lines().last().unwrap_or("")
    );
    Ok(())
}

/// `n` with a comma between groups of three digits (12,968).
pub(crate) fn thousands(n: u64) -> String {
    let d = n.to_string();
    let mut s = String::new();
    for (i, c) in d.chars().enumerate() {
        if i > 0 && (d.len() - i).is_multiple_of(3) {
            s.push(',');
        }
        s.push(c);
    }
    s
}

/// Flags of every C file built for the Cortex-M4F.
const MCU_CFLAGS: &[&str] = &[
    "-mcpu=cortex-m4",
    "-mthumb",
    "-mfloat-abi=hard",
    "-mfpu=fpv4-sp-d16",
];

/// Links `sources` (with `examples/c/mcu/startup.c` and its linker script) and
/// `libs` (in that order, then newlib's `-lm`) into `elf` for QEMU's mps2-an386,
/// with the header directories `includes`; the linker map goes next to `elf`.
pub(crate) fn link_mcu(
    root: &Path,
    includes: &[&Path],
    sources: &[PathBuf],
    libs: &[PathBuf],
    elf: &Path,
) -> Result<(), String> {
    let mcu = root.join("examples/c/mcu");
    let mut cmd = Command::new("arm-none-eabi-gcc");
    cmd.args(["-std=c99", "-O2"])
        .args(CFLAGS)
        .args(MCU_CFLAGS)
        .args(["--specs=rdimon.specs", "-nostartfiles", "-Wl,--gc-sections"])
        .arg(format!("-Wl,-Map={}", elf.with_extension("map").display()));
    for i in includes {
        cmd.arg("-I").arg(i);
    }
    run_output(
        cmd.arg("-T")
            .arg(mcu.join("mps2-an386.ld"))
            .arg(mcu.join("startup.c"))
            .args(sources)
            .args(libs)
            .arg("-lm")
            .arg("-o")
            .arg(elf),
    )?;
    Ok(())
}

/// Runs `elf` on QEMU's mps2-an386 (`-icount shift=0`: one instruction per ns,
/// deterministic) with semihosting, in the directory of `log` (its files), output
/// to `log`; returns whether it exited 0, and its output.
pub(crate) fn run_qemu(elf: &Path, log: &Path) -> Result<(bool, String), String> {
    let file = fs::File::create(log).map_err(|e| format!("{}: {e}", log.display()))?;
    // QEMU's output goes to a file, never a pipe (it can hang when a pipe closes).
    let mut cmd = Command::new("timeout");
    cmd.args(["600", "qemu-system-arm", "-machine", "mps2-an386"])
        .args([
            "-cpu",
            "cortex-m4",
            "-nographic",
            "-monitor",
            "none",
            "-serial",
            "none",
        ])
        .args(["-semihosting-config", "enable=on,target=native"])
        .args(["-icount", "shift=0"])
        .arg("-kernel")
        .arg(elf)
        .stdin(std::process::Stdio::null())
        .stderr(file.try_clone().map_err(|e| e.to_string())?)
        .stdout(file);
    if let Some(dir) = log.parent() {
        cmd.current_dir(dir);
    }
    let status = cmd.status().map_err(|e| format!("qemu-system-arm: {e}"))?;
    Ok((
        status.success(),
        fs::read_to_string(log).unwrap_or_default(),
    ))
}

/// `c-api/ctest/own_libm_impl.c` compiled with `{prefix}gcc` into its own archive
/// `libownm.a` (in `out/<prefix>ownm/`); returns its path.
fn own_libm_archive(
    root: &Path,
    out: &Path,
    prefix: &str,
    flags: &[&str],
) -> Result<PathBuf, String> {
    let dir = out.join(format!("{prefix}ownm"));
    fs::create_dir_all(&dir).map_err(|e| format!("{}: {e}", dir.display()))?;
    let obj = dir.join("own_libm_impl.o");
    let lib = dir.join("libownm.a");
    run_output(
        Command::new(format!("{prefix}gcc"))
            .args(["-std=c99", "-O2", "-fno-builtin", "-c"])
            .args(CFLAGS)
            .args(flags)
            .arg(root.join("c-api/ctest/own_libm_impl.c"))
            .arg("-o")
            .arg(&obj),
    )?;
    let _ = fs::remove_file(&lib);
    run_output(
        Command::new(format!("{prefix}ar"))
            .arg("rcs")
            .arg(&lib)
            .arg(&obj),
    )?;
    Ok(lib)
}

/// `c-api/ctest/own_libm.c` linked with the host staticlib and then its own
/// libm archive: the program's own `sinf` and `sqrtf` must be the ones that run.
fn own_libm_host(root: &Path, out: &Path, include: &Path, staticlib: &Path) -> Result<(), String> {
    let own = own_libm_archive(root, out, "", &[])?;
    let exe = out.join("own_libm");
    run_output(
        Command::new("gcc")
            .args(["-std=c99", "-O2", "-fno-builtin"])
            .args(CFLAGS)
            .arg("-I")
            .arg(include)
            .arg(root.join("c-api/ctest/own_libm.c"))
            .arg(staticlib)
            .arg(&own)
            .args(HOST_LIBS)
            .arg("-o")
            .arg(&exe),
    )?;
    let o = run_output(&mut Command::new(&exe))?;
    print!("capi: host: {}", String::from_utf8_lossy(&o.stdout));
    Ok(())
}

/// Max absolute difference of two numeric CSVs (header lines starting with a
/// letter are skipped); errors if their shapes differ.
fn compare_csv(a: &str, b: &str) -> Result<f64, String> {
    let rows = |s: &str| -> Result<Vec<Vec<f64>>, String> {
        s.lines()
            .filter(|l| !l.is_empty() && !l.starts_with(|c: char| c.is_ascii_alphabetic()))
            .map(|l| {
                l.split(',')
                    .map(|x| x.trim().parse::<f64>().map_err(|e| format!("{x:?}: {e}")))
                    .collect()
            })
            .collect()
    };
    let (ra, rb) = (rows(a)?, rows(b)?);
    if ra.len() != rb.len() {
        return Err(format!(
            "C host: {} rows, native: {} rows",
            ra.len(),
            rb.len()
        ));
    }
    let mut worst = 0.0f64;
    for (i, (x, y)) in ra.iter().zip(&rb).enumerate() {
        if x.len() != y.len() {
            return Err(format!("row {i}: {} vs {} columns", x.len(), y.len()));
        }
        for (p, q) in x.iter().zip(y) {
            let d = (p - q).abs();
            if d.is_nan() {
                worst = f64::INFINITY;
            } else if d > worst {
                worst = d;
            }
        }
    }
    Ok(worst)
}

/// `nm -u` and `nm -D --defined-only` of the shared library.
fn symbols(root: &Path, so: &Path) -> Result<(), String> {
    let undef = run_output(Command::new("nm").args(["-u", "-D"]).arg(so))?;
    let undef = String::from_utf8_lossy(&undef.stdout).into_owned();
    let mut bad = Vec::new();
    let mut seen = BTreeSet::new();
    for line in undef.lines() {
        let name = line.split_whitespace().last().unwrap_or("");
        // Versioned symbols say which library provides them.
        let ok = ["@GLIBC_", "@GCC_", "@LIBGCC_"]
            .iter()
            .any(|v| name.contains(v))
            || matches!(
                name,
                "__gmon_start__" | "_ITM_registerTMCloneTable" | "_ITM_deregisterTMCloneTable"
            );
        let lib = match name.split('@').nth(1) {
            Some(v) if v.starts_with("GLIBC_") => "libc",
            Some(_) => "libgcc_s (unwinder)",
            None => "weak (crt)",
        };
        seen.insert(lib);
        if !ok {
            bad.push(name.to_string());
        }
    }
    if !bad.is_empty() {
        return Err(format!("nm -u: unexpected undefined symbols: {bad:?}"));
    }
    println!(
        "capi: nm -u: {} undefined symbols, all from {:?}",
        undef.lines().count(),
        seen
    );
    let def = run_output(Command::new("nm").args(["-D", "--defined-only"]).arg(so))?;
    let exported: BTreeSet<String> = String::from_utf8_lossy(&def.stdout)
        .lines()
        .filter_map(|l| l.split_whitespace().last().map(str::to_string))
        .collect();
    let header = fs::read_to_string(root.join(HEADER)).map_err(|e| format!("{HEADER}: {e}"))?;
    let declared = declared_functions(&header);
    if exported != declared {
        let extra: Vec<_> = exported.difference(&declared).collect();
        let missing: Vec<_> = declared.difference(&exported).collect();
        return Err(format!(
            "nm -D --defined-only differs from the header: extra {extra:?}, missing {missing:?}"
        ));
    }
    println!(
        "capi: nm -D --defined-only: exactly the {} functions of the header",
        exported.len()
    );
    Ok(())
}

/// Checks that every declaration of the header (macro, type, field, enumerator,
/// function) follows a doc comment; returns how many were checked.
fn documented(header: &str) -> Result<usize, String> {
    let mut prev = "";
    let mut n = 0;
    let mut missing = Vec::new();
    for (i, line) in header.lines().enumerate() {
        let l = line.trim();
        if l.is_empty() {
            continue;
        }
        let is_decl = (l.starts_with("#define COMANIP_") && l != "#define COMANIP_H")
            || l.starts_with("typedef ")
            || l.starts_with("enum ")
            || (l.starts_with("COMANIP_") && l.contains(" = "))
            || ((l.starts_with("comanip_status ")
                || l.starts_with("size_t ")
                || l.starts_with("const char *"))
                && l.contains('('))
            || (line.starts_with("    ")
                && l.ends_with(';')
                && !l.ends_with(");")
                && !l.starts_with('*')
                && !l.starts_with("//"));
        if is_decl {
            n += 1;
            // cbindgen's own C/C++ enum typedef boilerplate sits inside #if blocks.
            if !(prev.ends_with("*/") || prev.starts_with('#')) {
                missing.push(format!("{}: {l}", i + 1));
            }
        }
        prev = l;
    }
    if missing.is_empty() {
        Ok(n)
    } else {
        Err(format!(
            "{HEADER}: items without a doc comment:\n{}",
            missing.join("\n")
        ))
    }
}

/// Names of the functions declared in the header (`... comanip_x(`).
fn declared_functions(header: &str) -> BTreeSet<String> {
    let mut set = BTreeSet::new();
    for line in header.lines() {
        let l = line.trim_start();
        if l.starts_with('*') || l.starts_with("/*") || l.starts_with('#') {
            continue;
        }
        if let Some(p) = l.find('(') {
            if let Some(name) = l[..p].split_whitespace().last() {
                let name = name.trim_start_matches('*');
                if name.starts_with("comanip_") {
                    set.insert(name.to_string());
                }
            }
        }
    }
    set
}

fn generate_header(root: &Path) -> Result<String, String> {
    let crate_dir = root.join("c-api");
    let config = cbindgen::Config::from_file(crate_dir.join("cbindgen.toml"))
        .map_err(|e| format!("cbindgen.toml: {e}"))?;
    let bindings = cbindgen::Builder::new()
        .with_crate(&crate_dir)
        .with_config(config)
        .generate()
        .map_err(|e| format!("cbindgen: {e}"))?;
    let mut buf = Vec::new();
    bindings.write(&mut buf);
    String::from_utf8(buf).map_err(|e| e.to_string())
}

/// The paper-3 fleet file as a C function filling a `comanip_fleet_t`.
fn generate_fleet_header(root: &Path) -> Result<String, String> {
    let fleet = comanip_fleet::load(&root.join(FLEET_TOML)).map_err(|e| e.to_string())?;
    let num = |x: f64| format!("{x:?}");
    Ok(format!(
        "/* Generated by `cargo xtask capi-header` from {FLEET_TOML}; do not edit. */\n\
         /** @file paper3_fleet.h\n * @brief The `{}` fleet as C structs (same values the Rust loader reads). */\n\
         #ifndef PAPER3_FLEET_H\n#define PAPER3_FLEET_H\n\n#include \"comanip.h\"\n#include <math.h>\n\n\
         /** Control period, s ([simulation] step). */\n#define PAPER3_STEP {}\n\
         /** Simulated duration, s ([simulation] duration). */\n#define PAPER3_DURATION {}\n\
         /** Number of steps PAPER3_DURATION / PAPER3_STEP. */\n#define PAPER3_N_STEPS {}\n\n\
         /** Fills `*f` with the fleet. */\nstatic void paper3_fleet(comanip_fleet_t *f)\n{{\n    comanip_fleet_defaults(f);\n\
         {}}}\n\n#endif /* PAPER3_FLEET_H */\n",
        fleet.name,
        num(fleet.step()),
        num(fleet.duration()),
        (fleet.duration() / fleet.step()).round() as u64,
        crate::capi_gen::fleet_assignments(&fleet),
    ))
}

fn write(path: &Path, text: &str) -> Result<(), String> {
    if let Some(dir) = path.parent() {
        fs::create_dir_all(dir).map_err(|e| format!("{}: {e}", dir.display()))?;
    }
    fs::write(path, text).map_err(|e| format!("{}: {e}", path.display()))
}

fn which(tool: &str) -> bool {
    Command::new(tool)
        .arg("--version")
        .output()
        .map(|o| o.status.success())
        .unwrap_or(false)
}

/// The C source of the example in the header's file comment (between `@code`
/// and `@endcode`).
fn header_example_code(header: &str) -> Result<String, String> {
    let body = header
        .split("@code")
        .nth(1)
        .and_then(|s| s.split("@endcode").next())
        .ok_or("the header has no @code example")?;
    Ok(body
        .lines()
        .map(|l| l.trim_start().strip_prefix('*').unwrap_or(l))
        .map(|l| l.strip_prefix(' ').unwrap_or(l))
        .collect::<Vec<_>>()
        .join("\n"))
}

/// The example in the header's file comment (between `@code` and `@endcode`),
/// compiled as C99 against the shared library and run: it must exit 0.
fn header_example(header: &str, include: &Path, rel: &Path, out: &Path) -> Result<(), String> {
    let code = header_example_code(header)?;
    let src = out.join("header_example.c");
    write(&src, &code)?;
    let bin = out.join("header_example");
    run_output(
        Command::new("gcc")
            .args(["-std=c99", "-O1"])
            .args(CFLAGS)
            .arg("-I")
            .arg(include)
            .arg(&src)
            .arg("-o")
            .arg(&bin)
            .arg("-L")
            .arg(rel)
            .arg(format!("-Wl,-rpath,{}", rel.display()))
            .args(["-lcomanip_capi", "-lm"]),
    )?;
    run_output(Command::new(&bin).env_remove("LD_LIBRARY_PATH"))?;
    println!("capi: the header's example compiles and runs");
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::thousands;

    #[test]
    fn thousands_groups_digits_by_three() {
        assert_eq!(thousands(0), "0");
        assert_eq!(thousands(999), "999");
        assert_eq!(thousands(1000), "1,000");
        assert_eq!(thousands(128_688), "128,688");
        assert_eq!(thousands(1_234_567), "1,234,567");
    }
}
