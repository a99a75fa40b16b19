"""Closed loop of the controller and plant FMUs with fmpy (DESIGN §4 sampling).

At each t_k: plant outputs → controller inputs, controller outputs → plant inputs,
record, then both FMUs step over [t_k, t_k + Δt]. This is the exchange that
reproduces the native Rust loop exactly (see tests/conftest.py `closed_loop`).
"""
import shutil
import sys
import tempfile
import time as _time

from fmpy import extract, read_model_description
from fmpy.fmi2 import FMU2Slave


class _Unit:
    def __init__(self, path, tmp):
        self.md = read_model_description(str(path))
        self.dir = extract(str(path), unzipdir=tempfile.mkdtemp(dir=tmp))
        self.vr = {v.name: v.valueReference for v in self.md.modelVariables}
        self.causality = {v.name: v.causality for v in self.md.modelVariables}
        self.type = {v.name: v.type for v in self.md.modelVariables}
        self.inputs = [v.name for v in self.md.modelVariables if v.causality == "input"]
        self.outputs = [v.name for v in self.md.modelVariables if v.causality == "output"]

    def start(self, name):
        s = FMU2Slave(guid=self.md.guid, unzipDirectory=self.dir,
                      modelIdentifier=self.md.coSimulation.modelIdentifier, instanceName=name)
        s.instantiate()
        s.setupExperiment(startTime=0.0)
        s.enterInitializationMode()
        s.exitInitializationMode()
        return s


def run(controller_fmu, plant_fmu, header, duration, step, label="", progress=True):
    """Returns dict column → list over t_k = k·step, k = 0..round(duration/step)."""
    tmp = tempfile.mkdtemp()
    try:
        ctrl, plant = _Unit(controller_fmu, tmp), _Unit(plant_fmu, tmp)
        c_in = ctrl.inputs
        p_in = plant.inputs
        missing = [n for n in c_in if n not in plant.outputs] + \
                  [n for n in p_in if n not in ctrl.outputs]
        if missing:
            raise ValueError(f"unconnected inputs: {missing}")
        # each recorded column from the FMU that computes it (plant for states and ee)
        from_p = [h for h in header[1:] if plant.causality.get(h) == "output"]
        from_c = [h for h in header[1:] if h not in from_p and ctrl.causality.get(h) == "output"]
        absent = [h for h in header[1:] if h not in from_p and h not in from_c]
        if absent:
            raise ValueError(f"columns not in the FMUs: {absent}")
        c, p = ctrl.start("controller"), plant.start("plant")
        cvr_in = [ctrl.vr[n] for n in c_in]
        pvr_for_c = [plant.vr[n] for n in c_in]
        cvr_for_p = [ctrl.vr[n] for n in p_in]
        pvr_in = [plant.vr[n] for n in p_in]
        rec = [(unit, slave, [n for n in names if unit.type[n] == kind], get)
               for unit, slave, names in ((plant, p, from_p), (ctrl, c, from_c))
               for kind, get in (("Real", slave.getReal), ("Integer", slave.getInteger))]
        out = {h: [] for h in header}
        n = int(round(duration / step))
        t0 = _time.monotonic()
        every = max(1, n // 10)
        tty = sys.stderr.isatty()
        for k in range(n + 1):
            t = k * step
            c.setReal(cvr_in, p.getReal(pvr_for_c))
            p.setReal(pvr_in, c.getReal(cvr_for_p))
            out["time"].append(t)
            for unit, _, names, get in rec:
                if names:
                    for name, v in zip(names, get([unit.vr[n] for n in names])):
                        out[name].append(v)
            if k == n:
                break
            c.doStep(t, step)
            p.doStep(t, step)
            if progress and tty and k and k % every == 0:
                print(f"\r  {label} t = {t:7.2f} / {duration:g} s "
                      f"({k / (_time.monotonic() - t0):,.0f} steps/s)", end="", file=sys.stderr)
        if progress:
            print(f"\r  {label}: {n} steps ({duration:g} s) of the FMU loop in {_time.monotonic() - t0:.1f} s" + " " * 20,
                  file=sys.stderr)
        for s in (c, p):
            s.terminate()
            s.freeInstance()
        return out
    finally:
        shutil.rmtree(tmp, ignore_errors=True)
