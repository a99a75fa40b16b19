"""Figures and a summary of a sweep's results (OUT/results.parquet).

- `percentiles.png`: for each varied entry of the sweep file, the 50th, 95th and 99th
  percentiles and the maximum of the plotted metric (`[metrics] plot`) against the
  entry's draw — each value when it takes at most 8 (a grid, a choice), else 8 bins of
  equal counts; an entry that draws several parameters is shown against the RMS of its
  draws.
- `convergence.png`: histograms of `t_converge` and `t_settle` over the runs that got
  there (the number that never did is in each title).
- `report.md`: runs by status, percentiles 50/95/99/max of every metric, the worst runs
  with their parameters and the command that replays each, the failed runs with their
  errors, and the throughput of the last session.
"""
import math
import pathlib
import textwrap

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402

from .loop import CONVERGENCE, Options, describe  # noqa: E402

PCTS = (50, 95, 99)
WORST = 10
BINS = 8


def percentiles(x):
    """{p50, p95, p99, max} of the finite values of x (NaN when there are none)."""
    x = np.asarray(x, float)
    x = x[np.isfinite(x)]
    if len(x) == 0:
        return {**{f"p{p}": math.nan for p in PCTS}, "max": math.nan}
    return {**{f"p{p}": float(np.percentile(x, p)) for p in PCTS}, "max": float(x.max())}


def varied(sweep):
    return [e for e in sweep.entries if e.varied]


def _bins(x):
    """(bin centre, index array) pairs over the values x: each value when there are at
    most BINS distinct ones (a grid, a choice), else BINS bins of equal counts."""
    if len(np.unique(x)) <= BINS:
        return [(v, np.nonzero(x == v)[0]) for v in np.unique(x)]
    edges = np.unique(np.quantile(x, np.linspace(0, 1, BINS + 1)))
    if len(edges) < 2:
        return [(float(x[0]), np.arange(len(x)))]
    idx = np.clip(np.searchsorted(edges, x, side="right") - 1, 0, len(edges) - 2)
    return [(0.5 * (edges[b] + edges[b + 1]), np.nonzero(idx == b)[0])
            for b in range(len(edges) - 1) if np.any(idx == b)]


def plot_percentiles(path, sweep, df, metric):
    entries = varied(sweep)
    ok = df[df.status == "ok"]
    n = max(1, len(entries))
    cols = min(3, n)
    rows = math.ceil(n / cols)
    fig, axes = plt.subplots(rows, cols, figsize=(4.2 * cols, 3.2 * rows), squeeze=False)
    for ax in axes.flat[n:]:
        ax.axis("off")
    for ax, e in zip(axes.flat, entries):
        x = ok[f"vary:{e.label}"].to_numpy()
        y = ok[metric].to_numpy()
        if len(x):
            pts = [(c, percentiles(y[i])) for c, i in _bins(x)]
            xs = [c for c, _ in pts]
            for p, style in zip(PCTS, ("-o", "--o", ":o")):
                ax.plot(xs, [q[f"p{p}"] for _, q in pts], style, ms=3, label=f"p{p}")
            ax.plot(xs, [q["max"] for _, q in pts], "k^", ms=4, label="max")
        ax.set_yscale("log")
        what = e.key + ("" if len(e.targets) == 1 or e.shared else " (RMS of draws)")
        ax.set_xlabel(f"{e.section}: {what}", fontsize=8)
        ax.set_ylabel(f"{metric} ({describe(metric, options(sweep))[0]})", fontsize=8)
        ax.grid(True, which="both", alpha=0.3)
        ax.tick_params(labelsize=7)
    axes.flat[0].legend(fontsize=7)
    fig.suptitle(f"{sweep.name}: {metric} percentiles over {len(ok)} runs", fontsize=10)
    fig.tight_layout()
    fig.savefig(path, dpi=100)
    plt.close(fig)


def plot_convergence(path, sweep, df):
    ok = df[df.status == "ok"]
    shown = [m for m in CONVERGENCE if m in sweep.metrics["names"]]
    opts = options(sweep)
    fig, axes = plt.subplots(1, len(shown), figsize=(5.5 * len(shown), 3.5), squeeze=False)
    for ax, m in zip(axes.flat, shown):
        t = ok[m].to_numpy()
        done = t[np.isfinite(t)]
        if len(done):
            ax.hist(done, bins=min(40, max(5, len(done) // 10)), color="tab:blue")
        ax.set_xlabel(textwrap.fill(f"{m} (s): {describe(m, opts)[1]}", 80), fontsize=7)
        ax.set_ylabel("runs")
        ax.set_title(f"{len(done)} of {len(ok)} runs ({len(ok) - len(done)} never)",
                     fontsize=9)
        ax.grid(True, alpha=0.3)
    fig.suptitle(sweep.name, fontsize=10)
    fig.tight_layout()
    fig.savefig(path, dpi=100)
    plt.close(fig)


def options(sweep):
    return Options(**sweep.metrics["options"])


def _fmt(v):
    if isinstance(v, float) and not math.isfinite(v):
        return "—"
    return f"{v:.3g}" if isinstance(v, float) else str(v)


IMAGES = {"percentiles": "percentiles.png", "convergence": "convergence.png"}


def markdown(sweep, df, replay, session=None, images=None, level=1):
    """report.md text. `replay`: the command prefix that replays a run by id; `images`:
    where the figures are, relative to the text (default IMAGES); `level`: of the title."""
    images = images or IMAGES
    h = "#" * level
    names = sweep.metrics["names"]
    metric = sweep.metrics["plot"]
    ok = df[df.status == "ok"]
    counts = {s: int((df.status == s).sum()) for s in ("ok", "failed", "diverged")}
    lines = [f"{h} Sweep {sweep.name}", "",
             f"{len(df)} of {sweep.total} runs ({sweep.grid_size} grid point(s) × "
             f"{sweep.runs}), seed {sweep.seed}: "
             + ", ".join(f"{v} {k}" for k, v in counts.items()) + ".", ""]
    if session:
        lines += [f"Last session: {session['runs']} runs in {session['wall_s']:.1f} s on "
                  f"{session['workers']} worker(s): **{session['runs_per_s_per_worker']:.3g} "
                  f"runs/s/worker** ({session['runs_per_busy_s']:.3g} runs per busy "
                  "worker-second).", ""]
    lines += ["Varied: " + (", ".join(f"`{e.label}` ({e.dist} {list(e.args)}"
                                      f"{'' if e.apply == 'value' else ', ' + e.apply})"
                                      for e in varied(sweep)) or "nothing") + ".", "",
              f"Percentiles over the {len(ok)} runs that finished:", "",
              "| metric | what | p50 | p95 | p99 | max |", "|---|---|---:|---:|---:|---:|"]
    for m in names:
        q = percentiles(ok[m])
        unit, what = describe(m, options(sweep))
        # A convergence time is NaN for a run that never got there: say how many, the
        # percentiles being over the others.
        never = int((~np.isfinite(ok[m].to_numpy(float))).sum())
        if never:
            what += (f" (percentiles over the {len(ok) - never} runs that got there; "
                     f"{never} never did)")
        what = what.replace("|", r"\|")
        lines.append(f"| {m} ({unit}) | {what} | "
                     + " | ".join(_fmt(q[k]) for k in ("p50", "p95", "p99", "max")) + " |")
    lines += ["", f"![{metric} percentiles against each varied entry]({images['percentiles']})",
              ""]
    if any(m in names for m in CONVERGENCE):
        lines += [f"![histograms of the convergence times]({images['convergence']})", ""]
    shown = [f"vary:{e.label}" for e in varied(sweep)]
    worst = ok.sort_values(metric, ascending=False).head(WORST)
    lines += [f"{h}# The {len(worst)} worst runs by {metric}", "",
              "Parameters: each varied entry's draw (the RMS of its draws when it sets "
              "several parameters).", "",
              "| run | " + metric + " | " + " | ".join(c[5:] for c in shown) + " | replay |",
              "|---:|---:|" + "---:|" * len(shown) + "---|"]
    for _, r in worst.iterrows():
        lines.append(f"| {r.run_id} | {_fmt(r[metric])} | "
                     + " | ".join(_fmt(r[c]) for c in shown) + f" | `{replay} {r.run_id}` |")
    bad = df[df.status != "ok"].head(20)
    if len(bad):
        lines += ["", f"{h}# Runs that failed or diverged (first {len(bad)})", "",
                  "| run | status | error | " + " | ".join(c[5:] for c in shown) + " |",
                  "|---:|---|---|" + "---:|" * len(shown)]
        for _, r in bad.iterrows():
            err = str(r.error).replace("|", "\\|")[:200]
            lines.append(f"| {r.run_id} | {r.status} | {err} | "
                         + " | ".join(_fmt(r[c]) for c in shown) + " |")
    return "\n".join(lines) + "\n"


def write(out, sweep, df, replay, session=None):
    """Writes OUT/report.md, OUT/percentiles.png and OUT/convergence.png."""
    out = pathlib.Path(out)
    plot_percentiles(out / "percentiles.png", sweep, df, sweep.metrics["plot"])
    if any(m in sweep.metrics["names"] for m in CONVERGENCE):
        plot_convergence(out / "convergence.png", sweep, df)
    (out / "report.md").write_text(markdown(sweep, df, replay, session))
