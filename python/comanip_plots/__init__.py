"""comanip_plots: figures and a summary of a comanip closed-loop run.

Reads only a trajectory CSV (columns named as the FMU variables, DESIGN §7) and,
for the geometry of the stroboscopic view, the fleet TOML file.

    python -m comanip_plots out/paper-3/trajectory.csv --fleet examples/fleets/paper-3.toml
    python -m comanip_plots.demo --fleet examples/fleets/paper-3.toml --fmus DIR --out DIR

Modules: `fleet` (geometry, forward kinematics), `data` (CSV), `loop` (fmpy closed
loop of the two FMUs), `figures` (PNG and GIF), `summary` (summary.md).
"""
