"""Limits through the FMUs (DESIGN §4.5.5): the `limits` fleet's controller FMU
exposes every limit as a parameter and every robot's flags as `robot[i].status`; in an
fmpy closed loop no command exceeds its velocity or per-period change limit and no
joint of the plant leaves its range; the first command after instantiation and after
fmi2Reset is limited from rest; a tighter limit set as a parameter is obeyed."""
import math

import numpy as np
import pytest

from conftest import STEP, Unit, fmu_path, read, start

FLEET = "limits"


def params(unit):
    return {v.name: float(v.start) for v in unit.md.modelVariables
            if v.causality == "parameter" and v.type == "Real"}


def robots(ctrl):
    return sorted({int(n.split("]")[0][6:]) for n in ctrl.vr if n.startswith("robot[")})


def limits_of(p, i):
    """Effective limits of robot i from the FMU parameters (robot's own, else fleet-wide)."""
    own = lambda k, fleet: p[f"robot[{i}].{k}"] if math.isfinite(p[f"robot[{i}].{k}"]) else p[fleet]
    return own("max_speed", "control.max_speed"), own("max_yaw_rate", "control.max_yaw_rate"), \
        p[f"robot[{i}].max_accel"], p[f"robot[{i}].max_yaw_accel"]


def loop(ctrl, plant, n, tmp, overrides=None, reset_at=None):
    c, p = ctrl.slave("c"), plant.slave("p")
    start(c, params=overrides, unit=ctrl)
    start(p)
    c_in, p_in = ctrl.inputs, plant.inputs
    out_c = [n_ for n_ in ctrl.outputs]
    rec = []
    t = 0.0
    for k in range(n):
        if k == reset_at:
            for s, u, o in ((c, ctrl, overrides), (p, plant, None)):
                s.reset()
                s.setupExperiment(startTime=0.0)
                s.enterInitializationMode()
                if o:
                    s.setReal([u.vr[x] for x in o], list(o.values()))
                s.exitInitializationMode()
            t = 0.0
        c.setReal([ctrl.vr[x] for x in c_in], p.getReal([plant.vr[x] for x in c_in]))
        p.setReal([plant.vr[x] for x in p_in], c.getReal([ctrl.vr[x] for x in p_in]))
        row = dict(read(ctrl, c, out_c))
        row.update(dict(zip(plant.outputs, p.getReal([plant.vr[x] for x in plant.outputs]))))
        rec.append(row)
        c.doStep(t, STEP)
        p.doStep(t, STEP)
        t += STEP
    for s in (c, p):
        s.terminate()
        s.freeInstance()
    return rec


def check(rec, ctrl, par, first=(0,)):
    tol = lambda x: 1e-9 * (1 + abs(x))
    flags = 0
    for k, row in enumerate(rec):
        for i in robots(ctrl):
            speed, yaw, acc, yacc = limits_of(par, i)
            prev = rec[k - 1] if k not in first else None
            for name, lim, a in ((f"robot[{i}].u", speed, acc), (f"robot[{i}].u_lat", speed, acc),
                                 (f"robot[{i}].omega", yaw, yacc)):
                if name not in row or (name.endswith("omega") and f"robot[{i}].delta" in row):
                    continue
                x = row[name]
                assert abs(x) <= lim + tol(x), (k, name, x)
                p0 = prev[name] if prev else 0.0
                assert abs(x - p0) <= a * STEP + tol(x), (k, name, x, p0)
            for j in (1,):
                for q in range(1, 5):
                    qn = f"robot[{i}].arm[{j}].q[{q}]"
                    lo, hi = par[f"robot[{i}].arm[{j}].q_min[{q}]"], par[f"robot[{i}].arm[{j}].q_max[{q}]"]
                    assert lo - 1e-9 <= row[qn] <= hi + 1e-9, (k, qn, row[qn])
                    dq = row[f"robot[{i}].arm[{j}].dq[{q}]"]
                    lim = par[f"robot[{i}].arm[{j}].dq_max[{q}]"]
                    assert abs(dq) <= lim + tol(dq), (k, qn, dq)
                    p0 = prev[f"robot[{i}].arm[{j}].dq[{q}]"] if prev else 0.0
                    assert abs(dq - p0) <= par[f"robot[{i}].arm[{j}].ddq_max[{q}]"] * STEP + tol(dq)
            flags |= int(row[f"robot[{i}].status"])
        assert int(row["status"]) == int(np.bitwise_or.reduce(
            [int(row[f"robot[{i}].status"]) for i in robots(ctrl)])) | (int(row["status"]) & 8)
    return flags


def test_limits_are_parameters_and_hold_in_the_fmu_loop(tmpdir_path):
    ctrl = Unit(fmu_path(FLEET, "controller"), tmpdir_path)
    plant = Unit(fmu_path(FLEET, "plant"), tmpdir_path)
    par = params(ctrl)
    for name in ("robot[1].max_accel", "robot[2].max_steer_rate", "robot[3].arm[1].q_min[3]",
                 "robot[1].arm[1].ddq_max[2]", "control.limit_gain"):
        assert name in par and ctrl.var[name].variability == "tunable", name
    assert ctrl.var["robot[1].status"].type == "Integer"
    rec = loop(ctrl, plant, 1500, tmpdir_path)
    flags = check(rec, ctrl, par)
    assert flags & 4 and flags & 32, f"velocity and change limits bind (flags {flags})"
    assert abs(rec[0]["robot[1].u"]) <= par["robot[1].max_accel"] * STEP + 1e-12, "from rest"


def test_reset_starts_from_rest_again(tmpdir_path):
    ctrl = Unit(fmu_path(FLEET, "controller"), tmpdir_path)
    plant = Unit(fmu_path(FLEET, "plant"), tmpdir_path)
    rec = loop(ctrl, plant, 400, tmpdir_path, reset_at=200)
    par = params(ctrl)
    check(rec, ctrl, par, first=(0, 200))
    assert rec[199]["robot[1].u"] != 0.0
    assert abs(rec[200]["robot[1].u"]) <= par["robot[1].max_accel"] * STEP + 1e-12


def test_a_tighter_limit_set_as_parameter_is_obeyed(tmpdir_path):
    ctrl = Unit(fmu_path(FLEET, "controller"), tmpdir_path)
    plant = Unit(fmu_path(FLEET, "plant"), tmpdir_path)
    tight = {"robot[1].max_speed": 0.1, "robot[1].arm[1].dq_max[1]": 0.05}
    rec = loop(ctrl, plant, 600, tmpdir_path, overrides=tight)
    par = params(ctrl) | tight
    check(rec, ctrl, par)
    assert max(abs(r["robot[1].u"]) for r in rec) == pytest.approx(0.1, abs=1e-9)
