"""The Dask side: a worker plugin that holds the FMUs, and the scheduling loop.

- `FmuPlugin` carries the two FMU files (bytes, so workers need no shared file system).
  On each worker its `setup` extracts them into the worker's directory; each worker
  thread then gets one controller/plant instance pair, created at its first run, reset
  between runs and freed by `teardown` (when the plugin is unregistered at the end of
  the sweep, or the worker closes).
- `execute` submits the runs that have no result yet, at most `window` at a time, and
  writes each result as it arrives (store.Store). A worker that dies takes its running
  tasks with it, and the results it held of finished ones; the scheduler runs them
  again elsewhere (up to its `allowed-failures`, 3 by default) and a run that kills
  workers more often than that is recorded as failed. A run that raises (an FMU refusing a parameter, a diverging loop) is a result
  too: its status, error and parameters are recorded and the sweep goes on.
"""
import contextlib
import logging
import math
import os
import pathlib
import sys
import tempfile
import time
import uuid
from itertools import islice

from distributed import Client, LocalCluster, as_completed, get_worker
from distributed.diagnostics.plugin import WorkerPlugin

from . import store
from .loop import Options, RunFailed, Workspace


class FmuPlugin(WorkerPlugin):
    """The two FMUs of a sweep, extracted on every worker (see the module doc), and what
    every run shares (the sweep, its duration and step), so a task carries only its Run."""

    def __init__(self, name, controller_fmu, plant_fmu, sweep, duration, step):
        self.name = name
        self.sweep, self.duration, self.step = sweep, duration, step
        self.files = {"controller": pathlib.Path(controller_fmu).read_bytes(),
                      "plant": pathlib.Path(plant_fmu).read_bytes()}
        self.workspace = None

    def setup(self, worker):
        d = pathlib.Path(tempfile.mkdtemp(prefix="fmus-", dir=worker.local_directory))
        for kind, data in self.files.items():
            (d / f"{kind}.fmu").write_bytes(data)
        self.workspace = Workspace(d / "controller.fmu", d / "plant.fmu")

    def teardown(self, worker):
        if self.workspace is not None:
            self.workspace.close()
            self.workspace = None


def attempt(sweep, pair, run, duration, step, worker="", record_all=False):
    """Runs `run` on `pair`: (result row with status ok, failed or diverged, the recorded
    columns when `record_all` and the run finished, else None)."""
    opts = Options(**sweep.metrics["options"])
    t0 = time.perf_counter()
    rec = None
    try:
        metrics, rec = pair.simulate(run, duration, step, opts, record_all)
        status, error = "ok", ""
    except RunFailed as e:
        metrics, status, error = None, e.status, str(e)
    r = store.row(sweep, run, status, error, metrics, worker, time.perf_counter() - t0)
    return r, (pair.columns(rec) if rec is not None else None)


def _task(plugin_name, run):
    """What a worker runs: one sweep run on this thread's FMU pair."""
    w = get_worker()
    p = w.plugins[plugin_name]
    r, _ = attempt(p.sweep, p.workspace.pair(), run, p.duration, p.step,
                   worker=f"{w.address} (pid {os.getpid()})")
    return r


@contextlib.contextmanager
def connect(scheduler=None, workers=2):
    """A client of the cluster at `scheduler`, or of a new local cluster of `workers`
    single-threaded worker processes (closed at the end)."""
    if scheduler:
        with Client(scheduler) as client:
            yield client
        return
    with LocalCluster(n_workers=workers, threads_per_worker=1, processes=True,
                      dashboard_address=":0", silence_logs=logging.ERROR) as cluster, \
            Client(cluster) as client:
        yield client


def slots(client):
    """Worker threads of the cluster now."""
    return sum(w["nthreads"] for w in client.scheduler_info()["workers"].values())


def execute(client, sweep, fmus, out, duration, step, todo, progress=None, on_result=None):
    """Runs the run ids `todo` on `client`'s cluster, writing each result to
    store.Store `out` as it arrives. `progress(row)` and `on_result(row, client)` are
    called after each write. Returns (rows written, wall seconds, worker slots)."""
    name = f"comanip-sweep-{out.fingerprint}-{uuid.uuid4().hex[:6]}"
    if not client.scheduler_info()["workers"]:
        print(f"waiting for a worker to join {client.scheduler.address} …", file=sys.stderr)
        client.wait_for_workers(1)
    client.register_plugin(FmuPlugin(name, fmus["controller"], fmus["plant"], sweep, duration,
                                     step), name=name)
    n_slots = slots(client)
    window = max(16, 4 * n_slots)
    pending, ac, it = {}, as_completed(), iter(todo)

    def submit(k):
        for r in islice(it, k):
            run = sweep.sample(r)
            f = client.submit(_task, name, run, pure=False,
                              key=f"run-{r}-{uuid.uuid4().hex[:8]}")
            pending[f.key] = run
            ac.add(f)

    t0, written = time.perf_counter(), 0
    try:
        submit(window)
        for f in ac:
            if f.status in ("pending", "lost"):
                # It finished on a worker that died before its result was read: the
                # scheduler computes it again elsewhere; wait for that.
                ac.add(f)
                continue
            run = pending.pop(f.key)
            if f.status == "finished":
                r = f.result()
            else:  # the scheduler gave up on it (KilledWorker), or it was cancelled
                try:
                    e = f.exception()
                except Exception as cancelled:  # noqa: BLE001 (recorded, not raised)
                    e = cancelled
                r = store.row(sweep, run, "failed", f"{type(e).__name__}: {e}")
            f.release()
            out.write(r)
            written += 1
            if progress:
                progress(r)
            if on_result:
                on_result(r, client)
            submit(1)
            if written % 100 == 0:  # the cluster may grow (adaptive, workers joining)
                n_slots = max(n_slots, slots(client))
    finally:
        for f in list(ac.futures):
            f.cancel()
        with contextlib.suppress(Exception):
            client.unregister_worker_plugin(name)  # frees every worker's FMU instances
    return written, time.perf_counter() - t0, n_slots


def throughput(written, wall, n_slots, rows):
    """Runs per second per worker (wall clock), and per busy worker-second."""
    busy = sum(r["elapsed_s"] for r in rows)
    return {"runs": written, "workers": n_slots, "wall_s": round(wall, 3),
            "runs_per_s_per_worker": written / wall / n_slots if wall > 0 and n_slots else math.nan,
            "runs_per_busy_s": written / busy if busy > 0 else math.nan}
