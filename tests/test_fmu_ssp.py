"""closed-loop.ssp (SSP 1.0) beside the FMUs: valid against the SSP schema (fmpy's
reader validates), the by-name connections and the fleet's experiment, and loaded
by libcosim (libcosimpy `CosimExecution.from_ssp_file`, in a subprocess) it gives
the trajectory of the by-hand libcosim run of test_fmu_libcosim.py."""
import subprocess
import sys
import tomllib
import zipfile

import numpy as np
import pytest
from fmpy.fmi1 import FMICallException
from fmpy.ssp.ssd import find_components, get_connections, read_ssd
from lxml import etree

from conftest import FLEETS, FMU_DIR, ROOT, STEP, Unit, fmu_path, read_csv

DURATION = 30.0
TOL = 1e-12
NS = {"ssd": "http://ssp-standard.org/SSP1/SystemStructureDescription",
      "ssc": "http://ssp-standard.org/SSP1/SystemStructureCommon",
      "osp": "http://opensimulationplatform.com/SSP/OSPAnnotations"}


def ssp_path(fleet):
    p = FMU_DIR / fleet / "closed-loop.ssp"
    if not p.is_file():
        pytest.fail(f"{p} missing: run `cargo xtask test`, which packages it")
    return p


def libcosim(args, out):
    r = subprocess.run([sys.executable, str(ROOT / "tests" / "libcosim_run.py"), *map(str, args),
                        str(out)], capture_output=True, text=True, timeout=600)
    assert r.returncode == 0, r.stderr[-3000:]
    return read_csv(out), r.stdout


@pytest.mark.parametrize("fleet", FLEETS)
def test_ssp_in_libcosim_equals_by_hand(fleet, tmp_path):
    ssp, ssp_log = libcosim(["--ssp", ssp_path(fleet), STEP, DURATION], tmp_path / "ssp.csv")
    hand, _ = libcosim([fmu_path(fleet, "controller"), fmu_path(fleet, "plant"), STEP, DURATION],
                       tmp_path / "hand.csv")
    # n steps of the SSP's own base step reach the duration on libcosim's clock
    assert f"clock: {round(DURATION * 1e9)} ns" in ssp_log, ssp_log
    assert list(ssp) == list(hand) and len(ssp["time"]) == round(DURATION / STEP)
    diff = max(float(np.max(np.abs(ssp[n] - hand[n]))) for n in ssp)
    print(f"\n{fleet}: libcosim from the SSP vs by hand max |diff| = {diff:.3e}")
    assert diff <= TOL


@pytest.mark.parametrize("fleet", FLEETS)
def test_ssd_schema_connections_experiment(fleet, tmpdir_path):
    path = ssp_path(fleet)
    ssd = read_ssd(str(path), validate=True)  # raises on an SSP 1.0 schema violation
    assert sorted(c.name for c in find_components(ssd.system)) == ["controller", "plant"]
    got = {(a.parent.name, a.name, b.parent.name, b.name) for a, b in get_connections(ssd.system)}
    ctrl = Unit(fmu_path(fleet, "controller"), tmpdir_path)
    plant = Unit(fmu_path(fleet, "plant"), tmpdir_path)
    want = {("plant", n, "controller", n) for n in ctrl.inputs}
    want |= {("controller", n, "plant", n) for n in plant.inputs}
    assert got == want
    with zipfile.ZipFile(path) as z:
        root = etree.fromstring(z.read("SystemStructure.ssd"))
        for kind in ("controller", "plant"):
            assert z.read(f"resources/{kind}.fmu") == fmu_path(fleet, kind).read_bytes()
    sim = tomllib.loads(fleet_text(fleet))["simulation"]
    de = root.find("ssd:DefaultExperiment", NS)
    assert float(de.get("startTime")) == 0.0 and float(de.get("stopTime")) == sim["duration"]
    algo = de.find("ssd:Annotations/ssc:Annotation/osp:Algorithm/osp:FixedStepAlgorithm", NS)
    assert algo is not None and float(algo.get("baseStepSize")) == sim["step"]


def fleet_text(fleet):
    with zipfile.ZipFile(fmu_path(fleet, "controller")) as z:
        return z.read("resources/fleet.toml").decode()


def test_fmpy_simulate_ssp_starts_from_zero_inputs():
    """What fmpy 0.3.32's SSP master does with it: it reads and validates the SSD,
    but feeds every input 0.0 before the first step instead of the other FMU's
    initial outputs, so the controller sees all robots stacked at the origin and
    reports an error (fmi2Error) at its first output — a limitation of that master,
    not of the SSP (libcosim above runs it)."""
    from fmpy.ssp.simulation import simulate_ssp
    with pytest.raises(FMICallException, match="fmi2GetReal failed"):
        simulate_ssp(str(ssp_path("paper-3")), stop_time=0.1, step_size=STEP)
