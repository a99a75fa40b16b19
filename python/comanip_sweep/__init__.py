"""comanip_sweep: Monte-Carlo and gain sweeps of the comanip FMU closed loop on Dask.

    python -m comanip_sweep run SWEEP.toml --fmus DIR --out DIR [--scheduler ADDR] [--workers N]
    python -m comanip_sweep replay OUT RUN_ID [--csv FILE]
    python -m comanip_sweep report OUT
    python -m comanip_sweep doc OUT --images DIR --prefix P --replay CMD   (a markdown section)

Modules: `spec` (the sweep file, per-run sampling), `loop` (one run of the fmpy closed loop
with noise and delay, metrics), `store` (per-run Parquet files, restart), `cluster` (the
Dask side: worker plugin holding the FMU instances, scheduling, retries), `report`
(results table, figures, worst runs), `cli`.
"""
