"""Shared helpers of the FMU tests: where the FMUs are, and a small fmpy master.

`cargo xtask test` packages the four reference fleets into
`$COMANIP_FMU_DIR/<fleet>/{controller,plant}.fmu` and writes the native Rust
closed loop of each to `<fleet>/native.csv` before running pytest.
"""
import os
import pathlib
import shutil
import tempfile

import numpy as np
import pytest
from fmpy import extract, read_model_description
from fmpy.fmi2 import FMU2Slave

ROOT = pathlib.Path(__file__).resolve().parent.parent
FMU_DIR = pathlib.Path(os.environ.get("COMANIP_FMU_DIR", ROOT / "target" / "fmu-test"))
# The reference fleets: every examples/fleets/*.toml (the Rust list
# comanip_fleet::REFERENCE_FLEETS is checked to name exactly these files).
FLEETS = sorted(p.stem for p in (ROOT / "examples" / "fleets").glob("*.toml"))
# fleets with a car-like robot: looser convergence bar (DESIGN §8 / core tests)
CAR_LIKE = {"paper-3", "paper-4"}
STEP = 0.01


def missing(why):
    """A prerequisite is missing: skip on a developer's machine, fail in CI (where
    .ci/run installs everything), so CI can never pass by skipping."""
    if os.environ.get("CI"):
        pytest.fail(f"{why} (CI must provide it)")
    pytest.skip(why)


def fmu_path(fleet, kind):
    p = FMU_DIR / fleet / f"{kind}.fmu"
    if not p.is_file():
        pytest.fail(f"{p} missing: run `cargo xtask test`, which packages it")
    return p


class Unit:
    """One extracted FMU with its model description and name → vr maps."""

    def __init__(self, path, tmp):
        self.path = str(path)
        self.md = read_model_description(self.path)
        self.dir = extract(self.path, unzipdir=tempfile.mkdtemp(dir=tmp))
        self.vr = {v.name: v.valueReference for v in self.md.modelVariables}
        self.var = {v.name: v for v in self.md.modelVariables}
        self.inputs = [v.name for v in self.md.modelVariables if v.causality == "input"]
        self.outputs = [v.name for v in self.md.modelVariables if v.causality == "output"]

    def slave(self, name, **kw):
        s = FMU2Slave(guid=self.md.guid, unzipDirectory=self.dir,
                      modelIdentifier=self.md.coSimulation.modelIdentifier,
                      instanceName=name, **kw)
        return s


@pytest.fixture(autouse=True)
def _keep_cwd():
    """fmpy changes directory while it loads a library; never let a test leave the
    process inside a temporary directory that is about to be deleted."""
    cwd = os.getcwd()
    yield
    os.chdir(cwd)


@pytest.fixture
def tmpdir_path():
    d = tempfile.mkdtemp()
    yield d
    shutil.rmtree(d, ignore_errors=True)


def start(slave, t0=0.0, params=None, unit=None):
    slave.instantiate()
    slave.setupExperiment(startTime=t0)
    slave.enterInitializationMode()
    if params:
        slave.setReal([unit.vr[k] for k in params], list(params.values()))
    slave.exitInitializationMode()


def read(unit, slave, names):
    """(name, value) of variables of any type, in `names` order (Reals and Integers)."""
    vals = {}
    for kind, get in (("Real", slave.getReal), ("Integer", slave.getInteger)):
        sel = [n for n in names if unit.var[n].type == kind]
        if sel:
            vals.update(zip(sel, get([unit.vr[n] for n in sel])))
    return [(n, vals[n]) for n in names]


def closed_loop(ctrl, plant, duration, step=STEP, delayed=False, record=None, tmp=None):
    """Controller ↔ plant, names matched automatically.

    delayed=False: DESIGN §4 sampling (plant outputs → controller inputs → controller
    outputs → plant inputs, then both step): equals the native loop.
    delayed=True: Jacobi scheme with the one-step delay of libcosim's connections
    (outputs read after every step are the other side's inputs in the next step);
    samples are taken right after each step, before the exchange, as libcosim's
    observers see them.
    Returns dict name → np.array over t_k = k·step, k = 0..n (values at t_k).
    """
    c_in = [n for n in ctrl.inputs if n in plant.outputs]
    p_in = [n for n in plant.inputs if n in ctrl.outputs]
    assert len(c_in) == len(ctrl.inputs), set(ctrl.inputs) - set(c_in)
    assert len(p_in) == len(plant.inputs), set(plant.inputs) - set(p_in)
    record = record or []
    c = ctrl.slave("controller")
    p = plant.slave("plant")
    start(c)
    start(p)
    cvr_in = [ctrl.vr[n] for n in c_in]
    pvr_out_for_c = [plant.vr[n] for n in c_in]
    cvr_out_for_p = [ctrl.vr[n] for n in p_in]
    pvr_in = [plant.vr[n] for n in p_in]
    rec_c = [n for n in record if n in ctrl.vr and ctrl.var[n].causality != "input"]
    rec_p = [n for n in record if n not in rec_c]
    n = int(round(duration / step))
    out = {k: [] for k in ["time"] + record}

    def sample(t):
        out["time"].append(t)
        for unit, s, names in ((ctrl, c, rec_c), (plant, p, rec_p)):
            for k, v in read(unit, s, names):
                out[k].append(v)

    if delayed:
        # initial exchange
        c.setReal(cvr_in, p.getReal(pvr_out_for_c))
        p.setReal(pvr_in, c.getReal(cvr_out_for_p))
    for k in range(n + 1):
        t = k * step
        if not delayed:
            c.setReal(cvr_in, p.getReal(pvr_out_for_c))
            p.setReal(pvr_in, c.getReal(cvr_out_for_p))
        if not delayed or k == 0:
            sample(t)
        if k == n:
            break
        c.doStep(t, step)
        p.doStep(t, step)
        if delayed:
            # what libcosim observes: outputs right after the step, before the exchange
            sample(t + step)
            ys = p.getReal(pvr_out_for_c)
            yc = c.getReal(cvr_out_for_p)
            c.setReal(cvr_in, ys)
            p.setReal(pvr_in, yc)
    for s in (c, p):
        s.terminate()
        s.freeInstance()
    return {k: np.array(v) for k, v in out.items()}


def error_names(unit):
    return [v.name for v in unit.md.modelVariables if v.name.startswith("formation.error[")]


def error_bars(ctrl, res, fleet, t_from=None):
    """Max |error| over lengths (m) and angles (rad) at the final sample."""
    lin, ang = 0.0, 0.0
    for n in error_names(ctrl):
        v = abs(res[n][-1])
        if ctrl.var[n].unit == "m":
            lin = max(lin, v)
        else:
            ang = max(ang, v)
    return lin, ang


def bar(fleet):
    return 0.03 if fleet in CAR_LIKE else 0.01


def read_csv(path):
    with open(path) as f:
        head = f.readline().strip().split(",")
    data = np.loadtxt(path, delimiter=",", skiprows=1, ndmin=2)
    return {h: data[:, i] for i, h in enumerate(head)}
