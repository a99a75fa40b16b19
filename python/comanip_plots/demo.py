"""python -m comanip_plots.demo --fleet FLEET.toml --fmus DIR --out DIR [--duration S] [--gif]

One fleet of `cargo xtask demo`: runs DIR/controller.fmu ↔ DIR/plant.fmu in the fmpy
closed loop for the fleet's [simulation] duration (or --duration), writes
OUT/trajectory.csv, then the figures and summary.md (comanip_plots.plot).

python -m comanip_plots.demo --overview OUT_ROOT FLEET…  writes OUT_ROOT/summary.md,
the headline table of the fleets' runs (recomputed from their CSVs).
"""
import argparse
import pathlib
import sys

from . import data as D
from . import loop
from . import summary as S
from .fleet import csv_header, load
from .plot import plot_all


def run_fleet(fleet_path, fmus, out, duration=None, gif=False, frames=None):
    fleet = load(fleet_path)
    fmus, out = pathlib.Path(fmus), pathlib.Path(out)
    out.mkdir(parents=True, exist_ok=True)
    duration = fleet.duration if duration is None else duration
    header = csv_header(fleet)
    cols = loop.run(fmus / "controller.fmu", fmus / "plant.fmu", header, duration, fleet.step,
                    label=fleet.name)
    D.write_csv(out / "trajectory.csv", header, cols)
    kw = {"frames": frames} if frames else {}
    return plot_all(out / "trajectory.csv", fleet_path, out, gif=gif, **kw)


def write_overview(root, names):
    root = pathlib.Path(root)
    rows = []
    for n in names:
        csv = root / n / "trajectory.csv"
        fleet_path = None
        for cand in (root / n / "fleet.toml",):
            if cand.is_file():
                fleet_path = cand
        from .plot import find_fleet
        fleet = load(fleet_path or find_fleet(csv, n))
        rows.append((n, S.compute(D.read_csv(csv), fleet)))
    text = "# comanip demo: the reference fleets (FMU closed loop)\n\n" + S.overview(rows)
    (root / "summary.md").write_text(text)
    print(text)


def main(argv=None):
    ap = argparse.ArgumentParser(prog="python -m comanip_plots.demo", description=__doc__,
                                 formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--fleet")
    ap.add_argument("--fmus", help="directory with controller.fmu and plant.fmu")
    ap.add_argument("--out")
    ap.add_argument("--duration", type=float)
    ap.add_argument("--gif", action="store_true")
    ap.add_argument("--frames", type=int)
    ap.add_argument("--overview", nargs="+", metavar=("OUT_ROOT", "FLEET"))
    a = ap.parse_args(argv)
    if a.overview:
        write_overview(a.overview[0], a.overview[1:])
        return
    if not (a.fleet and a.fmus and a.out):
        ap.error("--fleet, --fmus and --out are required")
    run_fleet(a.fleet, a.fmus, a.out, a.duration, a.gif, a.frames)


if __name__ == "__main__":
    sys.exit(main())
