"""Command line: python -m comanip_sweep {fleet,run,replay,report} …

    fleet SWEEP                       print the fleet file the sweep names (for xtask)
    run SWEEP --fmus DIR --out OUT [--scheduler ADDR | --workers N] [--limit N]
        [--retry-failed] [--dry-run] [--no-progress]
    replay OUT RUN_ID [--csv FILE]    rerun one run in this process, compare, write its CSV
    report OUT                        rewrite OUT/report.md and the figures
    doc OUT --images DIR --prefix P --replay CMD   the report as a section (stdout)

`run` checks the whole sweep (parameter names against the FMUs, every draw) before it
starts any run, skips the runs OUT already has, and resumes after an interruption.
"""
import argparse
import json
import math
import pathlib
import shlex
import shutil
import sys
import tomllib
import zipfile

from comanip_plots.data import write_csv
from tqdm import tqdm

from . import cluster, report, store
from .loop import Workspace
from .spec import SweepError, load

EXIT_INTERRUPTED = 130


def embedded_fleet(fmu):
    with zipfile.ZipFile(fmu) as z:
        return z.read("resources/fleet.toml").decode()


def prepare(sweep_path, fmus_dir, text=None):
    """(sweep, fmus {controller, plant: path}, duration, step), checked. `text`: the sweep
    as recorded with its results (then the FMUs' own fleet counts, whatever the fleet file
    has become since)."""
    d = pathlib.Path(fmus_dir)
    fmus = {k: d / f"{k}.fmu" for k in ("controller", "plant")}
    for p in fmus.values():
        if not p.is_file():
            raise SweepError(f"{p}: no such FMU (cargo xtask sweep builds them)")
    sweep = load(sweep_path, fmus["controller"], fmus["plant"], text=text)
    built_from = embedded_fleet(fmus["controller"])
    if text is None and sweep.fleet.is_file() and sweep.fleet.read_text() != built_from:
        raise SweepError(f"{d}: these FMUs were built from another fleet than "
                         f"{sweep.fleet}; rebuild them (cargo xtask sweep does)")
    sim = tomllib.loads(built_from).get("simulation", {})
    duration = sweep.duration or float(sim.get("duration", 30.0))
    step = sweep.step or float(sim.get("step", 0.01))
    return sweep, fmus, duration, step


def replay_command(out):
    return f"python -m comanip_sweep replay {shlex.quote(str(out))}"


def cmd_run(a):
    sweep, fmus, duration, step = prepare(a.sweep, a.fmus)
    out = store.Store(a.out, sweep, fmus)
    done = out.statuses()
    todo = [r for r in range(sweep.total)
            if r not in done or (a.retry_failed and done[r] != "ok")]
    if a.limit is not None:
        todo = todo[:a.limit]
    print(f"sweep {sweep.name}: {sweep.total} runs ({sweep.grid_size} grid point(s) × "
          f"{sweep.runs}) of {duration:g} s at {step:g} s; {len(done)} already in "
          f"{a.out}, {len(todo)} to run", file=sys.stderr)
    for e in sweep.entries:
        print(f"  {e.label}: {e.dist} {list(e.args)} apply={e.apply} -> "
              f"{len(e.targets)} parameter(s)", file=sys.stderr)
    if a.dry_run:
        return 0
    out.open()
    session, code = None, 0
    if todo:
        rows = []
        bar = tqdm(total=len(todo), unit="run", desc=sweep.name, disable=a.no_progress,
                   file=sys.stderr)

        def progress(r):
            rows.append(r)
            bar.update(1)
            bar.set_postfix(failed=sum(x["status"] != "ok" for x in rows), refresh=False)
        try:
            with cluster.connect(a.scheduler, a.workers) as client:
                written, wall, n_slots = cluster.execute(client, sweep, fmus, out, duration,
                                                         step, todo, progress=progress)
        except KeyboardInterrupt:
            code = EXIT_INTERRUPTED
            written, wall, n_slots = len(rows), math.nan, 0
        finally:
            bar.close()
        if code == 0:
            session = cluster.throughput(written, wall, n_slots, rows)
            out.log_session(session)
            print(f"{written} runs in {wall:.1f} s on {n_slots} worker(s): "
                  f"{session['runs_per_s_per_worker']:.3g} runs/s/worker "
                  f"({session['runs_per_busy_s']:.3g} runs per busy worker-second)",
                  file=sys.stderr)
    df = out.consolidate(sweep.total)
    report.write(a.out, sweep, df, replay_command(a.out), session)
    counts = df.status.value_counts().to_dict()
    print(f"{a.out}/results.parquet: {len(df)} of {sweep.total} runs {counts}; "
          f"report: {a.out}/report.md", file=sys.stderr)
    if code:
        print(f"interrupted: rerun the same command to run the {sweep.total - len(df)} "
              "missing runs", file=sys.stderr)
    return code


def recorded(out):
    """The sweep of OUT (from sweep.json: its text and FMUs, checked unchanged)."""
    path = pathlib.Path(out) / "sweep.json"
    if not path.is_file():
        raise SweepError(f"{out}: no sweep has run there (no sweep.json)")
    meta = json.loads(path.read_text())
    fmus = {k: pathlib.Path(v["path"]) for k, v in meta["fmus"].items()}
    for k, v in meta["fmus"].items():
        if not fmus[k].is_file() or store.sha256(fmus[k]) != v["sha256"]:
            raise SweepError(f"{fmus[k]}: not the FMU the sweep in {out} ran (changed or "
                             "missing); rebuild it from the same sources")
    return prepare(meta["sweep_file"], fmus["controller"].parent, text=meta["sweep_text"])


def cmd_replay(a):
    sweep, fmus, duration, step = recorded(a.out)
    run = sweep.sample(a.run_id)
    ws = Workspace(fmus["controller"], fmus["plant"])
    try:
        r, cols = cluster.attempt(sweep, ws.pair(), run, duration, step, "replay",
                                  record_all=bool(a.csv))
    finally:
        ws.close()
    print(f"run {a.run_id}: {r['status']} {r['error']}")
    for k, v in {**run.controller, **run.plant, **run.master}.items():
        print(f"  {k} = {v!r}")
    old = store.read_run(a.out, a.run_id)
    same = old is None or old["status"] == r["status"]
    for m in sweep.metrics["names"] if old else []:
        eq = old[m] == r[m] or (math.isnan(old[m]) and math.isnan(r[m]))
        same &= eq
        print(f"  {m:20s} stored {old[m]!r:24} replayed {r[m]!r:24} "
              f"{'same' if eq else 'DIFFERENT'}")
    if cols is not None:
        write_csv(a.csv, list(cols), cols)
        print(f"wrote {a.csv}")
    return 0 if same else 1


def last_session(out):
    p = pathlib.Path(out) / "sessions.json"
    return json.loads(p.read_text())[-1] if p.is_file() else None


def cmd_report(a):
    sweep, _, _, _ = recorded(a.out)
    report.write(a.out, sweep, store.load_results(a.out), replay_command(a.out),
                 last_session(a.out))
    print(f"wrote {a.out}/report.md")
    return 0


def cmd_doc(a):
    """The report as a section of another document: figures copied to IMAGES as
    PREFIX-<name>.png, markdown (second-level title) on stdout."""
    sweep, _, _, _ = recorded(a.out)
    images = {k: f"{a.prefix}-{v}" for k, v in report.IMAGES.items()}
    for k, v in report.IMAGES.items():
        src = pathlib.Path(a.out) / v
        if src.is_file():
            shutil.copyfile(src, pathlib.Path(a.images) / images[k])
    print(report.markdown(sweep, store.load_results(a.out), a.replay, last_session(a.out),
                          images, level=2), end="")
    return 0


def cmd_fleet(a):
    d = tomllib.loads(pathlib.Path(a.sweep).read_text())
    if not isinstance(d.get("fleet"), str):
        raise SweepError(f"{a.sweep}: fleet: expected the path of a fleet file")
    print((pathlib.Path(a.sweep).parent / d["fleet"]).resolve())
    return 0


def parser():
    ap = argparse.ArgumentParser(prog="python -m comanip_sweep", description=__doc__,
                                 formatter_class=argparse.RawDescriptionHelpFormatter)
    sub = ap.add_subparsers(dest="cmd", required=True)
    p = sub.add_parser("fleet")
    p.add_argument("sweep")
    p = sub.add_parser("run")
    p.add_argument("sweep")
    p.add_argument("--fmus", required=True, help="directory with controller.fmu and plant.fmu")
    p.add_argument("--out", required=True)
    p.add_argument("--scheduler", help="address of a running Dask scheduler")
    p.add_argument("--workers", type=int, default=2, help="local cluster size (default 2)")
    p.add_argument("--limit", type=int, help="run at most N of the missing runs")
    p.add_argument("--retry-failed", action="store_true")
    p.add_argument("--dry-run", action="store_true", help="check and print the plan only")
    p.add_argument("--no-progress", action="store_true")
    p = sub.add_parser("replay")
    p.add_argument("out")
    p.add_argument("run_id", type=int)
    p.add_argument("--csv", help="write the run's trajectory (FMU variable names) here")
    p = sub.add_parser("report")
    p.add_argument("out")
    p = sub.add_parser("doc", help="the report as a section for another markdown file")
    p.add_argument("out")
    p.add_argument("--images", required=True, help="directory for the figures")
    p.add_argument("--prefix", required=True, help="file name prefix of the figures")
    p.add_argument("--replay", required=True, help="command prefix that replays a run id")
    return ap


def main(argv=None):
    a = parser().parse_args(argv)
    try:
        return {"fleet": cmd_fleet, "run": cmd_run, "replay": cmd_replay,
                "report": cmd_report, "doc": cmd_doc}[a.cmd](a)
    except SweepError as e:
        print(f"comanip_sweep: error: {e}", file=sys.stderr)
        return 2
