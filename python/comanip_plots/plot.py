"""Everything one run produces from its CSV: four PNGs, summary.md, optionally a GIF."""
import pathlib
import sys
import time

from . import data as D
from . import figures as F
from . import summary as S
from .fleet import load

PNGS = ["stroboscopic.png", "position_errors.png", "shape_errors.png", "commands.png"]


def find_fleet(csv, name=None):
    """The fleet TOML next to the CSV (fleet.toml or <dir name>.toml), else examples/fleets/."""
    csv = pathlib.Path(csv).resolve()
    name = name or csv.parent.name
    root = pathlib.Path(__file__).resolve().parents[2]
    for cand in (csv.parent / "fleet.toml", csv.parent / f"{name}.toml",
                 root / "examples" / "fleets" / f"{name}.toml"):
        if cand.is_file():
            return cand
    raise FileNotFoundError(f"no fleet TOML found for {csv}: pass --fleet FILE")


def plot_all(csv, fleet_path=None, out=None, gif=False, frames=F.GIF_FRAMES, dpi=F.DPI,
             log=sys.stderr):
    csv = pathlib.Path(csv)
    out = pathlib.Path(out) if out else csv.parent
    out.mkdir(parents=True, exist_ok=True)
    fleet = load(fleet_path or find_fleet(csv))
    cols = D.read_csv(csv)
    t0 = time.monotonic()
    F.stroboscopic(fleet, cols, out / "stroboscopic.png", dpi=dpi)
    F.position_errors(cols, out / "position_errors.png", fleet.name, dpi=dpi)
    F.shape_errors(cols, out / "shape_errors.png", fleet.name, dpi=dpi)
    F.commands(fleet, cols, out / "commands.png", dpi=dpi)
    s = S.compute(cols, fleet)
    (out / "summary.md").write_text(S.markdown(fleet.name, s, fleet.step))
    written = [out / p for p in PNGS] + [out / "summary.md"]
    if F.has_limits(fleet):
        F.limits(fleet, cols, out / "limits.png", dpi=dpi)
        written.append(out / "limits.png")
    if gif:
        F.animation(fleet, cols, out / "animation.gif", frames=frames)
        written.append(out / "animation.gif")
    print(f"  {fleet.name}: wrote {', '.join(p.name for p in written)} in {out} "
          f"({time.monotonic() - t0:.1f} s)", file=log)
    return s
