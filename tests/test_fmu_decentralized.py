"""The decentralized FMUs (DESIGN §12): coordinator.fmu, robot-<i>.fmu, network.fmu.

- At equal rates and without a network the split FMUs give bit-identical commands to
  the centralized controller.fmu (the core's split is bit-identical; this checks the
  FMU layer: names, connections, lazy evaluation, commit at doStep).
- The network FMU against an independent Python computation of its contract: which
  messages are lost (SplitMix64 of seed, robot and sequence number), when the others
  arrive (time stamp + delay), for several master step sizes; its FMU state.
- The multi-rate closed loop (coordinator 20 Hz, robots 100 Hz) converges with delay
  and loss within the bounds of the native loop (fleet/tests/decentralized.rs).
- A 2 s coordinator silence: every robot stops within its timeout, decelerating, and
  recovers afterwards.
- Misuse of the new FMUs gets errors, not crashes.
"""
import math
import sys

import numpy as np
import pytest
from fmpy.fmi1 import FMICallException

from conftest import ROOT, Unit, closed_loop, fmu_path, start
from test_fmu_misuse import callbacks, last_error, MESSAGES

sys.path.insert(0, str(ROOT / "python"))
from comanip_plots import decentral  # noqa: E402
from comanip_plots.fleet import csv_header, load  # noqa: E402

MASK = (1 << 64) - 1


def lost(seed, robot, seq, p):
    """DESIGN §12.4's loss draw, written again from its text."""
    x = ((seed & 0xFFFFFFFF) * 0x9E3779B97F4A7C15 & MASK) ^ (robot << 40) ^ seq
    z = (x + 0x9E3779B97F4A7C15) & MASK
    z = ((z ^ (z >> 30)) * 0xBF58476D1CE4E5B9) & MASK
    z = ((z ^ (z >> 27)) * 0x94D049BB133111EB) & MASK
    z ^= z >> 31
    return (z >> 11) / 2.0 ** 53 < p


def fleet(name):
    return load(ROOT / "examples" / "fleets" / f"{name}.toml")


def fmus(name):
    return fmu_path(name, "coordinator").parent


def length_components(n_zeta):
    return [m for m in range(n_zeta) if m < 3 or (m - 3) % 3 == 0]


def worst_length_error(out, since):
    t = np.asarray(out["time"])
    nz = sum(1 for k in out if k.startswith("formation.error["))
    err = np.column_stack([out[f"formation.error[{m}]"] for m in range(1, nz + 1)])
    return float(np.abs(err[t >= since][:, length_components(nz)]).max())


@pytest.mark.parametrize("name", ["paper-2", "paper-3", "paper-4", "limits"])
def test_equal_rates_bit_identical_to_the_controller_fmu(name, tmpdir_path):
    f = fleet(name)
    duration = 5.0
    commands = [h for h in csv_header(f) if h.startswith("robot[")
                and any(h.endswith(x) for x in (".u", ".omega", ".u_lat", ".delta", ".status"))
                or ".dq[" in h]
    ctrl = Unit(fmu_path(name, "controller"), tmpdir_path)
    plant = Unit(fmu_path(name, "plant"), tmpdir_path)
    central = closed_loop(ctrl, plant, duration, step=f.step, record=commands)
    split = decentral.run(fmus(name), f, duration, f.step, every=1, network=False,
                          header=csv_header(f))
    for c in commands:
        np.testing.assert_array_equal(np.asarray(split[c]), central[c], err_msg=c)
    assert max(np.abs(central[c]).max() for c in commands if c.endswith(".u")) > 0.01


def _network_run(unit, tmp, step, delay, loss, seed, stamps, n_robots, snap_at=None):
    """Feeds the network FMU alone: robot i's message `seq` (stamped stamps[seq-1]) is
    put on its inputs at the first base point not before its stamp. Returns the
    delivered (seq per robot) at every base point and the final counters."""
    s = unit.slave("net")
    s.instantiate()
    s.setupExperiment(startTime=0.0)
    s.enterInitializationMode()
    s.setReal([unit.vr["network.delay"], unit.vr["network.loss"]], [delay, loss])
    s.setInteger([unit.vr["network.seed"]], [seed])
    s.exitInitializationMode()
    seq_in = [unit.vr[f"sent.robot[{i}].ref.seq"] for i in range(1, n_robots + 1)]
    t_in = [unit.vr[f"sent.robot[{i}].ref.t"] for i in range(1, n_robots + 1)]
    seq_out = [unit.vr[f"robot[{i}].ref.seq"] for i in range(1, n_robots + 1)]
    t_out = [unit.vr[f"robot[{i}].ref.t"] for i in range(1, n_robots + 1)]
    n = int(round(stamps[-1] / step)) + int(round((delay + 0.2) / step))

    def point(k):
        t = k * step
        sent = sum(1 for x in stamps if x <= t + 1e-12)
        if sent:
            s.setInteger(seq_in, [sent] * n_robots)
            s.setReal(t_in, [stamps[sent - 1]] * n_robots)
        seqs, ts = s.getInteger(seq_out), s.getReal(t_out)
        for q, tq in zip(seqs, ts):
            assert q == 0 or tq == stamps[q - 1]
        return t, list(seqs)

    got, times, after, replay, blob = [], [], [], [], None
    for k in range(n + 1):
        t, seqs = point(k)
        got.append(seqs)
        times.append(t)
        if k == snap_at:
            snap = s.getFMUstate()
            blob = s.serializeFMUstate(snap)
            s.freeFMUstate(snap)
        if snap_at is not None and k > snap_at:
            after.append(seqs)
        s.doStep(t, step)
    counts = s.getInteger([unit.vr["network.sent"], unit.vr["network.lost"]])
    if blob is not None:
        snap = s.deSerializeFMUstate(blob)
        s.setFMUstate(snap)
        s.doStep(snap_at * step, step)
        for k in range(snap_at + 1, n + 1):
            t, seqs = point(k)
            replay.append(seqs)
            s.doStep(t, step)
        s.freeFMUstate(snap)
    s.terminate()
    s.freeInstance()
    return np.array(times), np.array(got), counts, after, replay


def _expected(times, stamps, delay, loss, seed, robot):
    """Newest non-lost message with stamp + delay <= t (1 ns tolerance), per time."""
    ok = [q for q in range(1, len(stamps) + 1) if not lost(seed, robot, q, loss)]
    out = []
    for t in times:
        due = [q for q in ok if stamps[q - 1] + delay <= t + 1e-9 and stamps[q - 1] <= t + 1e-12]
        out.append(due[-1] if due else 0)
    return np.array(out), len(stamps) - len(ok)


@pytest.mark.parametrize("step", [0.01, 0.0025, 0.02])
def test_network_delay_and_loss_against_the_seed(step, tmpdir_path):
    unit = Unit(fmu_path("paper-2", "network"), tmpdir_path)
    delay, loss, seed = 0.07, 0.3, 12345
    stamps = [0.05 * q for q in range(400)]  # 20 Hz for 20 s
    times, got, counts, _, _ = _network_run(unit, tmpdir_path, step, delay, loss, seed,
                                            stamps, 2)
    n_lost = 0
    for i in range(2):
        want, nl = _expected(times, stamps, delay, loss, seed, i)
        np.testing.assert_array_equal(got[:, i], want, err_msg=f"robot {i + 1}")
        n_lost += nl
    assert counts == [2 * len(stamps), n_lost]
    # the draws are Bernoulli(p): the lost share within 4 standard deviations
    n = 2 * len(stamps)
    assert abs(n_lost / n - loss) < 4 * math.sqrt(loss * (1 - loss) / n), n_lost / n


def test_network_state_round_trip(tmpdir_path):
    unit = Unit(fmu_path("paper-2", "network"), tmpdir_path)
    stamps = [0.05 * q for q in range(100)]
    _, _, _, after, replay = _network_run(unit, tmpdir_path, 0.01, 0.12, 0.2, 3, stamps, 2,
                                          snap_at=250)
    assert len(after) == len(replay) > 100
    assert after == replay


# (delay s, loss, bound on the worst length error of the last 60 s, m): the native
# loop's measured values (fleet/tests/decentralized.rs) are 2e-6, 2.3e-5 and ~1e-3
CASES = [(0.0, 0.0, 1e-5), (0.1, 0.0, 1e-4), (0.05, 0.1, 5e-3)]


@pytest.mark.parametrize("delay,loss,bound", CASES)
def test_multi_rate_loop_converges(delay, loss, bound):
    f = fleet("paper-4")
    out = decentral.run(fmus("paper-4"), f, f.duration, f.step, every=5, delay=delay,
                        loss=loss, seed=1, header=csv_header(f))
    worst = worst_length_error(out, f.duration - 60.0)
    t = np.asarray(out["time"])
    stale = int(np.sum((np.asarray(out["status"]).astype(int) & 64 > 0) & (t > 1.0)))
    print(f"\ndelay {delay * 1e3:g} ms, loss {loss:.0%}: worst length error of the last "
          f"60 s {worst:.2e} m, stale robot steps {stale}, lost {out['network.lost'][-1]}"
          f"/{out['network.sent'][-1]}")
    assert worst < bound
    if loss == 0:
        assert stale == 0 and out["network.lost"][-1] == 0


def test_coordinator_silence_stops_and_recovers():
    """limits fleet, network delay 50 ms; the coordinator is silent over [10, 12) s."""
    f = fleet("limits")
    delay, duration = 0.05, 40.0
    out = decentral.run(fmus("limits"), f, duration, f.step, every=5, delay=delay,
                        silence=(10.0, 12.0), header=csv_header(f))
    t = np.asarray(out["time"])
    timeout = 0.25  # [control] reference_timeout (default)
    last_stamp = 9.95
    for i, r in enumerate(f.robots, 1):
        st = np.asarray(out[f"robot[{i}].status"]).astype(int)
        stale = st & 64 > 0
        age = np.asarray(out[f"robot[{i}].ref.age"])
        # stops exactly when its newest reference is older than the timeout
        window = (t > 1.0) & (t < 12.0 + delay + 0.05)
        np.testing.assert_array_equal(stale[window], (t[window] - last_stamp > timeout + 1e-9)
                                      & (t[window] < 12.0 + delay - 1e-9))
        assert np.all(age[stale] > timeout)
        # from then on the command only decelerates, and is zero once stopped
        cmd = [k for k in out if k.startswith(f"robot[{i}].") and
               (k.endswith((".u", ".u_lat")) or ".dq[" in k)]
        during = np.nonzero(stale & (t > 1.0))[0]
        for c in cmd:
            v = np.abs(np.asarray(out[c]))
            assert np.all(np.diff(v[during]) <= 1e-12), c
            assert np.all(v[(t > 10.2 + 2.5) & (t < 12.0)] == 0.0), c
        # resumes with the first fresh reference
        assert not stale[t > 12.0 + delay + 0.01].any()
    assert worst_length_error(out, duration - 5.0) < 1e-2


def test_system_state_round_trip():
    """Every FMU's state saved mid-run and restored: the run repeats exactly."""
    import tempfile
    f = fleet("paper-2")
    tmp = tempfile.mkdtemp()
    s = decentral.System(fmus("paper-2"), len(f.robots), tmp, delay=0.03, loss=0.2, seed=4)
    u1 = s.units["robot-1"].vr["robot[1].u"]
    runs = []
    for k in range(300):
        t = k * f.step
        s.point(k, t, 5)
        if k == 150:
            snap = s.snapshot()
        if k > 150:
            runs.append(s.slaves["robot-1"].getReal([u1])[0])
        s.advance(k, t, f.step, 5)
    s.restore(snap)
    again = []
    for k in range(150, 300):
        t = k * f.step
        s.point(k, t, 5)
        if k > 150:
            again.append(s.slaves["robot-1"].getReal([u1])[0])
        s.advance(k, t, f.step, 5)
    assert runs == again and max(map(abs, runs)) > 0
    s.free()


@pytest.mark.parametrize("kind", ["coordinator", "robot-1", "network"])
def test_misuse_gets_errors(kind, tmpdir_path):
    unit = Unit(fmu_path("paper-3", kind), tmpdir_path)
    MESSAGES.clear()
    s = unit.slave("m")
    s.instantiate(callbacks=callbacks())
    with pytest.raises(FMICallException):
        s.doStep(0.0, 0.01)
    assert "Illegal call sequence" in last_error()
    s.setupExperiment(startTime=0.0)
    s.enterInitializationMode()
    bad = []
    if kind == "network":
        bad = [("network.delay", -0.1), ("network.loss", 1.5), ("network.delay", math.inf)]
    for name, v in bad:
        with pytest.raises(FMICallException):
            s.setReal([unit.vr[name]], [v])
        assert name in last_error()
        s.reset()
        s.setupExperiment(startTime=0.0)
        s.enterInitializationMode()
    s.exitInitializationMode()
    real_in = next(n for n in unit.inputs if unit.var[n].type == "Real")
    with pytest.raises(FMICallException):
        s.setReal([unit.vr[real_in]], [math.nan])
    assert "non-finite" in last_error()
    s.reset()
    start_again(s)
    with pytest.raises(FMICallException):
        s.getReal([len(unit.md.modelVariables) + 5])
    s.reset()
    start_again(s)
    if kind == "network":
        with pytest.raises(FMICallException):  # fixed after initialisation
            s.setReal([unit.vr["network.delay"]], [0.1])
        s.reset()
        start_again(s)
    if kind == "robot-1":
        with pytest.raises(FMICallException):
            s.setInteger([unit.vr["robot[1].ref.seq"]], [-3])
        assert "out of range" in last_error()
        s.reset()
        start_again(s)
    # a foreign FMU state is refused, the instance stays usable
    with pytest.raises(FMICallException):
        s.setFMUstate(s.deSerializeFMUstate(b"CMNPFMU1" + bytes(40)))
    s.doStep(0.0, 0.01)
    s.terminate()
    s.freeInstance()


def start_again(s):
    s.setupExperiment(startTime=0.0)
    s.enterInitializationMode()
    s.exitInitializationMode()


def test_libcosim_multi_rate_loop(tmp_path):
    """libcosim (its own master: per-simulator step decimation, a one-step delay on every
    connection) runs paper-4 decentralized for 60 s with 50 ms delay and 10 % loss. The
    coordinator's own error includes the age of the reports it sees (one coordinator
    step, 50 ms, at 0.21 m/s ≈ 1 cm): bounded by 2 cm, and the loop keeps converging."""
    import subprocess
    pytest.importorskip("libcosimpy")
    r = subprocess.run([sys.executable, str(ROOT / "tests" / "libcosim_decentralized.py"),
                        str(fmus("paper-4")), "6000", str(tmp_path)],
                       capture_output=True, text=True, timeout=600)
    assert r.returncode == 0, r.stderr[-3000:]
    line = next(l for l in r.stdout.splitlines() if l.startswith("slaves"))
    parts = line.split()
    assert parts[1] == "7" and parts[5] == "60000000000", line
    assert float(parts[3]) < 0.02, line
