"""python -m comanip_plots TRAJECTORY.csv [--fleet FLEET.toml] [--out DIR] [--gif] [--frames N] [--dpi D]

Plots a closed-loop CSV (columns named as the FMU variables, DESIGN §7; a native
`comanip_fleet::write_csv` file works too): stroboscopic.png, position_errors.png,
shape_errors.png, commands.png, summary.md (and animation.gif with --gif) in DIR
(default: the CSV's directory). The fleet TOML gives the geometry; without --fleet it
is looked for next to the CSV (fleet.toml, <dir>.toml) and in examples/fleets/<dir>.toml.
"""
import argparse

from .figures import DPI, GIF_FRAMES
from .plot import plot_all


def main(argv=None):
    ap = argparse.ArgumentParser(prog="python -m comanip_plots", description=__doc__,
                                 formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("csv")
    ap.add_argument("--fleet", help="fleet TOML (geometry)")
    ap.add_argument("--out", help="output directory (default: the CSV's directory)")
    ap.add_argument("--gif", action="store_true", help="also write animation.gif")
    ap.add_argument("--frames", type=int, default=GIF_FRAMES, help="GIF frames (default %(default)s)")
    ap.add_argument("--dpi", type=int, default=DPI,
                    help="PNG resolution (default %(default)s; pixels = figure inches × dpi)")
    a = ap.parse_args(argv)
    plot_all(a.csv, a.fleet, a.out, a.gif, a.frames, dpi=a.dpi)


if __name__ == "__main__":
    main()
