"""comanip_sweep (python/comanip_sweep/) on paper-2: small sweeps (20 runs of 3 s) on
local Dask clusters.

- the true formation error the sweep computes from the plant's end-effectors equals the
  controller FMU's own error in the nominal loop (independent implementations);
- a reused, reset FMU pair gives the results of a fresh one;
- the same seed gives identical results on 1 worker, 2 workers, and an external
  scheduler with a two-thread worker (one FMU pair per thread);
- a sweep killed midway (SIGKILL of the whole process group) resumes: the rerun keeps
  the finished runs' files and the union equals a fresh sweep;
- failure isolation: runs refused by the FMU (negative gain, zero substeps) or stopped
  by the divergence bound are recorded with their error and parameters, the others
  complete, with the values an in-process run of the same parameters gives;
- a worker killed while it holds a run: the run is done elsewhere, nothing is lost;
- bad input (unknown parameter, unsamplable distribution, …) is an error naming the
  key before any run;
- replay by run id reproduces the stored metrics; the report's percentiles are those of
  the results table; another sweep into the same directory is refused;
- model error on the plant's link lengths (parameters of the plant FMU): the true
  end-effectors move, the controller's belief does not.
"""
import contextlib
import json
import math
import os
import pathlib
import signal
import subprocess
import sys
import time

import numpy as np
import pandas as pd
import pytest

from conftest import ROOT, fmu_path

sys.path.insert(0, str(ROOT / "python"))
from comanip_sweep import cli, cluster, spec, store  # noqa: E402
from comanip_sweep.loop import METRICS, Options, Workspace  # noqa: E402

FLEET = "paper-2"
RUNS = 10  # per grid point; two grid points: 20 runs
ENV = dict(os.environ, PYTHONPATH=os.pathsep.join([str(ROOT / "python"), str(ROOT / "tests")]),
           MPLBACKEND="Agg")
# every column but where and how long a run took
VOLATILE = ["worker", "elapsed_s"]

SWEEP = """
name = "test"
fleet = "{fleet}"
seed = 7
runs = {runs}
duration = {duration}
[metrics]
window = 1.0
transient = 1.0
tolerance = 0.05
{metrics}
[master]
"noise.position" = {{ uniform = [0.0, 0.003] }}
"noise.angle" = 0.002
delay = {{ choice = [0, 1] }}
[controller]
"gains.k1" = {{ grid = [0.4, 0.6] }}
{controller}
[plant]
"robot[*].x0" = {{ normal = [0.0, 0.03], apply = "offset" }}
"robot[*].arm[*].q0[*]" = {{ uniform = [-0.03, 0.03], apply = "offset" }}
{plant}
"""


def write_sweep(d, name="sweep.toml", runs=RUNS, duration=3.0, metrics="", controller="",
                plant=""):
    p = pathlib.Path(d) / name
    p.write_text(SWEEP.format(fleet=ROOT / "examples/fleets" / f"{FLEET}.toml", runs=runs,
                              duration=duration, metrics=metrics, controller=controller,
                              plant=plant))
    return p


@pytest.fixture(scope="module")
def fmus():
    return fmu_path(FLEET, "controller").parent


@pytest.fixture(scope="module")
def work(tmp_path_factory):
    return tmp_path_factory.mktemp("sweep")


def run_cli(*args):
    return cli.main(["run", *map(str, args), "--no-progress"])


@pytest.fixture(scope="module")
def shared():
    """A local cluster of 2 workers for the tests that do not start their own: its
    scheduler's address, for `--scheduler`."""
    from distributed import LocalCluster
    with LocalCluster(n_workers=2, threads_per_worker=1, dashboard_address=":0") as lc:
        yield lc.scheduler_address


def results(out):
    return store.load_results(out).drop(columns=VOLATILE)


@pytest.fixture(scope="module")
def reference(fmus, work, shared):
    """The sweep on the shared cluster of 2 workers."""
    p = write_sweep(work, "ref.toml")
    assert run_cli(p, "--fmus", fmus, "--out", work / "ref", "--scheduler", shared) == 0
    return results(work / "ref")


def test_true_error_is_the_controllers_in_the_nominal_loop(fmus, work):
    ws = Workspace(fmus / "controller.fmu", fmus / "plant.fmu")
    try:
        pair = ws.pair()
        nominal = spec.Run(0, 0, 0, {}, {}, {}, {})
        _, rec = pair.simulate(nominal, 5.0, 0.01, Options(), record_all=True)
        cols = pair.columns(rec)
        m = len(pair.err)
        diff = max(float(np.max(np.abs(cols[f"true.error[{k}]"] - cols[f"formation.error[{k}]"])))
                   for k in range(1, m + 1))
        assert diff < 1e-12
        # with noise the controller's error is not the true one
        noisy = spec.Run(0, 0, 0, {}, {}, {"noise.position": 0.003}, {})
        _, rec = pair.simulate(noisy, 1.0, 0.01, Options(), record_all=True)
        cols = pair.columns(rec)
        assert max(float(np.max(np.abs(cols["true.error[1]"] - cols["formation.error[1]"]))),
                   0.0) > 1e-4
    finally:
        ws.close()


def test_reset_pair_equals_fresh_pair(fmus, work):
    p = write_sweep(work, "reset.toml")
    sweep, f, duration, step = cli.prepare(p, fmus)
    a, b = sweep.sample(3), sweep.sample(4)
    rows = []
    for order in ([a, b, a], [a]):
        ws = Workspace(f["controller"], f["plant"])
        try:
            pair = ws.pair()
            rows.append([cluster.attempt(sweep, pair, r, duration, step)[0] for r in order])
        finally:
            ws.close()
    strip = [{k: v for k, v in r.items() if k not in VOLATILE} for r in rows[0] + rows[1]]
    assert strip[0] == strip[2] == strip[3]
    assert strip[0]["status"] == "ok" and strip[0] != strip[1]


def test_one_worker_equals_two(reference, fmus, work):
    # the default local cluster (here of one worker) against the two-worker reference
    p = write_sweep(work, "one.toml")
    assert run_cli(p, "--fmus", fmus, "--out", work / "one", "--workers", 1) == 0
    one = results(work / "one")
    assert len(reference) == 2 * RUNS and (reference.status == "ok").all()
    pd.testing.assert_frame_equal(one, reference)
    # the runs differ from each other (noise, offsets, delay and the grid are applied)
    assert reference.steady_len.nunique() == len(reference)
    assert set(reference["vary:controller:gains.k1"]) == {0.4, 0.6}
    assert set(reference["vary:master:delay"]) == {0.0, 1.0}


def test_external_scheduler_and_two_thread_worker(reference, fmus, work):
    sched_file = work / "scheduler.json"
    procs = [subprocess.Popen([sys.executable, "-m", "distributed.cli.dask_scheduler",
                               "--host", "127.0.0.1", "--port", "0", "--no-dashboard",
                               "--scheduler-file", str(sched_file)], env=ENV,
                              stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)]
    try:
        for _ in range(300):
            if sched_file.is_file() and sched_file.stat().st_size:
                break
            time.sleep(0.1)
        address = json.loads(sched_file.read_text())["address"]
        assert address.startswith("tcp://127.0.0.1:")
        procs.append(subprocess.Popen(
            [sys.executable, "-m", "distributed.cli.dask_worker", address, "--nthreads", "2",
             "--nworkers", "1", "--no-dashboard", "--local-directory", str(work / "wdir")],
            env=ENV, cwd=work, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL))
        from distributed import Client
        with Client(address) as c:
            c.wait_for_workers(1, timeout=60)
        p = write_sweep(work, "ext.toml")
        assert run_cli(p, "--fmus", fmus, "--out", work / "ext", "--scheduler", address) == 0
    finally:
        for proc in reversed(procs):
            proc.terminate()
            with contextlib.suppress(subprocess.TimeoutExpired):
                proc.wait(timeout=20)
            if proc.poll() is None:
                proc.kill()
    ext = store.load_results(work / "ext")
    assert ext.worker.nunique() == 1  # one worker process, two threads
    pd.testing.assert_frame_equal(ext.drop(columns=VOLATILE), reference)


def test_killed_sweep_resumes(shared, fmus, work):
    # 20 runs of 20 s on one worker (~0.15 s each): killed after the third result
    p = write_sweep(work, "kill.toml", duration=20.0)
    out = work / "kill"
    cmd = [sys.executable, "-m", "comanip_sweep", "run", str(p), "--fmus", str(fmus),
           "--out", str(out), "--workers", "1", "--no-progress"]
    proc = subprocess.Popen(cmd, env=ENV, start_new_session=True,
                            stdout=subprocess.DEVNULL, stderr=subprocess.PIPE)
    try:
        while len(list((out / "runs").glob("run-*.parquet"))) < 3 and proc.poll() is None:
            time.sleep(0.01)
    finally:
        os.killpg(proc.pid, signal.SIGKILL)  # the sweep and its cluster's processes
        proc.wait()
    assert proc.returncode == -signal.SIGKILL, proc.stderr.read().decode()
    before = {f.name: f.stat().st_mtime_ns for f in (out / "runs").glob("run-*.parquet")}
    assert 3 <= len(before) < 2 * RUNS
    assert not (out / "results.parquet").exists()
    assert run_cli(p, "--fmus", fmus, "--out", out, "--scheduler", shared) == 0
    after = {f.name: f.stat().st_mtime_ns for f in (out / "runs").glob("run-*.parquet")}
    assert len(after) == 2 * RUNS
    assert all(after[n] == t for n, t in before.items())  # finished runs were not rerun
    resumed = results(out)
    fresh_p = write_sweep(work, "kill-fresh.toml", duration=20.0)
    assert run_cli(fresh_p, "--fmus", fmus, "--out", work / "kill-fresh", "--scheduler",
                   shared) == 0
    pd.testing.assert_frame_equal(resumed, results(work / "kill-fresh"))


def test_limit_then_more_runs_extends_the_sweep(reference, shared, fmus, work):
    p = write_sweep(work, "grow.toml", runs=RUNS // 2)
    out = work / "grow"
    assert run_cli(p, "--fmus", fmus, "--out", out, "--scheduler", shared, "--limit", 4) == 0
    assert len(store.load_results(out)) == 4
    assert run_cli(p, "--fmus", fmus, "--out", out, "--scheduler", shared) == 0
    assert len(store.load_results(out)) == RUNS
    p = write_sweep(work, "grow.toml", runs=RUNS)  # more runs: the first ones are kept
    assert run_cli(p, "--fmus", fmus, "--out", out, "--scheduler", shared) == 0
    pd.testing.assert_frame_equal(results(out), reference)


def test_failures_are_isolated(shared, fmus, work):
    p = write_sweep(work, "fail.toml", metrics="diverged = 0.3",
                    controller='"gains.k2" = { choice = [1.0, -1.0] }',
                    plant='substeps = { choice = [1, 0] }\n'
                          '"robot[1].y0" = { choice = [0.0, 1.0], apply = "offset" }')
    out = work / "fail"
    assert run_cli(p, "--fmus", fmus, "--out", out, "--scheduler", shared) == 0
    df = store.load_results(out)
    assert len(df) == 2 * RUNS
    bad_gain = df["controller:gains.k2"] < 0
    bad_sub = df["plant:substeps"] == 0
    far = df["vary:plant:robot[1].y0"] > 0
    failed = bad_gain | bad_sub
    assert (df.status[failed] == "failed").all()
    assert df.error[bad_gain].str.contains("gains.k2").all()
    assert df.error[bad_sub & ~bad_gain].str.contains("substeps").all()
    assert (df.status[~failed & far] == "diverged").all()
    assert df.error[~failed & far].str.contains("diverged").all()
    ok = ~failed & ~far
    assert ok.any() and (failed & ~bad_gain).any() and (~failed & far).any()
    assert (df.status[ok] == "ok").all() and df.steady_len[ok].notna().all()
    assert df.steady_len[~ok].isna().all()
    # the runs after failures on a worker equal runs on a fresh pair
    sweep, f, duration, step = cli.prepare(p, fmus)
    ws = Workspace(f["controller"], f["plant"])
    try:
        for r in df.run_id[ok]:
            row, _ = cluster.attempt(sweep, ws.pair(), sweep.sample(int(r)), duration, step)
            assert row["steady_len"] == df.steady_len[df.run_id == r].item()
    finally:
        ws.close()


def test_dead_worker_runs_are_retried(reference, fmus, work):
    from distributed import Client, LocalCluster
    p = write_sweep(work, "dead.toml")
    sweep, f, duration, step = cli.prepare(p, fmus)
    out = store.Store(work / "dead", sweep, f)
    out.open()
    killed = {}

    def kill_a_busy_worker(_row, client):
        if killed:
            return
        pids = client.run(os.getpid)
        for addr, keys in client.processing().items():
            if not keys:
                continue
            os.kill(pids[addr], signal.SIGSTOP)  # frozen: it can finish nothing now
            time.sleep(0.3)                       # let messages already sent arrive
            keys = client.processing(workers=[addr])[addr]
            if keys:
                os.kill(pids[addr], signal.SIGKILL)
                killed.update(addr=addr, runs={int(str(k).split("-")[1]) for k in keys})
                return
            os.kill(pids[addr], signal.SIGCONT)

    with LocalCluster(n_workers=2, threads_per_worker=1, dashboard_address=":0") as lc, \
            Client(lc) as client:
        cluster.execute(client, sweep, f, out, duration, step, range(sweep.total),
                        on_result=kill_a_busy_worker)
    assert killed["runs"], "no worker held a run when one was killed"
    df = out.consolidate(sweep.total)
    assert (df.status == "ok").all() and len(df) == sweep.total
    redone = df[df.run_id.isin(killed["runs"])]
    assert len(redone) == len(killed["runs"])
    assert not redone.worker.str.startswith(killed["addr"] + " ").any()
    pd.testing.assert_frame_equal(df.drop(columns=VOLATILE), reference)


BAD = [  # (where in the sweep file, what, the error must say)
    ("controller", '"gains.k9" = 1.0', "unknown parameter 'gains.k9' of controller.fmu"),
    ("plant", '"robot[*].z0" = 1.0', "unknown parameter 'robot[*].z0' of plant.fmu"),
    ("plant", '"robot[1].x" = 1.0', "not a parameter"),
    ("plant", '"gains.k1" = 1.0', "unknown parameter 'gains.k1' of plant.fmu"),
    ("controller", '"gains.k3" = { uniform = [1.0, 0.5] }', "cannot sample: low 1 > high 0.5"),
    ("controller", '"gains.k3" = { normal = [1.0, -0.1] }', "σ must be ≥ 0"),
    ("controller", '"gains.k3" = { loguniform = [0.0, 1.0] }', "bounds must be > 0"),
    ("controller", '"gains.k3" = { beta = [1.0, 2.0] }', "unknown key(s) beta"),
    ("controller", '"gains.k3" = { apply = "offset" }', "expected exactly one of"),
    ("controller", '"gains.k3" = { uniform = [0.1, 0.2], normal = [1, 1] }',
     "expected exactly one of"),
    ("controller", '"gains.k3" = { uniform = [0.1] }', "expected 2 numbers, got 1"),
    ("controller", '"gains.k3" = { choice = [] }', "non-empty list"),
    ("controller", '"gains.k*" = 0.5', "gains.k1 is also set by controller:gains.k1"),
    ("plant", "substeps = { uniform = [1, 3] }", "substeps is an integer parameter"),
    ("plant", "substeps = 1.5", "integer parameter, got 1.5"),
    ("metrics", 'names = ["steady"]', "unknown metric 'steady'"),
    ("plant", "[master2]\nx = 1", "unknown key(s) master2"),
]


@pytest.mark.parametrize("where,extra,message", BAD)
def test_bad_input_stops_before_any_run(where, extra, message, fmus, work, capsys):
    d = work / "bad"
    d.mkdir(exist_ok=True)
    p = write_sweep(d, **{where: extra})
    out = d / "out"
    assert run_cli(p, "--fmus", fmus, "--out", out) == 2
    err = capsys.readouterr().err
    assert message in err
    assert not out.exists()


def test_unsamplable_master_draw_names_the_run(fmus, work, capsys):
    d = work / "bad-master"
    d.mkdir(exist_ok=True)
    p = write_sweep(d)
    p.write_text(p.read_text().replace('"noise.angle" = 0.002',
                                       '"noise.angle" = { normal = [0.0, 0.01] }'))
    assert run_cli(p, "--fmus", fmus, "--out", d / "out") == 2
    assert "master:noise.angle: run " in capsys.readouterr().err
    assert not (d / "out").exists()


def test_sampling_is_keyed_by_seed_and_run_id(fmus, work):
    a, _, _, _ = cli.prepare(write_sweep(work, "s1.toml", runs=RUNS), fmus)
    b, _, _, _ = cli.prepare(write_sweep(work, "s2.toml", runs=3 * RUNS), fmus)
    for r in range(a.total):
        assert a.sample(r) == b.sample(r)
    c, _, _, _ = cli.prepare(work / "s1.toml", fmus, text=(work / "s1.toml").read_text()
                             .replace("seed = 7", "seed = 8"))
    assert c.sample(0).plant != a.sample(0).plant
    # offsets: nominal + draw, with the nominal from the modelDescription start values
    x0 = {t.name: t.nominal for t in a.targets if t.name.endswith(".x0")}
    run = a.sample(5)
    for name, nominal in x0.items():
        assert run.plant[name] != nominal and abs(run.plant[name] - nominal) < 0.2


def test_replay_reproduces_a_run_and_writes_its_trajectory(reference, fmus, work, capsys):
    worst = int(reference.sort_values("steady_len").run_id.iloc[-1])
    csv = work / "replay.csv"
    assert cli.main(["replay", str(work / "ref"), str(worst), "--csv", str(csv)]) == 0
    text = capsys.readouterr().out
    assert "DIFFERENT" not in text and text.count(" same") == len(METRICS)
    from comanip_plots.data import read_csv
    cols = read_csv(csv)
    lens = [k for k in (1, 2, 3, 4)]  # P (x, y, z) and d_1 of the two-end-effector fleet
    err = np.max(np.abs(np.column_stack([cols[f"true.error[{k}]"] for k in lens])), axis=1)
    late = cols["time"] >= 3.0 - 1.0 - 1e-9
    stored = reference[reference.run_id == worst].iloc[0]
    assert err[late].max() == pytest.approx(stored.steady_len, rel=1e-11)  # 12 digits
    # the convergence times: the sample after the last one at or above the bound
    for name, bound in (("t_converge", 0.05), ("t_settle", stored.steady_len + 0.05)):
        above = np.nonzero(err >= bound)[0]
        want = cols["time"][above[-1] + 1] if len(above) else 0.0
        assert stored[name] == pytest.approx(want, abs=1e-9), name


def test_report_percentiles_are_those_of_the_table(reference, work):
    text = (work / "ref" / "report.md").read_text()
    x = reference.steady_len.to_numpy()
    row = next(line for line in text.splitlines() if line.startswith("| steady_len (m) |"))
    cells = [c.strip() for c in row.strip("|").split("|")][2:]
    want = [np.percentile(x, 50), np.percentile(x, 95), np.percentile(x, 99), x.max()]
    assert [float(c) for c in cells] == pytest.approx(want, rel=5.01e-3)  # 3 digits
    # runs that never converged are counted, not silently left out of the percentiles
    never = int(reference.t_converge.isna().sum())
    row = next(line for line in text.splitlines() if line.startswith("| t_converge (s) |"))
    assert (f"; {never} never did)" in row) == (never > 0)
    worst = reference.sort_values("steady_len", ascending=False).run_id.iloc[0]
    assert f"replay {work / 'ref'} {worst}`" in text
    from PIL import Image
    with Image.open(work / "ref" / "percentiles.png") as im:
        assert im.size[0] > 600
    assert (work / "ref" / "convergence.png").is_file()
    sessions = json.loads((work / "ref" / "sessions.json").read_text())
    assert sessions[-1]["runs"] == 2 * RUNS and sessions[-1]["workers"] == 2
    assert math.isfinite(sessions[-1]["runs_per_s_per_worker"])


def test_another_sweep_into_the_same_out_is_refused(reference, fmus, work, capsys):
    p = write_sweep(work, "other.toml")
    p.write_text(p.read_text().replace("seed = 7", "seed = 8"))
    assert run_cli(p, "--fmus", fmus, "--out", work / "ref") == 2
    assert "holds the results of another sweep" in capsys.readouterr().err
    assert len(list((work / "ref" / "runs").glob("*.parquet"))) == 2 * RUNS


def test_doc_section(reference, work, capsys):
    images = work / "doc"
    images.mkdir()
    assert cli.main(["doc", str(work / "ref"), "--images", str(images), "--prefix", "x",
                     "--replay", "cargo xtask sweep S --replay"]) == 0
    text = capsys.readouterr().out
    assert text.startswith("## Sweep test\n") and "| steady_len (m) |" in text
    assert "(x-percentiles.png)" in text and "(x-convergence.png)" in text
    assert (images / "x-percentiles.png").read_bytes() == \
        (work / "ref" / "percentiles.png").read_bytes()
    worst = reference.sort_values("steady_len", ascending=False).run_id.iloc[0]
    assert f"`cargo xtask sweep S --replay {worst}`" in text


LINKS = '"robot[*].arm[*].links[*]" = { choice = [0.05], apply = "scale" }'


def test_model_error_on_the_plants_links(shared, fmus, work):
    """Model error = the plant's geometry off while the controller keeps the nominal
    fleet. The plant FMU has its links and mounts as parameters; links 5 % long move the
    true end-effectors (checked against the arm's
    forward kinematics of comanip_plots.fleet) and leave a true formation error that the
    controller, closing the loop on its nominal model, does not see."""
    from comanip_plots.fleet import Arm, arm_points, load
    p = work / "links.toml"
    p.write_text(f'fleet = "{ROOT / "examples/fleets" / f"{FLEET}.toml"}"\nseed = 1\n'
                 f'duration = 20.0\n[metrics]\nwindow = 5.0\n[plant]\n{LINKS}\n')
    plant = spec.Parameters(fmus / "plant.fmu", "plant")
    assert {"robot[1].arm[1].links[1]", "robot[1].arm[1].mount[2]"} <= set(plant.params)
    assert run_cli(p, "--fmus", fmus, "--out", work / "links", "--scheduler", shared) == 0
    r = store.load_results(work / "links").iloc[0]
    assert r.status == "ok"
    assert r.steady_len > 5e-3 and r.believed_steady_len < 1e-4
    sweep, f, _, _ = cli.prepare(p, fmus)
    ws = Workspace(f["controller"], f["plant"])
    try:
        _, cols = cluster.attempt(sweep, ws.pair(), sweep.sample(0), 0.01, 0.01,
                                  record_all=True)
    finally:
        ws.close()
    fleet = load(ROOT / "examples/fleets" / f"{FLEET}.toml")
    robot, arm = fleet.robots[0], fleet.robots[0].arms[0]
    pose = fleet.resolved["robot"][0]["pose"]
    q0 = fleet.resolved["robot"][0]["arm"][0]["q"]
    long_arm = Arm(arm.mount, tuple(1.05 * x for x in arm.links))
    want = arm_points(*pose, q0, long_arm, robot.height)[-1]
    got = [cols[f"ee[1].{c}"][0] for c in "xyz"]
    assert got == pytest.approx(want, abs=1e-12)
