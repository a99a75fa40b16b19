"""Results on disk: one Parquet file per finished run, written as it finishes.

    OUT/sweep.json              the sweep file's text, the FMUs' SHA-256, the fingerprint
    OUT/runs/run-00000042.parquet   one row: run id, status, error, metrics, parameters
    OUT/results.parquet         every run, sorted by run id (rebuilt by `consolidate`)
    OUT/sessions.json           one entry per `run` session: runs, workers, wall time

A run file is written to a temporary name and renamed, so a sweep killed at any moment
leaves only whole files; a rerun skips every run that has one (failed runs too, unless
asked to retry them). A directory holds one sweep: rerunning a changed sweep file (other
seed, parameters, metrics) or with rebuilt FMUs into it is refused.
"""
import hashlib
import json
import os
import pathlib
import time

import pyarrow as pa
import pyarrow.compute  # noqa: F401 (pa.compute)
import pyarrow.dataset as ds
import pyarrow.parquet as pq

from .spec import SweepError

STATUSES = ("ok", "failed", "diverged")


def sha256(path):
    return hashlib.sha256(pathlib.Path(path).read_bytes()).hexdigest()


def run_file(out, run_id):
    """OUT/runs/run-<id>.parquet."""
    return pathlib.Path(out) / "runs" / f"run-{run_id:08d}.parquet"


def schema(sweep):
    """Columns: run_id, grid, status, error, worker, elapsed_s, the metrics, one `vary:`
    column per sweep entry (its draw) and one column per parameter set (its value)."""
    fields = [("run_id", pa.int64()), ("grid", pa.int64()), ("status", pa.string()),
              ("error", pa.string()), ("worker", pa.string()), ("elapsed_s", pa.float64())]
    fields += [(m, pa.float64()) for m in sweep.metrics["names"]]
    fields += [(f"vary:{e.label}", pa.float64()) for e in sweep.entries]
    fields += [(t.column, pa.float64()) for t in sweep.targets]
    return pa.schema(fields)


def row(sweep, run, status, error="", metrics=None, worker="", elapsed=0.0):
    """One result row (every column of `schema`; NaN metrics for a run that failed)."""
    r = {"run_id": run.run_id, "grid": run.grid, "status": status, "error": error,
         "worker": worker, "elapsed_s": float(elapsed)}
    for m in sweep.metrics["names"]:
        r[m] = float((metrics or {}).get(m, float("nan")))
    for label, d in run.draws.items():
        r[f"vary:{label}"] = d
    for t in sweep.targets:
        r[t.column] = float(getattr(run, t.section)[t.name])
    return r


class Store:
    """The output directory of one sweep (checked, not yet written: see `open`)."""

    def __init__(self, out, sweep, fmus):
        self.out = pathlib.Path(out)
        self.runs_dir = self.out / "runs"
        self.schema = schema(sweep)
        hashes = {k: sha256(p) for k, p in fmus.items()}
        self.fingerprint = sweep.fingerprint(hashes)
        meta = self.out / "sweep.json"
        if meta.is_file():
            old = json.loads(meta.read_text())
            if old.get("fingerprint") != self.fingerprint:
                raise SweepError(
                    f"{self.out} holds the results of another sweep (fingerprint "
                    f"{old.get('fingerprint')}, this one {self.fingerprint}: a different "
                    "sweep file or rebuilt FMUs); choose another --out or delete it")
        self.meta = {
            "fingerprint": self.fingerprint, "sweep_file": str(sweep.path),
            "sweep_text": sweep.text, "runs": sweep.total,
            "fmus": {k: {"path": str(pathlib.Path(p).resolve()), "sha256": hashes[k]}
                     for k, p in fmus.items()}}

    def open(self):
        """Creates OUT (and OUT/runs) and records the sweep in OUT/sweep.json."""
        self.runs_dir.mkdir(parents=True, exist_ok=True)
        (self.out / "sweep.json").write_text(json.dumps(self.meta, indent=1))

    def statuses(self):
        """run id → status of every run with a file."""
        files = sorted(self.runs_dir.glob("run-*.parquet"))
        if not files:
            return {}
        t = ds.dataset([str(f) for f in files], schema=self.schema).to_table(
            columns=["run_id", "status"])
        return dict(zip(t.column("run_id").to_pylist(), t.column("status").to_pylist()))

    def write(self, r):
        p = run_file(self.out, r["run_id"])
        tmp = p.with_suffix(f".tmp{os.getpid()}")
        pq.write_table(pa.Table.from_pylist([r], schema=self.schema), tmp)
        os.replace(tmp, p)

    def consolidate(self, total):
        """Writes OUT/results.parquet (the run files of ids < `total`, sorted by run id);
        returns it as a pandas DataFrame."""
        files = sorted(self.runs_dir.glob("run-*.parquet"))
        t = ds.dataset([str(f) for f in files], schema=self.schema).to_table() if files \
            else self.schema.empty_table()
        t = t.filter(pa.compute.field("run_id") < total).sort_by("run_id")
        pq.write_table(t, self.out / "results.parquet")
        return t.to_pandas()

    def log_session(self, entry):
        p = self.out / "sessions.json"
        sessions = json.loads(p.read_text()) if p.is_file() else []
        sessions.append(dict(entry, finished=time.strftime("%Y-%m-%dT%H:%M:%S")))
        p.write_text(json.dumps(sessions, indent=1))


def read_run(out, run_id):
    """The stored row of one run (dict), or None."""
    p = run_file(out, run_id)
    return pq.read_table(p).to_pylist()[0] if p.is_file() else None


def load_results(out):
    """OUT/results.parquet as a pandas DataFrame."""
    return pq.read_table(pathlib.Path(out) / "results.parquet").to_pandas()
