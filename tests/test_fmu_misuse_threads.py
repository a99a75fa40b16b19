"""More misuse, complementing test_fmu_misuse.py and the valgrind driver
(test_fmu_valgrind.py): many instances stepped concurrently from Python threads,
an error in one instance leaves the others untouched, and every call after an error
other than Get*/Reset/SetFMUstate/Free is refused with a logged reason."""
import math
from concurrent.futures import ThreadPoolExecutor

import pytest
from fmpy.fmi1 import FMICallException

from conftest import Unit, fmu_path, start
from test_fmu_misuse import MESSAGES, callbacks, init, last_error


def _run(unit, name, u, steps=200, poison=False, s=None):
    # fmpy loads the library with a chdir() round trip that is not thread-safe:
    # threads get slaves constructed beforehand in the main thread.
    s = s or unit.slave(name)
    start(s)
    vr_u, vr_x = unit.vr["robot[1].u"], unit.vr["robot[1].x"]
    t = 0.0
    for k in range(steps):
        s.setReal([vr_u], [u])
        s.doStep(t, 0.01)
        t += 0.01
        if poison and k == steps // 2:
            with pytest.raises(FMICallException):
                s.setReal([vr_u], [math.nan])
            s.reset()
            start_again(s)
            t = 0.0
    x = s.getReal([vr_x])[0]
    s.terminate()
    s.freeInstance()
    return x


def start_again(s):
    s.setupExperiment(startTime=0.0)
    s.enterInitializationMode()
    s.exitInitializationMode()


def test_instances_in_threads_are_independent(tmpdir_path):
    u = Unit(fmu_path("paper-2", "plant"), tmpdir_path)
    speeds = [0.05 * (i % 4) for i in range(16)]
    slaves = [u.slave(f"p{i}") for i in range(len(speeds))]
    with ThreadPoolExecutor(max_workers=8) as ex:
        xs = list(ex.map(lambda a: _run(u, f"p{a[0]}", a[1], poison=a[0] % 3 == 0,
                                        s=slaves[a[0]]),
                         enumerate(speeds)))
    # same input, same result: no shared state between instances
    ref = {sp: _run(u, "ref", sp) for sp in set(speeds)}
    for i, (sp, x) in enumerate(zip(speeds, xs)):
        if i % 3 == 0:
            continue  # restarted half-way
        assert x == ref[sp], (i, sp, x, ref[sp])


ERROR_STATE_REFUSED = [
    ("doStep", lambda s, u: s.doStep(0.0, 0.01)),
    ("setReal", lambda s, u: s.setReal([u.vr["robot[1].x"]], [0.0])),
    ("terminate", lambda s, u: s.terminate()),
    ("getFMUstate", lambda s, u: s.getFMUstate()),
    ("setupExperiment", lambda s, u: s.setupExperiment(startTime=0.0)),
    ("enterInitializationMode", lambda s, u: s.enterInitializationMode()),
]


@pytest.mark.parametrize("name,call", ERROR_STATE_REFUSED, ids=[n for n, _ in ERROR_STATE_REFUSED])
def test_after_an_error_only_recovery_is_allowed(tmpdir_path, name, call):
    u = Unit(fmu_path("paper-3", "controller"), tmpdir_path)
    MESSAGES.clear()
    s = u.slave("m")
    s.instantiate(callbacks=callbacks())
    init(s)
    with pytest.raises(FMICallException):
        s.setReal([u.vr["robot[1].x"]], [math.inf])
    with pytest.raises(FMICallException):
        call(s, u)
    assert "Illegal call sequence" in last_error() and "Error" in last_error(), last_error()
    # Get* still works, then reset recovers, and free after an error is clean
    assert math.isfinite(s.getReal([u.vr["robot[1].u"]])[0])
    s.reset()
    init(s)
    s.doStep(0.0, 0.01)
    with pytest.raises(FMICallException):
        s.setReal([u.vr["robot[1].x"]], [math.nan])
    s.freeInstance()
