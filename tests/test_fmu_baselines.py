"""Regression baselines: per fleet, the fmpy closed loop sampled every second over
30 s (formation errors, V, end-effector 1) in tests/baselines/<fleet>.csv.
Tolerance: 1e-8 absolute per value (the loop equals the native one to ~1e-14;
the tolerance leaves room for libm differences between machines).
`cargo xtask bless` (COMANIP_BLESS=1) rewrites the files and prints what changed."""
import os

import numpy as np
import pytest

from conftest import FLEETS, ROOT, Unit, closed_loop, fmu_path, read_csv

TOL = 1e-8
DURATION = 30.0
EVERY = 100  # samples (1 s at 10 ms)
BASE = ROOT / "tests" / "baselines"


def compute(fleet, tmp):
    ctrl = Unit(fmu_path(fleet, "controller"), tmp)
    plant = Unit(fmu_path(fleet, "plant"), tmp)
    names = [n for n in ctrl.outputs if n.startswith("formation.error[")]
    names += ["formation.V", "ee[1].x", "ee[1].y", "ee[1].z"]
    res = closed_loop(ctrl, plant, DURATION, record=names)
    return {k: v[::EVERY] for k, v in res.items()}


def write(path, res):
    cols = list(res)
    with open(path, "w") as f:
        f.write(",".join(cols) + "\n")
        for i in range(len(res["time"])):
            f.write(",".join("%.12e" % res[c][i] for c in cols) + "\n")


@pytest.mark.parametrize("fleet", FLEETS)
def test_baseline(fleet, tmpdir_path):
    res = compute(fleet, tmpdir_path)
    path = BASE / f"{fleet}.csv"
    if os.environ.get("COMANIP_BLESS"):
        BASE.mkdir(exist_ok=True)
        if path.is_file():
            old = read_csv(path)
            changed = []
            for k, v in res.items():
                if k not in old or len(old[k]) != len(v):
                    changed.append(f"{k}: new column or length")
                else:
                    d = float(np.max(np.abs(old[k] - v)))
                    if d > 0:
                        changed.append(f"{k}: max |change| {d:.3e}")
            print(f"\n{fleet}: " + ("; ".join(changed) if changed else "unchanged"))
        else:
            print(f"\n{fleet}: new baseline")
        write(path, res)
        return
    assert path.is_file(), f"{path} missing: run `cargo xtask bless`"
    old = read_csv(path)
    assert set(old) == set(res), "columns changed: run `cargo xtask bless` if intended"
    for k, v in res.items():
        assert len(old[k]) == len(v)
        d = float(np.max(np.abs(old[k] - v)))
        assert d <= TOL, f"{fleet} {k}: differs from the baseline by {d:.3e} (> {TOL})"
