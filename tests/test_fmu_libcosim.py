"""Second importer: OSP libcosim (libcosimpy, in a subprocess) closes the same loop
with its own connections (one-step delay each). Compared with an fmpy run of the
same Jacobi scheme, and held to the convergence bars."""
import subprocess
import sys

import numpy as np
import pytest

from conftest import FLEETS, ROOT, STEP, Unit, bar, closed_loop, error_bars, fmu_path, read_csv

DURATION = 30.0
# libcosim and the fmpy Jacobi master agree to rounding; the stated tolerance
# leaves room for libcosim's integer-nanosecond clock.
TOL = 1e-9

pytest.importorskip("libcosimpy")


@pytest.mark.parametrize("fleet", FLEETS)
def test_libcosim_closed_loop(fleet, tmp_path, tmpdir_path):
    out = tmp_path / "libcosim.csv"
    r = subprocess.run([sys.executable, str(ROOT / "tests" / "libcosim_run.py"),
                        str(fmu_path(fleet, "controller")), str(fmu_path(fleet, "plant")),
                        str(STEP), str(DURATION), str(out)],
                       capture_output=True, text=True, timeout=600)
    assert r.returncode == 0, r.stderr[-3000:]
    lc = read_csv(out)
    ctrl = Unit(fmu_path(fleet, "controller"), tmpdir_path)
    plant = Unit(fmu_path(fleet, "plant"), tmpdir_path)
    names = [n for n in lc if n != "time"]
    ref = closed_loop(ctrl, plant, DURATION, delayed=True, record=names)
    # libcosim records after steps 1..n; fmpy samples t_0..t_n
    diff = max(float(np.max(np.abs(lc[n] - ref[n][1:]))) for n in names)
    lin, ang = error_bars(ctrl, {n: lc[n] for n in names}, fleet)
    print(f"\n{fleet}: libcosim vs fmpy (delayed) max |diff| = {diff:.3e}; "
          f"final formation error {lin:.2e} m, {ang:.2e} rad (bar {bar(fleet)})")
    assert lin < bar(fleet) and ang < bar(fleet)
    assert diff < TOL
