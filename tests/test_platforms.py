"""The shipped binaries on their platforms (`cargo xtask test platforms`).

A small C master (cosim_master.c, against the official fmi2 headers) built with gcc
runs the closed loop of the unpacked linux64 binaries; built with mingw-w64 it runs
the win64 DLLs under wine (headless, a prefix inside target/, plus the test-only
bcryptprimitives.dll shim that wine 8 lacks — never shipped). Both trajectories
must agree to 1e-12, and the linux64 one must equal fmpy's closed loop. Then what
the binaries need and carry: GLIBC symbol versions ≤ 2.17, NEEDED only glibc's
libraries, DLL imports only Windows system DLLs, exactly the fmi2* exports, no
debug sections, no build path; FMU size; and byte-identical FMUs from a second
build from scratch.
"""
import datetime
import os
import pathlib
import re
import shutil
import subprocess
import zipfile

import fmpy
import numpy as np
import pytest

from conftest import FLEETS, FMU_DIR, ROOT, Unit, closed_loop, fmu_path, missing, read_csv
from test_fmu_abi import FMI2_CS

HERE = pathlib.Path(__file__).resolve().parent
WORK = FMU_DIR.parent / "platforms"
DURATION = 60.0
STEP = 0.01
TOL = 1e-12
GLIBC_MAX = (2, 17)
# glibc's own libraries (x86_64): what a glibc-2.17 system is sure to have.
GLIBC_LIBS = {"libc.so.6", "libm.so.6", "libpthread.so.0", "libdl.so.2", "librt.so.1",
              "ld-linux-x86-64.so.2"}
# DLLs of every Windows 10+ installation (the C runtime, kernel, sockets, profile API,
# the API set for WaitOnAddress, ProcessPrng's home).
WINDOWS_DLLS = {"kernel32.dll", "ntdll.dll", "msvcrt.dll", "userenv.dll", "ws2_32.dll",
                "advapi32.dll", "bcryptprimitives.dll", "api-ms-win-core-synch-l1-2-0.dll"}
MINGW = "x86_64-w64-mingw32-gcc"
MINGW_OBJDUMP = "x86_64-w64-mingw32-objdump"


def tool(name, package):
    path = shutil.which(name)
    if not path:
        missing(f"{name} not found (Debian package {package})")
    return path


def sh(cmd, **kw):
    r = subprocess.run(cmd, capture_output=True, text=True, **kw)
    assert r.returncode == 0, f"{cmd}: {r.stdout[-2000:]}{r.stderr[-4000:]}"
    return r.stdout


@pytest.fixture(scope="module")
def work():
    WORK.mkdir(parents=True, exist_ok=True)
    return WORK


@pytest.fixture(scope="module")
def unpacked(work):
    """fleet → {"controller": dir, "plant": dir}: the FMUs unzipped (the masters
    unpack nothing)."""
    out = {}
    for fleet in FLEETS:
        out[fleet] = {}
        for kind in ("controller", "plant"):
            # a space and a non-ASCII letter: the resource URIs are percent-encoded
            d = work / "unpacked fmus (ü)" / fleet / kind
            shutil.rmtree(d, ignore_errors=True)
            with zipfile.ZipFile(fmu_path(fleet, kind)) as z:
                z.extractall(d)
            out[fleet][kind] = d
    return out


@pytest.fixture(scope="module")
def masters(work):
    """(linux master, win64 master .exe, directory of the test-only shim DLL)."""
    inc = pathlib.Path(fmpy.__file__).parent / "c-code"
    warn = ["-std=c99", "-O2", "-Wall", "-Wextra", "-Werror", f"-I{inc}"]
    gcc = tool("gcc", "gcc")
    linux = work / "cosim_master"
    sh([gcc, *warn, "-D_DEFAULT_SOURCE", str(HERE / "cosim_master.c"), "-ldl", "-lm",
        "-o", str(linux)])
    mingw = tool(MINGW, "gcc-mingw-w64-x86-64")
    exe = work / "cosim_master.exe"
    sh([mingw, *warn, "-municode", "-static-libgcc", str(HERE / "cosim_master.c"), "-o", str(exe)])
    shim = work / "shim"
    shim.mkdir(exist_ok=True)
    sh([mingw, "-shared", "-O2", "-Wall", "-Wextra", "-Werror",
        str(HERE / "bcryptprimitives_shim.c"), "-ladvapi32", "-o",
        str(shim / "bcryptprimitives.dll")])
    return linux, exe, shim


@pytest.fixture(scope="module")
def wine(work, masters):
    """A runner of Windows programs: wine, headless, its prefix in target/."""
    exe = tool("wine", "wine")
    prefix = work / "wineprefix"
    env = dict(os.environ, WINEDEBUG="-all", WINEPREFIX=str(prefix), DISPLAY="",
               WINEDLLOVERRIDES="mscoree,mshtml=")
    shim = masters[2]

    def run(args, with_shim=True):
        e = dict(env)
        if with_shim:
            e["WINEPATH"] = "Z:" + str(shim).replace("/", "\\")
        return subprocess.run([exe, *map(str, args)], capture_output=True, text=True, env=e,
                              timeout=600)

    yield run
    server = shutil.which("wineserver")
    if server:
        subprocess.run([server, "-k"], env=env, capture_output=True)


def run_linux(masters, dirs, out, *extra):
    r = subprocess.run([str(masters[0]), str(dirs["controller"]), str(dirs["plant"]), str(STEP),
                        str(DURATION), str(out), *extra], capture_output=True, text=True,
                       timeout=600)
    assert r.returncode == 0, r.stdout + r.stderr[-4000:]
    return read_csv(out)


def max_diff(a, b):
    assert list(a) == list(b), "different columns"
    assert len(a["time"]) == len(b["time"]) == int(round(DURATION / STEP)) + 1
    return max(float(np.max(np.abs(a[k] - b[k]))) for k in a)


@pytest.mark.parametrize("fleet", FLEETS)
def test_linux64_master_equals_fmpy(fleet, masters, unpacked, work, tmpdir_path):
    got = run_linux(masters, unpacked[fleet], work / f"{fleet}-linux64.csv")
    ctrl = Unit(fmu_path(fleet, "controller"), tmpdir_path)
    plant = Unit(fmu_path(fleet, "plant"), tmpdir_path)
    c_out = ctrl.outputs
    p_out = [n for n in plant.outputs if n not in c_out]  # ee[*] are on both sides
    ref = closed_loop(ctrl, plant, DURATION, step=STEP, record=c_out + p_out)
    cols = [("controller." + n, n) for n in c_out] + [("plant." + n, n) for n in p_out]
    assert len(got["time"]) == len(ref["time"])
    diff = max(float(np.max(np.abs(got[c] - ref[n]))) for c, n in cols)
    diff = max(diff, float(np.max(np.abs(got["time"] - ref["time"]))))
    print(f"\n{fleet}: C master (linux64) vs fmpy max |diff| = {diff:.3e} "
          f"over {len(cols)} outputs, {len(got['time'])} samples")
    assert diff <= TOL


@pytest.mark.parametrize("fleet", FLEETS)
def test_win64_under_wine_equals_linux64(fleet, masters, unpacked, wine, work):
    lin = work / f"{fleet}-linux64.csv"
    if not lin.is_file():
        run_linux(masters, unpacked[fleet], lin)
    out = work / f"{fleet}-win64.csv"
    d = unpacked[fleet]
    r = wine([masters[1], d["controller"], d["plant"], STEP, DURATION, out])
    assert r.returncode == 0, r.stdout + r.stderr[-4000:]
    # the fleet came through the file:///Z:/… URI (percent-decoded), not the fallback
    found = re.findall(r"controller instance from (.*)", r.stderr)
    where = f"/unpacked fmus (ü)/{fleet}/controller/resources\\fleet.toml"
    assert found and found[0].startswith("Z:/") and found[0].endswith(where), r.stderr[-2000:]
    diff = max_diff(read_csv(out), read_csv(lin))
    same = out.read_bytes() == lin.read_bytes()
    print(f"\n{fleet}: win64 (wine) vs linux64 max |diff| = {diff:.3e}"
          f"{' (byte-identical CSV)' if same else ''}")
    assert diff <= TOL


def test_win64_finds_its_own_resources(masters, unpacked, wine, work):
    """fmuResourceLocation NULL: the DLL finds resources/ from its own path
    (GetModuleHandleExW + GetModuleFileNameW); same trajectory."""
    fleet = "paper-3"
    d = unpacked[fleet]
    out = work / f"{fleet}-win64-null.csv"
    r = wine([masters[1], d["controller"], d["plant"], STEP, DURATION, out, "null"])
    assert r.returncode == 0, r.stdout + r.stderr[-4000:]
    found = re.findall(r"plant instance from (.*)", r.stderr)
    assert found and found[0].endswith("\\plant\\resources\\fleet.toml"), r.stderr[-2000:]
    lin = work / f"{fleet}-linux64-null.csv"
    diff = max_diff(read_csv(out), run_linux(masters, d, lin, "null"))
    assert diff <= TOL


def test_win64_needs_only_the_shim_wine_lacks(masters, unpacked, wine, work):
    """Without the test-only bcryptprimitives.dll, wine 8 cannot load the DLL (real
    Windows 10+ has it); the shim is not in the FMU."""
    d = unpacked["paper-2"]
    r = wine([masters[1], d["controller"], d["plant"], STEP, 0.1, work / "noshim.csv"],
             with_shim=False)
    assert r.returncode == 2 and "cannot load" in r.stderr, r.stderr[-2000:]
    with zipfile.ZipFile(fmu_path("paper-2", "controller")) as z:
        assert not [n for n in z.namelist() if "bcrypt" in n.lower()]


def binary(fleet, kind, platform, unpacked):
    ext = {"linux64": ".so", "win64": ".dll"}[platform]
    return unpacked[fleet][kind] / "binaries" / platform / f"{kind}{ext}"


def test_glibc_ceiling(unpacked):
    so = binary("paper-3", "controller", "linux64", unpacked)
    out = sh([tool("objdump", "binutils"), "-T", str(so)])
    versions = {tuple(int(x) for x in v.split(".")) for v in re.findall(r"GLIBC_([0-9.]+)", out)}
    assert versions, "no GLIBC symbol versions found"
    top = max(versions)
    print(f"\nlinux64: highest GLIBC symbol version {'.'.join(map(str, top))}")
    assert top <= GLIBC_MAX


def test_needed_and_imports(unpacked):
    so = binary("paper-3", "plant", "linux64", unpacked)
    needed = set(re.findall(r"NEEDED\s+(\S+)", sh([tool("objdump", "binutils"), "-p", str(so)])))
    dll = binary("paper-3", "plant", "win64", unpacked)
    dump = sh([tool(MINGW_OBJDUMP, "binutils-mingw-w64-x86-64"), "-p", str(dll)])
    imports = set(re.findall(r"DLL Name: (\S+)", dump))
    print(f"\nlinux64 NEEDED: {sorted(needed)}\nwin64 imports: {sorted(imports)}")
    assert needed and needed <= GLIBC_LIBS, needed - GLIBC_LIBS
    assert imports and {i.lower() for i in imports} <= WINDOWS_DLLS


def test_exports_exactly_fmi2(unpacked):
    so = binary("paper-4", "controller", "linux64", unpacked)
    out = sh([tool("nm", "binutils"), "-D", "--defined-only", str(so)])
    assert sorted(line.split()[-1] for line in out.splitlines() if line.strip()) == sorted(FMI2_CS)
    dll = binary("paper-4", "controller", "win64", unpacked)
    dump = sh([tool(MINGW_OBJDUMP, "binutils-mingw-w64-x86-64"), "-p", str(dll)])
    table = dump.split("[Ordinal/Name Pointer] Table", 1)[1].split("\n\n", 1)[0]
    names = re.findall(r"\[\s*\d+\]\s+(\S+)", table)
    assert sorted(names) == sorted(FMI2_CS)


def forbidden_paths():
    home = pathlib.Path.home()
    paths = {str(ROOT), str(home / ".cargo"), str(home / ".rustup"), "/root/", "/home/"}
    for var in ("CARGO_HOME", "RUSTUP_HOME"):
        if os.environ.get(var):
            paths.add(os.environ[var])
    sysroot = subprocess.run(["rustc", "--print", "sysroot"], capture_output=True, text=True,
                             cwd=ROOT).stdout.strip()
    if sysroot:
        paths.add(sysroot)
    return paths


@pytest.mark.parametrize("platform", ["linux64", "win64"])
def test_no_debug_info_and_no_build_paths(platform, unpacked):
    lib = binary("dual-arm", "controller", platform, unpacked)
    dump = MINGW_OBJDUMP if platform == "win64" else "objdump"
    sections = sh([tool(dump, "binutils"), "-h", str(lib)])
    assert ".debug" not in sections, "debug sections shipped"
    text = sh([tool("strings", "binutils"), "-n", "4", str(lib)])
    for p in forbidden_paths():
        assert p not in text, f"{lib.name} contains {p}"
    # what remains are remapped prefixes
    assert "/cargo/registry/" in text or "/comanip/" in text or "/rustc/" in text


def test_fmu_sizes():
    limit = 1.5e6
    sizes = {f"{fleet}/{kind}": fmu_path(fleet, kind).stat().st_size
             for fleet in FLEETS for kind in ("controller", "plant")}
    print("\nFMU sizes (bytes): " + ", ".join(f"{k} {v}" for k, v in sizes.items()))
    for k, v in sizes.items():
        assert v <= limit, f"{k}: {v} bytes > 1.5 MB"
        with zipfile.ZipFile(fmu_path(*k.split("/"))) as z:
            plats = {n.split("/")[1] for n in z.namelist() if n.startswith("binaries/")}
            assert plats == {"linux64", "win64"}
            assert all(i.compress_type == zipfile.ZIP_DEFLATED for i in z.infolist())


def test_reproducible_second_build(work):
    """A second build from scratch (another target directory, the same build time)
    gives byte-identical FMUs and SSP. Together with the build-path check above
    (nothing of this machine's paths in the binaries) this is what a rebuild
    elsewhere must also give."""
    xtask = os.environ.get("COMANIP_XTASK")
    if not xtask:
        missing("COMANIP_XTASK not set (cargo xtask test platforms sets it)")
    fleet = "paper-3"
    md = fmpy.read_model_description(str(fmu_path(fleet, "controller")))
    epoch = int(datetime.datetime.fromisoformat(md.generationDateAndTime).timestamp())
    target, out = work / "rebuild-target", work / "rebuild-out"
    shutil.rmtree(target, ignore_errors=True)
    shutil.rmtree(out, ignore_errors=True)
    env = dict(os.environ, CARGO_TARGET_DIR=str(target), SOURCE_DATE_EPOCH=str(epoch))
    r = subprocess.run([xtask, "fmu", "--fleet", f"examples/fleets/{fleet}.toml",
                        "--out", str(out)], cwd=ROOT, env=env, capture_output=True, text=True,
                       timeout=3000)
    assert r.returncode == 0, r.stderr[-4000:]
    for name in ("controller.fmu", "plant.fmu", "closed-loop.ssp"):
        a = (FMU_DIR / fleet / name).read_bytes()
        b = (out / name).read_bytes()
        assert a == b, f"{name} differs between the two builds"
    shutil.rmtree(target, ignore_errors=True)
