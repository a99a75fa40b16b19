"""Misuse: each error case gives an error status and a log message, never a crash;
the instance stays usable (after fmi2Reset / fmi2SetFMUstate, per FMI 2.0) or is
cleanly freed."""
import ctypes
import math

import pytest
from fmpy.fmi1 import FMICallException
from fmpy.fmi2 import fmi2CallbackFunctions, fmi2CallbackLoggerTYPE, fmi2CallbackAllocateMemoryTYPE, \
    fmi2CallbackFreeMemoryTYPE, FMU2Slave

from conftest import Unit, fmu_path, start

MESSAGES = []


@fmi2CallbackLoggerTYPE
def _logger(env, name, status, category, message):
    MESSAGES.append((status, category.decode(), message.decode()))


def callbacks(logger=_logger):
    cb = fmi2CallbackFunctions()
    cb.logger = logger
    cb.allocateMemory = fmi2CallbackAllocateMemoryTYPE(0)
    cb.freeMemory = fmi2CallbackFreeMemoryTYPE(0)
    return cb


@pytest.fixture
def ctrl(tmpdir_path):
    return Unit(fmu_path("paper-3", "controller"), tmpdir_path)


def fresh(unit, name="m"):
    MESSAGES.clear()
    s = unit.slave(name)
    s.instantiate(callbacks=callbacks())
    return s


def last_error():
    errs = [m for m in MESSAGES if m[0] >= 3]
    assert errs, "no error message logged"
    return errs[-1][2]


def init(s):
    s.setupExperiment(startTime=0.0)
    s.enterInitializationMode()
    s.exitInitializationMode()


def test_illegal_call_sequence(ctrl):
    s = fresh(ctrl)
    with pytest.raises(FMICallException):
        s.doStep(0.0, 0.01)  # before initialisation
    assert "Illegal call sequence" in last_error() and "Instantiated" in last_error()
    with pytest.raises(FMICallException):
        s.exitInitializationMode()
    init(s)  # still usable: illegal calls change nothing
    with pytest.raises(FMICallException):
        s.setupExperiment(startTime=0.0)
    with pytest.raises(FMICallException):
        s.fmi2CancelStep(s.component)
    s.doStep(0.0, 0.01)
    s.terminate()
    with pytest.raises(FMICallException):
        s.doStep(0.01, 0.01)
    assert "Terminated" in last_error()
    s.freeInstance()


def recover(s, unit):
    s.reset()
    init(s)
    assert len(s.getReal([unit.vr["robot[1].u"]])) == 1
    s.doStep(0.0, 0.01)


def test_invalid_value_reference(ctrl):
    s = fresh(ctrl)
    init(s)
    with pytest.raises(FMICallException):
        s.getReal([99999])
    assert "invalid Real value reference 99999" in last_error()
    recover(s, ctrl)
    with pytest.raises(FMICallException):
        s.getInteger([ctrl.vr["robot[1].x"]])  # a real, not an integer
    recover(s, ctrl)
    with pytest.raises(FMICallException):
        s.getBoolean([0])
    recover(s, ctrl)
    # nvr == 0 is fine; NULL arrays with nvr > 0 are errors
    assert s.fmi2GetReal(s.component, None, 0, None) == 0
    with pytest.raises(FMICallException):
        s.fmi2GetReal(s.component, None, 2, None)
    recover(s, ctrl)
    with pytest.raises(FMICallException):
        s.setReal([ctrl.vr["formation.V"]], [1.0])  # an output
    recover(s, ctrl)
    s.terminate()
    s.freeInstance()


def test_non_finite_and_refused_values(ctrl):
    s = fresh(ctrl)
    init(s)
    x = ctrl.vr["robot[1].x"]
    before = s.getReal([x])[0]
    state = s.getFMUstate()
    for bad in [math.nan, math.inf, -math.inf]:
        with pytest.raises(FMICallException):
            s.setReal([x], [bad])
        assert "non-finite" in last_error()
        assert s.getReal([x])[0] == before  # not stored; Get allowed in the error state
        with pytest.raises(FMICallException):
            s.doStep(0.0, 0.01)  # the error state allows no step...
        s.setFMUstate(state)  # ...until a saved state is restored
        # Every value of a call is checked before any is stored: the good value
        # before the bad one is not stored either.
        with pytest.raises(FMICallException):
            s.setReal([x, ctrl.vr["robot[1].y"]], [before + 1.0, bad])
        assert "non-finite" in last_error()
        assert s.getReal([x])[0] == before
        s.setFMUstate(state)
        # So for a reference given twice: neither value is kept.
        y = ctrl.vr["robot[1].y"]
        y_before = s.getReal([y])[0]
        with pytest.raises(FMICallException):
            s.setReal([x, y, x, y], [before + 1.0, y_before + 1.0, before + 2.0, bad])
        assert "non-finite" in last_error()
        assert s.getReal([x, y]) == [before, y_before]
        s.setFMUstate(state)
    s.doStep(0.0, 0.01)
    with pytest.raises(FMICallException):
        s.setReal([ctrl.vr["gains.k1"]], [-1.0])  # negative gain: refused by the core
    assert "refused" in last_error()
    s.setFMUstate(state)
    assert s.getReal([ctrl.vr["gains.k1"]])[0] == 0.5
    s.freeFMUstate(state)
    s.terminate()
    s.freeInstance()


def test_step_size_and_communication_point(ctrl):
    s = fresh(ctrl)
    init(s)
    for h in [0.0, -0.01, math.nan]:
        with pytest.raises(FMICallException):
            s.doStep(0.0, h)
        assert "communicationStepSize" in last_error()
        recover(s, ctrl)
    # tolerance: a point off by rounding is accepted, a wrong one is not
    s.reset()
    init(s)
    t = 0.0
    for _ in range(10):
        s.doStep(t, 0.1)
        t += 0.1  # accumulates rounding: 0.9999999999999999
    s.doStep(1.0, 0.1)
    with pytest.raises(FMICallException):
        s.doStep(5.0, 0.1)
    assert "differs" in last_error()
    s.freeInstance()


def test_wrong_guid(ctrl):
    MESSAGES.clear()
    s = FMU2Slave(guid="{00000000-0000-0000-0000-000000000000}", unzipDirectory=ctrl.dir,
                  modelIdentifier="controller", instanceName="bad")
    with pytest.raises(Exception, match="Failed to instantiate"):
        s.instantiate(callbacks=callbacks())
    assert "wrong GUID" in last_error()
    s.freeLibrary()


def test_null_logger_and_null_callbacks(ctrl):
    s = ctrl.slave("x")
    with pytest.raises(Exception, match="Failed to instantiate"):
        s.instantiate(callbacks=callbacks(fmi2CallbackLoggerTYPE(0)))
    comp = s.fmi2Instantiate(b"x", 1, ctrl.md.guid.encode(), b"file:///nonexistent", None, 0, 0)
    assert comp is None
    s.freeLibrary()


def test_model_exchange_refused(ctrl):
    MESSAGES.clear()
    s = ctrl.slave("x")
    cb = callbacks()
    comp = s.fmi2Instantiate(b"x", 0, ctrl.md.guid.encode(), None, ctypes.byref(cb), 0, 0)
    assert comp is None
    assert "Co-Simulation" in last_error()
    s.freeLibrary()


@pytest.mark.parametrize("loc", [None, "", "file:/{d}/resources", "file:///{d}/resources/",
                                 "file://{q}/resources", "{d}/resources", "file:///nonexistent/"])
def test_resource_locations(ctrl, loc):
    """NULL, missing or odd resource locations: the fleet is found next to the binary."""
    MESSAGES.clear()
    s = ctrl.slave("x")
    cb = callbacks()
    d = str(ctrl.dir)
    # percent-encode every character but '/' (tests the decoding)
    quoted = "localhost" + "".join(c if c == "/" else "%%%02X" % ord(c) for c in d)
    arg = None if loc is None else loc.format(d=d, q=quoted).encode()
    comp = s.fmi2Instantiate(b"x", 1, ctrl.md.guid.encode(), arg, ctypes.byref(cb), 0, 0)
    assert comp is not None, MESSAGES
    s.component = comp
    init(s)
    s.doStep(0.0, 0.01)
    s.freeInstance()


def test_debug_logging_categories(ctrl):
    s = fresh(ctrl)
    cats = (ctypes.c_char_p * 1)(b"logEvents")
    assert s.fmi2SetDebugLogging(s.component, 1, 1, cats) == 0
    init(s)
    assert any(m[1] == "logEvents" for m in MESSAGES)
    assert not any(m[1] == "logCalls" for m in MESSAGES)
    bad = (ctypes.c_char_p * 1)(b"noSuchCategory")
    with pytest.raises(FMICallException):
        s.fmi2SetDebugLogging(s.component, 1, 1, bad)
    assert "noSuchCategory" in last_error()
    s.setDebugLogging(True, [])
    s.doStep(0.0, 0.01)
    assert any(m[1] == "logCalls" for m in MESSAGES)
    s.terminate()
    s.freeInstance()


def test_percent_in_messages_is_escaped(ctrl):
    s = fresh(ctrl)
    init(s)
    with pytest.raises(FMICallException):
        s.setReal([ctrl.vr["robot[1].x"]], [math.nan])
    # the logger receives a printf format: fmpy's proxy does not format, so
    # every literal '%' arrives doubled; there is none in this message.
    assert "%" not in last_error().replace("%%", "")
    s.freeInstance()


def test_many_instances(tmpdir_path):
    u = Unit(fmu_path("paper-2", "plant"), tmpdir_path)
    ss = [u.slave(f"p{i}") for i in range(8)]
    for i, s in enumerate(ss):
        start(s)
        s.setReal([u.vr["robot[1].u"]], [0.1 * i])
        s.doStep(0.0, 1.0)
    xs = [s.getReal([u.vr["robot[1].x"]])[0] for s in ss]
    assert len(set(xs)) == len(xs)
    for s in ss:
        s.terminate()
        s.freeInstance()
