"""FMI misuse under valgrind memcheck.

`fmi_misuse_driver.c` dlopen()s an FMU's shared library and calls every fmi2
function in every reachable state (the FMI 2.0 CS state table), with NULL
arguments, invalid value references, NaN/Inf, zero/negative/NaN steps, steps after
an error, free after an error, bad and truncated serialized states, and many
instances in threads. It runs natively, then under
`valgrind --error-exitcode=1 --leak-check=full --errors-for-leak-kinds=definite`:
0 errors and 0 bytes definitely lost required. A C driver rather than pytest under
valgrind: CPython under memcheck is slow and noisy.

Skips (with the reason) when no C compiler is found, and the valgrind half when
valgrind is not installed (CI: `apt-get install valgrind gcc`).
"""
import os
import pathlib
import re
import shutil
import subprocess

import pytest

from conftest import Unit, fmu_path, missing

HERE = pathlib.Path(__file__).resolve().parent
DRIVER_C = HERE / "fmi_misuse_driver.c"


@pytest.fixture(scope="module")
def driver(tmp_path_factory):
    cc = shutil.which(os.environ.get("CC", "cc")) or shutil.which("gcc")
    if not cc:
        missing("no C compiler (set CC or install gcc)")
    import fmpy
    inc = pathlib.Path(fmpy.__file__).parent / "c-code"
    exe = tmp_path_factory.mktemp("driver") / "fmi_misuse_driver"
    subprocess.run([cc, "-std=c11", "-D_GNU_SOURCE", "-O1", "-g", "-Wall", "-Wextra", "-Werror",
                    f"-I{inc}", str(DRIVER_C), "-o", str(exe), "-ldl", "-lpthread", "-lm"],
                   check=True)
    return exe


# (fleet, kind, input, output, tunable parameter or None)
CASES = [
    ("paper-3", "controller", "robot[1].x", "robot[1].u", "gains.k1"),
    ("paper-3", "plant", "robot[1].u", "robot[1].x", None),
    ("dual-arm", "controller", "robot[1].arm[2].q[3]", "robot[1].arm[2].dq[3]", "gains.k2"),
]


def args(unit, inp, out, par, threads):
    so = pathlib.Path(unit.dir) / "binaries" / "linux64" / (unit.md.coSimulation.modelIdentifier + ".so")
    uri = (pathlib.Path(unit.dir) / "resources").as_uri()
    return [str(so), unit.md.guid, uri, str(unit.vr[inp]), str(unit.vr[out]),
            str(unit.vr[par]) if par else "-1", str(threads)]


@pytest.mark.parametrize("fleet,kind,inp,out,par", CASES)
def test_misuse_driver_native(driver, tmpdir_path, fleet, kind, inp, out, par):
    u = Unit(fmu_path(fleet, kind), tmpdir_path)
    r = subprocess.run([str(driver)] + args(u, inp, out, par, 16), capture_output=True, text=True,
                       timeout=300)
    assert r.returncode == 0, r.stdout + r.stderr
    assert re.search(r"misuse driver: \d+ checks, 0 failures", r.stdout), r.stdout


@pytest.mark.parametrize("fleet,kind,inp,out,par", CASES)
def test_misuse_driver_under_valgrind(driver, tmpdir_path, fleet, kind, inp, out, par):
    vg = shutil.which("valgrind")
    if not vg:
        missing("valgrind not installed (apt-get install valgrind)")
    u = Unit(fmu_path(fleet, kind), tmpdir_path)
    cmd = [vg, "--tool=memcheck", "--error-exitcode=99", "--leak-check=full",
           "--errors-for-leak-kinds=definite", "--show-leak-kinds=definite",
           str(driver)] + args(u, inp, out, par, 4)
    r = subprocess.run(cmd, capture_output=True, text=True, timeout=900)
    log = r.stdout + r.stderr
    assert r.returncode == 0, log[-6000:]
    assert "ERROR SUMMARY: 0 errors" in r.stderr, r.stderr[-4000:]
    m = re.search(r"definitely lost: ([\d,]+) bytes", r.stderr)
    assert m is None or m.group(1) == "0", r.stderr[-4000:]
    assert re.search(r"misuse driver: \d+ checks, 0 failures", r.stdout), r.stdout
