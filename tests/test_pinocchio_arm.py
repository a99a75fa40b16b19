"""Cross-check of the core's arm forward kinematics and Jacobian against Pinocchio
on tests/arm4.urdf. Needs `pin` (tests/requirements-bench.txt, not in the
CI requirements: too heavy) and the core's printer `target/release/arm_jacobian`
(`cargo build --release -p comanip-bench`); skips without them."""
import pathlib
import subprocess

import numpy as np
import pytest

pin = pytest.importorskip("pinocchio")
ROOT = pathlib.Path(__file__).resolve().parent.parent
EXE = ROOT / "target" / "release" / "arm_jacobian"


def test_core_jacobian_equals_pinocchio():
    if not EXE.is_file():
        pytest.skip(f"{EXE} missing: cargo build --release -p comanip-bench")
    model = pin.buildModelFromUrdf(str(ROOT / "tests" / "arm4.urdf"))
    data = model.createData()
    fid = model.getFrameId("ee")
    qs = np.random.default_rng(3).uniform(-2.0, 2.0, size=(300, 4))
    r = subprocess.run([str(EXE)] + [repr(float(x)) for x in qs.ravel()],
                       capture_output=True, text=True, check=True)
    rows = [np.array(list(map(float, line.split()))) for line in r.stdout.splitlines()]
    assert len(rows) == len(qs)
    for q, v in zip(qs, rows):
        pin.forwardKinematics(model, data, q)
        pin.updateFramePlacement(model, data, fid)
        J = pin.computeFrameJacobian(model, data, q, fid, pin.LOCAL_WORLD_ALIGNED)[:3]
        np.testing.assert_allclose(v[:3], data.oMf[fid].translation, atol=1e-12)
        np.testing.assert_allclose(v[3:].reshape(3, 4), J, atol=1e-12)
