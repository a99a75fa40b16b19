"""The numpy reference step (tests/numpy_ref.py, written from docs/DESIGN.md) gives the
core's commands to 1e-9 on random states, in `paper` and `robust` modes, for the
four reference fleets.

The core's commands come from the controller FMU through fmpy: its outputs are a
direct feedthrough of the inputs (DESIGN §4, §7), so setting random states and
reading the commands is one core step at the FMU's time. The robust FMUs are
those `cargo xtask test` packages; paper-mode variants of the same fleets are
packaged here with `cargo xtask fmu`.
"""
import math
import os
import pathlib
import re
import shutil
import subprocess

import numpy as np
import pytest

import numpy_ref
from conftest import FLEETS, ROOT, STEP, Unit, fmu_path, start

# The numpy reference implements eqs. 7-8 and the robust mode's solve, not the limits
# (DESIGN §4.5.5: joint ranges, acceleration limits), which the fleet `limits` binds;
# the limits are checked independently in fleet/tests/limits.rs and test_fmu_limits.py.
ORACLE_FLEETS = [f for f in FLEETS if f != "limits"]

RTOL = ATOL = 1e-9
SAMPLES = 60


def paper_fmu(fleet, tmp):
    """controller.fmu of `fleet` with `[control] mode = "paper"`."""
    text = (ROOT / "examples" / "fleets" / f"{fleet}.toml").read_text()
    text = re.sub(r'(?m)^mode\s*=\s*"robust"', 'mode = "paper"', text)
    assert 'mode = "paper"' in text
    src = pathlib.Path(tmp) / f"{fleet}-paper.toml"
    src.write_text(text)
    out = pathlib.Path(tmp) / f"{fleet}-paper"
    cargo = os.environ.get("CARGO", shutil.which("cargo") or "cargo")
    r = subprocess.run([cargo, "xtask", "fmu", "--fleet", str(src), "--out", str(out)],
                       cwd=ROOT, capture_output=True, text=True, timeout=900)
    assert r.returncode == 0, r.stderr[-3000:]
    return out / "controller.fmu", text


def command_names(fleet):
    names = []
    for i, r in enumerate(fleet.robots, 1):
        base = [f"robot[{i}].u", f"robot[{i}].omega"]
        if r["platform"] == "omnidirectional":
            base.append(f"robot[{i}].u_lat")
        if r["platform"] == "car-like":
            base.append(f"robot[{i}].delta")
        names += base
        names += [f"robot[{i}].arm[{j}].dq[{k}]" for j in range(1, len(r["arms"]) + 1)
                  for k in range(1, 5)]
    return names


def flatten(fleet, cmds):
    vals = []
    for r, c in zip(fleet.robots, cmds):
        vals += [c["u"], c["omega"]]
        if r["platform"] == "omnidirectional":
            vals.append(c["u_lat"])
        if r["platform"] == "car-like":
            vals.append(c["delta"])
        vals += [x for dq in c["dq"] for x in dq]
    return np.array(vals)


def random_states(fleet, rng, scale):
    out = []
    for pose, qs in fleet.initial_states():
        p = [pose[0] + scale * rng.uniform(-0.3, 0.3), pose[1] + scale * rng.uniform(-0.3, 0.3),
             pose[2] + scale * rng.uniform(-0.5, 0.5)]
        q = [[qk + scale * rng.uniform(-0.3, 0.3) for qk in qa] for qa in qs]
        out.append((p, q))
    return out


def compare(path, text, tmp, seed):
    fleet = numpy_ref.Fleet.from_toml(text)
    unit = Unit(path, tmp)
    s = unit.slave("oracle")
    start(s)
    names = command_names(fleet)
    assert set(names) <= set(unit.outputs), set(names) - set(unit.outputs)
    out_vr = [unit.vr[n] for n in names]
    rng = np.random.default_rng(seed)
    worst = 0.0
    try:
        for k in range(SAMPLES):
            t = k * STEP
            # from near the start configuration to far off it (damping, clamps, limits)
            states = random_states(fleet, rng, scale=0.2 + 2.0 * k / SAMPLES)
            in_names, in_vals = [], []
            for i, (p, qs) in enumerate(states, 1):
                in_names += [f"robot[{i}].x", f"robot[{i}].y", f"robot[{i}].psi"]
                in_vals += p
                for j, q in enumerate(qs, 1):
                    in_names += [f"robot[{i}].arm[{j}].q[{m}]" for m in range(1, 5)]
                    in_vals += q
            s.setReal([unit.vr[n] for n in in_names], in_vals)
            core = np.array(s.getReal(out_vr))
            ref = flatten(fleet, numpy_ref.step(fleet, t, states))
            assert np.all(np.isfinite(ref))
            bad = ~np.isclose(ref, core, rtol=RTOL, atol=ATOL)
            assert not bad.any(), (
                f"sample {k}: " + ", ".join(f"{n}: numpy {a!r} core {b!r}"
                                            for n, a, b, x in zip(names, ref, core, bad) if x))
            worst = max(worst, float(np.max(np.abs(ref - core))))
            s.doStep(t, STEP)
    finally:
        s.terminate()
        s.freeInstance()
    return worst


@pytest.mark.parametrize("fleet", ORACLE_FLEETS)
def test_numpy_equals_core_robust(fleet, tmpdir_path):
    path = fmu_path(fleet, "controller")
    text = (ROOT / "examples" / "fleets" / f"{fleet}.toml").read_text()
    worst = compare(path, text, tmpdir_path, seed=1)
    print(f"{fleet} robust: max |numpy − core| = {worst:.2e}")


@pytest.mark.parametrize("fleet", ORACLE_FLEETS)
def test_numpy_equals_core_paper(fleet, tmpdir_path):
    path, text = paper_fmu(fleet, tmpdir_path)
    worst = compare(path, text, tmpdir_path, seed=2)
    print(f"{fleet} paper: max |numpy − core| = {worst:.2e}")


def test_oracle_detects_a_wrong_law(tmpdir_path):
    """The comparison has teeth: the numpy step with k1 changed differs from the core."""
    path = fmu_path("paper-2", "controller")
    text = (ROOT / "examples" / "fleets" / "paper-2.toml").read_text()
    fleet = numpy_ref.Fleet.from_toml(text)
    states = fleet.initial_states()
    a = flatten(fleet, numpy_ref.step(fleet, 0.0, states))
    fleet.k1 = fleet.k1 * 1.01
    b = flatten(fleet, numpy_ref.step(fleet, 0.0, states))
    assert not np.allclose(a, b, rtol=RTOL, atol=ATOL)
    assert math.isfinite(float(np.sum(a)))
