"""fmpy's validation finds no problem; every FMU (the centralized pair and the
decentralized coordinator, robot and network) runs in fmpy's high- and low-level APIs."""
import pytest
from fmpy import simulate_fmu
from fmpy.validation import validate_fmu

from conftest import FLEETS, Unit, fmu_path, read, start


KINDS = ["controller", "plant", "coordinator", "robot-1", "network"]


@pytest.mark.parametrize("fleet", FLEETS)
@pytest.mark.parametrize("kind", KINDS)
def test_validate(fleet, kind):
    problems = validate_fmu(str(fmu_path(fleet, kind)))
    assert problems == [], "\n".join(problems)


@pytest.mark.parametrize("fleet", FLEETS)
@pytest.mark.parametrize("kind", KINDS)
def test_simulate_fmu(fleet, kind):
    res = simulate_fmu(str(fmu_path(fleet, kind)), stop_time=1.0, step_size=0.01,
                       output_interval=0.01)
    assert len(res) == 101
    assert res["time"][-1] == pytest.approx(1.0)


@pytest.mark.parametrize("fleet", FLEETS)
def test_low_level(fleet, tmpdir_path):
    for kind in KINDS:
        u = Unit(fmu_path(fleet, kind), tmpdir_path)
        s = u.slave("x")
        start(s)
        y0 = read(u, s, u.outputs)
        t = 0.0
        for h in [0.01, 0.02, 0.005]:  # variable communication step
            s.doStep(t, h)
            t += h
        y1 = read(u, s, u.outputs)
        assert len(y0) == len(y1) == len(u.outputs)
        s.terminate()
        s.freeInstance()


@pytest.mark.parametrize("fleet", FLEETS)
def test_plant_moves_under_commands(fleet, tmpdir_path):
    u = Unit(fmu_path(fleet, "plant"), tmpdir_path)
    s = u.slave("p")
    start(s)
    x0 = s.getReal([u.vr["robot[1].x"]])[0]
    s.setReal([u.vr["robot[1].u"]], [0.5])
    s.doStep(0.0, 1.0)
    assert s.getReal([u.vr["robot[1].x"]])[0] != x0
    s.terminate()
    s.freeInstance()
