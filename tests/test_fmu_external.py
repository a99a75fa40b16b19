"""Trajectory kind `external` through the controller FMU: the ref.* inputs drive
the controller exactly as the built-in planner does, and a core error inside the
FMU (an undefined formation) is an fmi2Error with a log message, after which
fmi2Reset makes the instance usable again."""
import math

import numpy as np
import pytest
from fmpy.fmi1 import FMICallException

from conftest import Unit, fmu_path, start
from test_fmu_misuse import MESSAGES, callbacks, last_error

R, PERIOD, CENTER = 2.0, 60.0, (0.0, 0.0, 0.55)
SHAPE = (1.2, 1.5708, 0.0)


def circle_reference(t):
    """ζ_d, ζ̇_d of paper-2's circle with tangent θ (DESIGN §5), written independently."""
    w = 2 * math.pi / PERIOD
    p = [CENTER[0] + R * math.cos(w * t), CENTER[1] + R * math.sin(w * t), CENTER[2]]
    v = [-R * w * math.sin(w * t), R * w * math.cos(w * t), 0.0]
    chi = math.atan2(v[1], v[0])
    theta = math.remainder(chi + SHAPE[1], 2 * math.pi)
    return p + [SHAPE[0], theta, SHAPE[2]], v + [0.0, w, 0.0]


def outputs(unit, s):
    names = [n for n in unit.outputs if n.startswith("robot[") and unit.var[n].type == "Real"]
    return names, np.array(s.getReal([unit.vr[n] for n in names]))


def test_external_reference_equals_the_planner(tmpdir_path):
    ext = Unit(fmu_path("external-2", "controller"), tmpdir_path)
    ref = Unit(fmu_path("paper-2", "controller"), tmpdir_path)
    assert [n for n in ext.inputs if n.startswith("ref.")] == \
        [f"ref.zeta_d[{m}]" for m in range(1, 7)] + [f"ref.zeta_d_dot[{m}]" for m in range(1, 7)]
    a, b = ext.slave("ext"), ref.slave("ref")
    start(a)
    start(b)
    dt = 0.01
    for k in range(300):
        t = k * dt
        zd, zdd = circle_reference(t)
        a.setReal([ext.vr[f"ref.zeta_d[{m + 1}]"] for m in range(6)], zd)
        a.setReal([ext.vr[f"ref.zeta_d_dot[{m + 1}]"] for m in range(6)], zdd)
        # the same (perturbed) states into both
        states = {n: 0.01 * math.sin(0.3 * k + i) + float(ref.var[n].start)
                  for i, n in enumerate(ref.inputs) if ref.var[n].start is not None}
        for s, u in ((a, ext), (b, ref)):
            s.setReal([u.vr[n] for n in states], list(states.values()))
        names, ya = outputs(ext, a)
        _, yb = outputs(ref, b)
        assert np.max(np.abs(ya - yb)) < 1e-12, (t, names)
        za = a.getReal([ext.vr[f"formation.zeta_d[{m + 1}]"] for m in range(6)])
        assert np.allclose(za, zd, atol=1e-12)
        a.doStep(t, dt)
        b.doStep(t, dt)
    for s in (a, b):
        s.terminate()
        s.freeInstance()


def test_undefined_formation_inside_the_fmu_is_an_error(tmpdir_path):
    ext = Unit(fmu_path("external-2", "controller"), tmpdir_path)
    MESSAGES.clear()
    s = ext.slave("stacked")
    s.instantiate(callbacks=callbacks())
    s.setupExperiment(startTime=0.0)
    s.enterInitializationMode()
    s.exitInitializationMode()
    # Robot 2 exactly where robot 1 is: both end-effectors coincide (d = 0).
    for v in ("x", "y", "psi"):
        s.setReal([ext.vr[f"robot[2].{v}"]], s.getReal([ext.vr[f"robot[1].{v}"]]))
    for k in range(1, 5):
        s.setReal([ext.vr[f"robot[2].arm[1].q[{k}]"]], s.getReal([ext.vr[f"robot[1].arm[1].q[{k}]"]]))
    with pytest.raises(FMICallException):
        s.getReal([ext.vr["robot[1].u"]])
    assert "formation" in last_error().lower()
    # commands are not available (error state) until reset; reset restores start values
    s.reset()
    s.setupExperiment(startTime=0.0)
    s.enterInitializationMode()
    s.exitInitializationMode()
    u = s.getReal([ext.vr["robot[1].u"]])
    assert math.isfinite(u[0])
    s.terminate()
    s.freeInstance()
