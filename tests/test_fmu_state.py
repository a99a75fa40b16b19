"""FMUstate: save at t, run on, restore, run again → identical outputs; the
serialized state round-trips through bytes; fmi2Reset returns to the start."""
import pytest

from conftest import FLEETS, STEP, Unit, fmu_path, read, start


def run(c, p, ctrl, plant, t, n, rec):
    names_c = [x for x in ctrl.inputs]
    names_p = [x for x in plant.inputs]
    out = []
    for k in range(n):
        c.setReal([ctrl.vr[x] for x in names_c], p.getReal([plant.vr[x] for x in names_c]))
        p.setReal([plant.vr[x] for x in names_p], c.getReal([ctrl.vr[x] for x in names_p]))
        out.append([v for _, v in read(ctrl, c, rec)])
        c.doStep(t, STEP)
        p.doStep(t, STEP)
        t += STEP
    return t, out


@pytest.mark.parametrize("fleet", FLEETS)
def test_get_set_serialize_state(fleet, tmpdir_path):
    ctrl = Unit(fmu_path(fleet, "controller"), tmpdir_path)
    plant = Unit(fmu_path(fleet, "plant"), tmpdir_path)
    rec = [n for n in ctrl.outputs]
    c, p = ctrl.slave("c"), plant.slave("p")
    start(c)
    start(p)
    t, _ = run(c, p, ctrl, plant, 0.0, 100, rec)
    sc, sp = c.getFMUstate(), p.getFMUstate()
    bc, bp = c.serializeFMUstate(sc), p.serializeFMUstate(sp)
    t1, first = run(c, p, ctrl, plant, t, 100, rec)
    c.setFMUstate(sc)
    p.setFMUstate(sp)
    _, second = run(c, p, ctrl, plant, t, 100, rec)
    assert first == second
    # through bytes, into fresh instances
    c2, p2 = ctrl.slave("c2"), plant.slave("p2")
    start(c2)
    start(p2)
    dc, dp = c2.deSerializeFMUstate(bc), p2.deSerializeFMUstate(bp)
    c2.setFMUstate(dc)
    p2.setFMUstate(dp)
    assert bytes(c2.serializeFMUstate(dc)) == bytes(bc)
    _, third = run(c2, p2, ctrl, plant, t, 100, rec)
    assert third == first
    for s, st in [(c, sc), (p, sp), (c2, dc), (p2, dp)]:
        s.freeFMUstate(st)
    # reset → start values and a fresh run from t = 0
    c.reset()
    p.reset()
    start_again = [(c, ctrl), (p, plant)]
    for s, u in start_again:
        s.setupExperiment(startTime=0.0)
        s.enterInitializationMode()
        s.exitInitializationMode()
    plant_x0 = plant.var["robot[1].x0"].start
    assert p.getReal([plant.vr["robot[1].x"]])[0] == pytest.approx(float(plant_x0))
    for s in (c, p, c2, p2):
        s.terminate()
        s.freeInstance()


def test_tunable_parameter_changes_commands(tmpdir_path):
    ctrl = Unit(fmu_path("paper-2", "controller"), tmpdir_path)
    c = ctrl.slave("c")
    start(c)
    u = ctrl.vr["robot[1].u"]
    a = c.getReal([u])[0]
    c.setReal([ctrl.vr["gains.k1"]], [0.1])
    b = c.getReal([u])[0]
    assert a != b
    c.setReal([ctrl.vr["trajectory.radius"]], [3.0])
    assert c.getReal([ctrl.vr["trajectory.radius"]])[0] == 3.0
    c.terminate()
    c.freeInstance()


def test_plant_parameters_and_substeps(tmpdir_path):
    plant = Unit(fmu_path("paper-2", "plant"), tmpdir_path)
    p = plant.slave("p")
    p.instantiate()
    p.setupExperiment(startTime=0.0)
    p.setReal([plant.vr["robot[1].x0"]], [5.0])
    p.setInteger([plant.vr["substeps"]], [4])
    p.enterInitializationMode()
    p.exitInitializationMode()
    assert p.getReal([plant.vr["robot[1].x"]])[0] == 5.0
    assert p.getInteger([plant.vr["substeps"]]) == [4]
    p.terminate()
    p.freeInstance()
