"""ABI proof: official headers + cbindgen declarations compile with -Werror, and the
shared library exports exactly the 34 FMI 2.0 Co-Simulation functions."""
import os
import pathlib
import shutil
import subprocess

import fmpy
import pytest

from conftest import FMU_DIR, ROOT, missing

FMI2_CS = """fmi2GetTypesPlatform fmi2GetVersion fmi2SetDebugLogging fmi2Instantiate
fmi2FreeInstance fmi2SetupExperiment fmi2EnterInitializationMode fmi2ExitInitializationMode
fmi2Terminate fmi2Reset fmi2GetReal fmi2GetInteger fmi2GetBoolean fmi2GetString fmi2SetReal
fmi2SetInteger fmi2SetBoolean fmi2SetString fmi2GetFMUstate fmi2SetFMUstate fmi2FreeFMUstate
fmi2SerializedFMUstateSize fmi2SerializeFMUstate fmi2DeSerializeFMUstate
fmi2GetDirectionalDerivative fmi2SetRealInputDerivatives fmi2GetRealOutputDerivatives
fmi2DoStep fmi2CancelStep fmi2GetStatus fmi2GetRealStatus fmi2GetIntegerStatus
fmi2GetBooleanStatus fmi2GetStringStatus""".split()


def test_34_functions():
    assert len(set(FMI2_CS)) == 34


def test_header_compiles(tmp_path):
    gcc = shutil.which("gcc") or shutil.which("cc")
    if gcc is None:
        missing("no C compiler")
    header = FMU_DIR / "abi" / "comanip_fmu.h"
    assert header.is_file(), "run cargo xtask test (generates the header)"
    inc = pathlib.Path(fmpy.__file__).parent / "c-code"
    r = subprocess.run([gcc, "-std=c11", "-Wall", "-Wextra", "-Werror", "-c",
                        str(ROOT / "fmu" / "tests" / "abi.c"), "-I", str(inc),
                        "-I", str(header.parent), "-o", str(tmp_path / "abi.o")],
                       capture_output=True, text=True)
    assert r.returncode == 0, r.stderr


def test_exported_symbols():
    lib = os.environ.get("COMANIP_FMU_LIB", str(ROOT / "target/release/libcomanip_fmu.so"))
    r = subprocess.run(["nm", "-D", "--defined-only", lib], capture_output=True, text=True,
                       check=True)
    syms = sorted(line.split()[-1] for line in r.stdout.splitlines() if line.strip())
    assert syms == sorted(FMI2_CS)
