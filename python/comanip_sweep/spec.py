"""The sweep file (TOML): what to vary, how to draw it, and per-run sampling.

    fleet = "../fleets/paper-4.toml"   # relative to the sweep file (the FMUs are built from it)
    seed = 1                           # with the run id, the only source of randomness
    runs = 100                         # Monte-Carlo runs per grid point (default 1)
    duration = 60.0                    # s (default: the fleet's [simulation] duration)
    [metrics]                          # optional; see loop.METRICS and loop.Options
    names = ["steady_len", "t_converge"]
    [master]                           # applied by the master between plant and controller
    "noise.position" = 0.002           # σ (m) on every controller input in metres
    "noise.angle" = { uniform = [0.0, 0.005] }
    delay = 1                          # communication steps of measurement delay
    [controller]                       # parameters of controller.fmu (by their FMI names)
    "gains.k1" = { grid = [0.3, 0.5, 0.8] }
    [plant]                            # parameters of plant.fmu
    "robot[*].x0" = { normal = [0.0, 0.05], apply = "offset" }

A value is a number (the same for every run) or a table with exactly one distribution —
`grid = [v, …]`, `linspace = [lo, hi, n]`, `uniform = [lo, hi]`, `normal = [mean, σ]`,
`loguniform = [lo, hi]`, `choice = [v, …]` — and optionally `apply` ("value", the
default: the draw is the value; "offset": nominal + draw; "scale": nominal × (1 + draw),
the nominal being the FMU's start value) and `shared` (one draw for every parameter the
key matches; default false: one independent draw each). `*` in a key stands for one
index, so a key can name many parameters; every key must name at least one parameter of
its FMU's modelDescription, or the sweep stops before any run with an error naming it.

Grid entries (always shared) span a full factorial of G points; run id r uses grid point
r mod G, so the sweep has `runs` × G runs. Every other draw of run r comes from
`numpy.random.SeedSequence(seed, spawn_key=(r,))`: a run's parameters do not depend on
which worker runs it or on how many runs there are.
"""
import dataclasses
import hashlib
import itertools
import json
import math
import pathlib
import re
import tomllib

import numpy as np
from fmpy import read_model_description

from .loop import METRICS, Options

DISTRIBUTIONS = ("grid", "linspace", "uniform", "normal", "loguniform", "choice")
APPLY = ("value", "offset", "scale")
# The master's own parameters: name → (kind, check); the unit of each σ picks the inputs.
MASTER = {
    "noise.position": "σ (m) of Gaussian noise on every controller input in metres",
    "noise.angle": "σ (rad) of Gaussian noise on every controller input in radians",
    "delay": "measurement delay in communication steps (integer ≥ 0)",
}
TOP_KEYS = {"fleet", "seed", "runs", "duration", "step", "name", "metrics", "master",
            "controller", "plant"}


class SweepError(ValueError):
    """A sweep file that cannot be run; the message names the offending key."""


@dataclasses.dataclass(frozen=True)
class Target:
    """One parameter an entry sets: `section` is controller, plant or master."""
    section: str
    name: str
    nominal: float
    integer: bool

    @property
    def column(self):
        return f"{self.section}:{self.name}"


@dataclasses.dataclass
class Entry:
    """One key of a [controller], [plant] or [master] table and the parameters it sets."""
    section: str
    key: str
    dist: str            # "const" or one of DISTRIBUTIONS
    args: tuple
    apply: str
    shared: bool
    targets: list

    @property
    def label(self):
        return f"{self.section}:{self.key}"

    @property
    def is_grid(self):
        return self.dist in ("grid", "linspace")

    @property
    def varied(self):
        return self.dist != "const"

    def grid_values(self):
        if self.dist == "linspace":
            lo, hi, n = self.args
            return list(np.linspace(lo, hi, int(n)))
        return list(self.args)

    def draw(self, rng, n):
        """n draws (numpy Generator `rng`), before `apply`."""
        a = self.args
        if self.dist == "uniform":
            return rng.uniform(a[0], a[1], n)
        if self.dist == "normal":
            return rng.normal(a[0], a[1], n)
        if self.dist == "loguniform":
            return np.exp(rng.uniform(math.log(a[0]), math.log(a[1]), n))
        if self.dist == "choice":
            return np.asarray(a, float)[rng.integers(0, len(a), n)]
        return np.full(n, float(a[0]))

    def value(self, target, d):
        if self.apply == "offset":
            return target.nominal + d
        if self.apply == "scale":
            return target.nominal * (1.0 + d)
        return d


@dataclasses.dataclass
class Run:
    """Everything a worker needs for one run (small, pickled to the worker)."""
    run_id: int
    grid: int
    seed: int
    controller: dict     # FMI name → value
    plant: dict
    master: dict
    draws: dict          # entry label → summary of its draw (the value, or the RMS of many)


def _number(x, where):
    if isinstance(x, bool) or not isinstance(x, (int, float)) or not math.isfinite(x):
        raise SweepError(f"{where}: expected a finite number, got {x!r}")
    return float(x)


def _numbers(x, where, n=None):
    if not isinstance(x, list) or not x:
        raise SweepError(f"{where}: expected a non-empty list of numbers, got {x!r}")
    if n is not None and len(x) != n:
        raise SweepError(f"{where}: expected {n} numbers, got {len(x)}")
    return tuple(_number(v, f"{where}[{i}]") for i, v in enumerate(x))


def _distribution(d, where):
    """(dist, args) of an inline table, checked so that it can be sampled."""
    given = [k for k in d if k in DISTRIBUTIONS]
    if len(given) != 1:
        raise SweepError(f"{where}: expected exactly one of {', '.join(DISTRIBUTIONS)}, "
                         f"got {sorted(d) or 'none'}")
    dist = given[0]
    w = f"{where}.{dist}"
    arity = {"linspace": 3, "uniform": 2, "normal": 2, "loguniform": 2}.get(dist)
    args = _numbers(d[dist], w, arity)
    if dist == "linspace" and (args[2] < 1 or args[2] != int(args[2])):
        raise SweepError(f"{w}: the count must be an integer ≥ 1, got {args[2]:g}")
    if dist in ("uniform", "loguniform") and not args[0] <= args[1]:
        raise SweepError(f"{w}: cannot sample: low {args[0]:g} > high {args[1]:g}")
    if dist == "loguniform" and args[0] <= 0:
        raise SweepError(f"{w}: cannot sample: the bounds must be > 0, got {args[0]:g}")
    if dist == "normal" and args[1] < 0:
        raise SweepError(f"{w}: cannot sample: σ must be ≥ 0, got {args[1]:g}")
    return dist, args


def _pattern(key):
    """A key with `*` (one index) as a regular expression over FMI names."""
    return re.compile("".join(r"[0-9]+" if p == "*" else re.escape(p)
                              for p in re.split(r"(\*)", key)) + r"\Z")


class Parameters:
    """The parameters of one FMU, from its modelDescription."""

    def __init__(self, fmu_path, section):
        md = read_model_description(str(fmu_path))
        self.section = section
        self.guid = md.guid
        self.params = {}
        self.others = set()
        for v in md.modelVariables:
            if v.causality == "parameter":
                self.params[v.name] = v
            else:
                self.others.add(v.name)

    def match(self, key, where):
        pat = _pattern(key)
        names = [n for n in self.params if pat.match(n)]
        if names:
            return names
        hint = ""
        if any(pat.match(n) for n in self.others):
            hint = " (it is a variable of the FMU but not a parameter)"
        close = sorted(self.params, key=lambda n: _distance(n, key))[:4]
        raise SweepError(f"{where}: unknown parameter {key!r} of {self.section}.fmu{hint}; "
                         f"closest: {', '.join(close)}")

    def target(self, name, where):
        v = self.params[name]
        if v.type not in ("Real", "Integer"):
            raise SweepError(f"{where}: {name} is a {v.type} parameter; only Real and "
                             "Integer parameters can be swept")
        nominal = float(v.start) if v.start is not None else math.nan
        return Target(self.section, name, nominal, v.type == "Integer")


def _distance(a, b):
    """A cheap dissimilarity for the «closest» hint (common prefix, then length)."""
    n = len(list(itertools.takewhile(lambda p: p[0] == p[1], zip(a, b))))
    return (-n, abs(len(a) - len(b)))


def _entry(section, key, spec, targets, where):
    if isinstance(spec, dict):
        unknown = set(spec) - set(DISTRIBUTIONS) - {"apply", "shared"}
        if unknown:
            raise SweepError(f"{where}: unknown key(s) {', '.join(sorted(unknown))}")
        dist, args = _distribution(spec, where)
        apply = spec.get("apply", "value")
        if apply not in APPLY:
            raise SweepError(f"{where}.apply: expected one of {', '.join(APPLY)}, got {apply!r}")
        shared = spec.get("shared", False)
        if not isinstance(shared, bool):
            raise SweepError(f"{where}.shared: expected true or false, got {shared!r}")
    else:
        dist, args, apply, shared = "const", (_number(spec, where),), "value", True
    e = Entry(section, key, dist, args, apply, shared or dist in ("grid", "linspace"), targets)
    _check_values(e, where)
    return e


def _check_values(e, where):
    """Values every draw can take must suit the targets (known before any run)."""
    if e.apply != "value":
        missing = [t.name for t in e.targets if not math.isfinite(t.nominal)]
        if missing:
            raise SweepError(f"{where}: apply = {e.apply!r} needs a start value, "
                             f"which {missing[0]} has not")
    for t in e.targets:
        if not t.integer:
            continue
        if e.dist not in ("const", "grid", "choice") or e.apply != "value":
            raise SweepError(f"{where}: {t.name} is an integer parameter: give a number, "
                             "a grid or a choice of integers (apply = \"value\")")
        bad = [v for v in e.args if v != int(v)]
        if bad:
            raise SweepError(f"{where}: {t.name} is an integer parameter, got {bad[0]:g}")


def _master_entry(key, spec, where):
    if key not in MASTER:
        raise SweepError(f"{where}: unknown master parameter {key!r} "
                         f"(known: {', '.join(MASTER)})")
    t = Target("master", key, 0.0, key == "delay")
    e = _entry("master", key, spec, [t], where)
    if e.apply != "value":
        raise SweepError(f"{where}.apply: the master's parameters take values only")
    return e


@dataclasses.dataclass
class Sweep:
    """A parsed and checked sweep file."""
    path: pathlib.Path
    text: str
    fleet: pathlib.Path
    name: str
    seed: int
    runs: int
    duration: float | None
    step: float | None
    metrics: dict
    entries: list

    # ---- the run plan ----

    @property
    def grid_entries(self):
        return [e for e in self.entries if e.is_grid]

    @property
    def grid_size(self):
        return math.prod(len(e.grid_values()) for e in self.grid_entries)

    @property
    def total(self):
        return self.runs * self.grid_size

    @property
    def targets(self):
        return [t for e in self.entries for t in e.targets]

    def sample(self, run_id):
        """The parameters of run `run_id` (deterministic in (seed, run_id))."""
        if not 0 <= run_id < self.total:
            raise SweepError(f"run id {run_id} out of range 0..{self.total - 1}")
        g = run_id % self.grid_size
        digits, rest = {}, g
        for e in reversed(self.grid_entries):
            rest, digits[e.label] = divmod(rest, len(e.grid_values()))
        rng = np.random.default_rng(np.random.SeedSequence(self.seed, spawn_key=(run_id, 0)))
        values = {"controller": {}, "plant": {}, "master": {}}
        draws = {}
        for e in self.entries:
            n = 1 if e.shared else len(e.targets)
            d = (np.full(n, e.grid_values()[digits[e.label]]) if e.is_grid
                 else e.draw(rng, n))
            for i, t in enumerate(e.targets):
                v = e.value(t, float(d[0] if e.shared else d[i]))
                values[t.section][t.name] = int(v) if t.integer else v
            draws[e.label] = float(d[0]) if n == 1 else float(np.sqrt(np.mean(d * d)))
        _check_master(values["master"], run_id)
        return Run(run_id, g, self.seed, values["controller"], values["plant"],
                   values["master"], draws)

    def check_all(self):
        """Samples every run once, so a value that cannot be used (a negative σ drawn
        from a normal) stops the sweep before any run."""
        for r in range(self.total):
            self.sample(r)

    def fingerprint(self, fmu_hashes):
        """What identifies the results of this sweep: everything but `runs` (more runs
        extend a sweep; the first ones keep their ids and values) plus the FMUs."""
        d = {"seed": self.seed, "duration": self.duration, "step": self.step,
             "metrics": self.metrics, "fmus": fmu_hashes,
             "entries": [(e.label, e.dist, e.args, e.apply, e.shared,
                          [t.column for t in e.targets]) for e in self.entries]}
        return hashlib.sha256(json.dumps(d, sort_keys=True).encode()).hexdigest()[:16]


def _check_master(m, run_id):
    for k in ("noise.position", "noise.angle"):
        if m.get(k, 0.0) < 0:
            raise SweepError(f"master:{k}: run {run_id} drew σ = {m[k]:g} < 0")
    if m.get("delay", 0) < 0:
        raise SweepError(f"master:delay: run {run_id} has a negative delay {m['delay']}")


def _int(d, key, default, low):
    v = d.get(key, default)
    if isinstance(v, bool) or not isinstance(v, int) or v < low:
        raise SweepError(f"{key}: expected an integer ≥ {low}, got {v!r}")
    return v


def load(path, controller_fmu, plant_fmu, text=None):
    """Parses and checks the sweep file at `path` (or its `text`, as recorded with the
    results) against the two FMUs' parameters."""
    path = pathlib.Path(path)
    text = path.read_text() if text is None else text
    try:
        d = tomllib.loads(text)
    except tomllib.TOMLDecodeError as e:
        raise SweepError(f"{path}: {e}") from None
    unknown = set(d) - TOP_KEYS
    if unknown:
        raise SweepError(f"{path}: unknown key(s) {', '.join(sorted(unknown))}")
    if not isinstance(d.get("fleet"), str):
        raise SweepError(f"{path}: fleet: expected the path of a fleet file")
    if "seed" not in d:
        raise SweepError(f"{path}: seed: missing (an integer ≥ 0)")
    opt = {k: _number(d[k], k) for k in ("duration", "step") if k in d}
    if any(v <= 0 for v in opt.values()):
        raise SweepError(f"{path}: duration and step must be > 0")
    fmus = {"controller": Parameters(controller_fmu, "controller"),
            "plant": Parameters(plant_fmu, "plant")}
    entries = []
    for section in ("master", "controller", "plant"):
        table = d.get(section, {})
        if not isinstance(table, dict):
            raise SweepError(f"{section}: expected a table")
        for key, spec in table.items():
            where = f"{section}:{key}"
            if section == "master":
                entries.append(_master_entry(key, spec, where))
                continue
            names = fmus[section].match(key, where)
            targets = [fmus[section].target(n, where) for n in names]
            entries.append(_entry(section, key, spec, targets, where))
    taken = {}
    for e in entries:
        for t in e.targets:
            if t.column in taken:
                raise SweepError(f"{e.label}: {t.name} is also set by {taken[t.column]}")
            taken[t.column] = e.label
    sweep = Sweep(path=path, text=text, fleet=(path.parent / d["fleet"]).resolve(),
                  name=str(d.get("name", path.stem)), seed=_int(d, "seed", None, 0),
                  runs=_int(d, "runs", 1, 1), duration=opt.get("duration"),
                  step=opt.get("step"), metrics=_metrics(d.get("metrics", {})),
                  entries=entries)
    sweep.check_all()
    return sweep


def _metrics(m):
    """[metrics]: names (default: all of loop.METRICS) and the options of loop.Options."""
    known = list(METRICS)
    if not isinstance(m, dict):
        raise SweepError("metrics: expected a table")
    fields = {f.name for f in dataclasses.fields(Options)}
    unknown = set(m) - fields - {"names", "plot"}
    if unknown:
        raise SweepError(f"metrics: unknown key(s) {', '.join(sorted(unknown))} "
                         f"(known: names, plot, {', '.join(sorted(fields))})")
    names = m.get("names", list(known))
    if not isinstance(names, list) or not names:
        raise SweepError("metrics.names: expected a non-empty list of metric names")
    for n in names:
        if n not in known:
            raise SweepError(f"metrics.names: unknown metric {n!r} (known: {', '.join(known)})")
    plot = m.get("plot", names[0])
    if plot not in names:
        raise SweepError(f"metrics.plot: {plot!r} is not among metrics.names")
    opts = {k: _number(v, f"metrics.{k}") for k, v in m.items() if k in fields}
    return {"names": names, "plot": plot, "options": opts}
