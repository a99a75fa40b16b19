"""controller.fmu ↔ plant.fmu in a small fmpy master (names matched automatically):
equal to the native Rust closed loop to 1e-9 and meeting the convergence bars."""
import numpy as np
import pytest

from conftest import FLEETS, FMU_DIR, Unit, bar, closed_loop, error_bars, error_names, fmu_path, read_csv

DURATION = 30.0


@pytest.mark.parametrize("fleet", FLEETS)
def test_closed_loop_matches_native(fleet, tmpdir_path):
    ctrl = Unit(fmu_path(fleet, "controller"), tmpdir_path)
    plant = Unit(fmu_path(fleet, "plant"), tmpdir_path)
    native = read_csv(FMU_DIR / fleet / "native.csv")
    # every native column that is an FMU variable: states, commands, ee, formation
    names = [n for n in native if n in ctrl.vr or n in plant.vr]
    assert len(names) >= len(ctrl.outputs), "native CSV lacks FMU variables"
    res = closed_loop(ctrl, plant, DURATION, record=names)
    assert len(res["time"]) == len(native["time"])
    worst = max(float(np.max(np.abs(res[n] - native[n]))) for n in names)
    lin, ang = error_bars(ctrl, res, fleet)
    print(f"\n{fleet}: fmpy vs native max |diff| = {worst:.3e}; "
          f"final formation error {lin:.2e} m, {ang:.2e} rad (bar {bar(fleet)})")
    assert worst < 1e-9
    assert lin < bar(fleet) and ang < bar(fleet)
    # it starts off the formation and converges
    e0 = max(abs(res[n][0]) for n in error_names(ctrl))
    assert e0 > 0.05
