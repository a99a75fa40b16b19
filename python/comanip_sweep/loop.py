"""One run: the controller ↔ plant closed loop of the two FMUs (fmpy), with the master's
measurement noise and delay, and its metrics.

The exchange is that of DESIGN §4 (and of tests/conftest.py `closed_loop`): at each
t_k the plant's outputs go to the controller's inputs, the controller's outputs to the
plant's inputs, then both step over [t_k, t_k + Δt]. Between plant and controller the
master may delay the measurement by `delay` steps (the controller sees y(t_{k−delay}),
y(t_0) before that) and add Gaussian noise (σ by the unit of each controller input).

The errors are those of the *true* formation: ζ̃ = ζ_d − f(h), with h the end-effector
positions the plant computes (`ee[e].x|y|z`, with the plant's own geometry) and f the
virtual-structure map of DESIGN §3 evaluated here. The controller's own `formation.error`
is what it believes from its (noisy, delayed) measurements and its own model.
"""
import dataclasses
import math
import pathlib
import shutil
import tempfile
import threading
import tomllib

import numpy as np
from ctypes import byref

from fmpy import calloc, extract, free, read_model_description
from fmpy.fmi2 import (FMU2Slave, fmi2CallbackAllocateMemoryTYPE, fmi2CallbackFreeMemoryTYPE,
                       fmi2CallbackFunctions, fmi2CallbackLoggerTYPE)

from fmpy.logging import addLoggerProxy

from comanip_plots.summary import convergence_time

# Metric name → (unit, what it is; {window}, {transient}, {tolerance}: the Options).
# Lengths: P and every d_k (m); angles: θ_k, φ_k (rad). NaN: the run never got there.
METRICS = {
    "steady_len": ("m", "max true length error over the last {window:g} s"),
    "steady_ang": ("rad", "max true angle error over the last {window:g} s"),
    "final_len": ("m", "true length error at the last sample"),
    "final_ang": ("rad", "true angle error at the last sample"),
    "max_len": ("m", "max true length error after {transient:g} s"),
    "t_converge": ("s", "time after which the true length error stays below {tolerance:g} m"),
    "t_settle": ("s", "time after which the true length error stays below steady_len + "
                      "{tolerance:g} m (within the tolerance of its steady level)"),
    "believed_steady_len": ("m", "steady_len of the controller's own error (from its "
                                 "measurements and its model)"),
    "peak_u": ("m/s", "max |u| and |u_lat| over robots and time"),
    "peak_omega": ("rad/s", "max |ω| over robots and time"),
    "peak_dq": ("rad/s", "max |q̇| over every joint and time"),
}
CONVERGENCE = ("t_converge", "t_settle")
CHECK_EVERY = 100  # steps between divergence checks


@dataclasses.dataclass(frozen=True)
class Options:
    """[metrics] options of the sweep file."""
    window: float = 60.0       # s: the steady window ends the run (at most half of it)
    transient: float = 10.0    # s: max_len starts here (at most half of the run)
    tolerance: float = 0.01    # m: t_converge's bound on the true length error, t_settle's
    #                            margin above its steady value
    diverged: float = 5.0      # m: a true length error above this stops the run (diverged)


def describe(name, opts):
    """(unit, description) of metric `name` with the values of Options `opts`."""
    unit, text = METRICS[name]
    return unit, text.format(**dataclasses.asdict(opts))


class RunFailed(Exception):
    """A run that could not finish: `status` is "failed" or "diverged"."""

    def __init__(self, status, message):
        super().__init__(message)
        self.status = status


class Unit:
    """One extracted FMU: its model description and name → variable maps."""

    def __init__(self, fmu_path, tmp):
        self.md = read_model_description(str(fmu_path))
        self.dir = extract(str(fmu_path), unzipdir=tempfile.mkdtemp(dir=tmp))
        self.var = {v.name: v for v in self.md.modelVariables}
        self.vr = {n: v.valueReference for n, v in self.var.items()}
        self.inputs = [v.name for v in self.md.modelVariables if v.causality == "input"]
        # Real outputs only: the controller's Integer `status` flags are not recorded
        self.outputs = [v.name for v in self.md.modelVariables
                        if v.causality == "output" and v.type == "Real"]

    def fleet(self):
        """The fleet file the FMU was built from (`resources/fleet.toml`)."""
        return tomllib.loads((pathlib.Path(self.dir) / "resources" / "fleet.toml").read_text())


# fmpy loads a library with a chdir: never two at once in one process.
_LOAD = threading.Lock()


class Slave:
    """One FMU instance whose log messages are kept (for a failed run's error)."""

    def __init__(self, unit, name):
        self.log = []
        self.callbacks = fmi2CallbackFunctions()
        self.callbacks.logger = fmi2CallbackLoggerTYPE(self._logger)
        self.callbacks.allocateMemory = fmi2CallbackAllocateMemoryTYPE(calloc)
        self.callbacks.freeMemory = fmi2CallbackFreeMemoryTYPE(free)
        addLoggerProxy(byref(self.callbacks))  # formats the FMU's printf-style messages
        with _LOAD:
            self.fmu = FMU2Slave(guid=unit.md.guid, unzipDirectory=unit.dir,
                                 modelIdentifier=unit.md.coSimulation.modelIdentifier,
                                 instanceName=name)
        self.fmu.instantiate(callbacks=self.callbacks)
        self.fresh = True

    def _logger(self, _component, _name, status, _category, message):
        if status >= 2:  # discard, error, fatal
            self.log.append(message.decode("utf-8", "replace"))

    def start(self, unit, params, t0):
        """Reset (after the first run), set the parameters, initialise at t0."""
        if not self.fresh:
            self.fmu.reset()
        self.fresh = False
        self.log.clear()
        self.fmu.setupExperiment(startTime=t0)
        self.fmu.enterInitializationMode()
        reals = {k: v for k, v in params.items() if unit.var[k].type == "Real"}
        ints = {k: v for k, v in params.items() if unit.var[k].type == "Integer"}
        if reals:
            self.fmu.setReal([unit.vr[k] for k in reals], list(reals.values()))
        if ints:
            self.fmu.setInteger([unit.vr[k] for k in ints], [int(v) for v in ints.values()])
        self.fmu.exitInitializationMode()

    def free(self):
        try:
            self.fmu.terminate()
        except Exception:  # an instance in the error state may refuse it; free it anyway
            pass
        self.fmu.freeInstance()


def weights(fleet, m):
    """α_k of the virtual structure (DESIGN §3) for k = 1..M−1, from the fleet file."""
    centroid = fleet.get("formation", {}).get("weighting", "midpoint") == "centroid"
    return [1.0 / (k + 1) if centroid else 0.5 for k in range(1, m)]


def formation(h, alpha):
    """ζ = f(h) of DESIGN §3 for every sample at once: h (T, M, 3) → ζ (T, 3M),
    [P_{M−1}; S_1 … S_{M−1}], S_k = (d_k, θ_k, φ_k) of Δ_k = h_{k+1} − C_k."""
    t, m, _ = h.shape
    zeta = np.empty((t, 3 * m))
    c = h[:, 0, :].copy()
    for k in range(1, m):
        delta = h[:, k, :] - c
        horiz = np.hypot(delta[:, 0], delta[:, 1])
        zeta[:, 3 * k] = np.hypot(horiz, delta[:, 2])
        zeta[:, 3 * k + 1] = np.arctan2(delta[:, 1], delta[:, 0])
        zeta[:, 3 * k + 2] = np.arctan2(delta[:, 2], horiz)
        c = (1.0 - alpha[k - 1]) * c + alpha[k - 1] * h[:, k, :]
    zeta[:, :3] = c
    return zeta


class Pair:
    """A controller and a plant instance, reused for many runs (reset in between) —
    fmpy's pattern for parameter sweeps — and freed at the end."""

    def __init__(self, ctrl, plant):
        self.ctrl, self.plant = ctrl, plant
        missing = [n for n in ctrl.inputs if n not in plant.outputs] + \
                  [n for n in plant.inputs if n not in ctrl.outputs]
        if missing:
            raise ValueError(f"unconnected inputs: {missing}")
        self.c_in, self.p_in = ctrl.inputs, plant.inputs
        self.ee = [n for n in plant.outputs if n.startswith("ee[")]
        self.zeta_d = [n for n in ctrl.outputs if n.startswith("formation.zeta_d[")]
        self.err = [n for n in ctrl.outputs if n.startswith("formation.error[")]
        self.is_len = np.array([ctrl.var[n].unit == "m" for n in self.err])
        self.alpha = weights(ctrl.fleet(), len(self.ee) // 3)
        self.unit_of_input = np.array([ctrl.var[n].unit for n in self.c_in])
        self.c, self.p = None, None

    def _slaves(self):
        if self.c is None:
            self.c, self.p = Slave(self.ctrl, "controller"), Slave(self.plant, "plant")
        return self.c, self.p

    def discard(self):
        """Frees the instances (after an error, or at the end); the next run makes new ones."""
        for s in (self.c, self.p):
            if s is not None:
                s.free()
        self.c = self.p = None

    def sigma(self, master):
        s = np.zeros(len(self.c_in))
        s[self.unit_of_input == "m"] = master.get("noise.position", 0.0)
        s[self.unit_of_input == "rad"] = master.get("noise.angle", 0.0)
        return s

    def simulate(self, run, duration, step, opts, record_all=False):
        """Runs `run` (spec.Run); returns (metrics dict, recorded columns or None).
        Raises RunFailed when an FMU call fails or the run diverges."""
        c, p = self._slaves()
        try:
            c.start(self.ctrl, run.controller, 0.0)
            p.start(self.plant, run.plant, 0.0)
            rec = self._loop(run, duration, step, opts, record_all)
        except RunFailed:
            self.discard()
            raise
        except Exception as e:
            log = "; ".join(c.log + p.log)
            self.discard()
            raise RunFailed("failed", f"{e}" + (f" — FMU: {log}" if log else "")) from None
        return self._metrics(rec, duration, opts), (rec if record_all else None)

    def _loop(self, run, duration, step, opts, record_all):
        c, p = self.c.fmu, self.p.fmu
        ctrl, plant = self.ctrl, self.plant
        y_names = self.c_in + self.ee
        u_names = self.p_in + self.zeta_d + self.err
        if record_all:
            y_names += [n for n in plant.outputs if n not in y_names]
            u_names += [n for n in ctrl.outputs if n not in u_names]
        y_vr = [plant.vr[n] for n in y_names]
        u_vr = [ctrl.vr[n] for n in u_names]
        cin_vr = [ctrl.vr[n] for n in self.c_in]
        pin_vr = [plant.vr[n] for n in self.p_in]
        nc, npi = len(self.c_in), len(self.p_in)
        n = int(round(duration / step))
        delay = int(run.master.get("delay", 0))
        sigma = self.sigma(run.master)
        rng = np.random.default_rng(np.random.SeedSequence(run.seed, spawn_key=(run.run_id, 1)))
        noise = rng.standard_normal((n + 1, nc)) * sigma if sigma.any() else None
        Y = np.full((n + 1, len(y_vr)), np.nan)
        U = np.full((n + 1, len(u_vr)), np.nan)
        ee = slice(nc, nc + len(self.ee))
        zd = slice(npi, npi + len(self.zeta_d))
        for k in range(n + 1):
            t = k * step
            Y[k] = p.getReal(y_vr)
            seen = Y[max(k - delay, 0), :nc]
            c.setReal(cin_vr, list(seen + noise[k]) if noise is not None else list(seen))
            U[k] = c.getReal(u_vr)
            p.setReal(pin_vr, list(U[k, :npi]))
            if k % CHECK_EVERY == 0 or k == n:
                e = self._true_error(Y[k:k + 1, ee], U[k:k + 1, zd])[0]
                worst = float(np.max(np.abs(e[self.is_len])))
                if not math.isfinite(worst) or worst > opts.diverged:
                    raise RunFailed("diverged", f"true length error {worst:.3g} m at "
                                    f"t = {t:g} s (> diverged = {opts.diverged:g} m)")
            if k == n:
                break
            c.doStep(t, step)
            p.doStep(t, step)
        return {"time": np.arange(n + 1) * step, "Y": Y, "U": U,
                "y_names": y_names, "u_names": u_names, "ee": ee, "zeta_d": zd}

    def _true_error(self, ee, zeta_d):
        h = ee.reshape(len(ee), -1, 3)
        e = zeta_d - formation(h, self.alpha)
        e[:, ~self.is_len] = (e[:, ~self.is_len] + np.pi) % (2 * np.pi) - np.pi
        return e

    def _metrics(self, rec, duration, opts):
        t, Y, U = rec["time"], rec["Y"], rec["U"]
        e = np.abs(self._true_error(Y[:, rec["ee"]], U[:, rec["zeta_d"]]))
        npi, nz = len(self.p_in), len(self.zeta_d)
        believed = np.abs(U[:, npi + nz:npi + 2 * nz])
        lens, angs = e[:, self.is_len], e[:, ~self.is_len]
        steady = t >= duration - min(opts.window, duration / 2) - 1e-9
        after = t >= min(opts.transient, duration / 2) - 1e-9
        tc = convergence_time(t, lens, opts.tolerance)
        steady_len = float(lens[steady].max())
        ts = convergence_time(t, lens, steady_len + opts.tolerance)

        def peak(suffixes):
            cols = [i for i, n in enumerate(self.p_in) if n.endswith(suffixes)]
            return float(np.max(np.abs(U[:, cols]))) if cols else math.nan
        return {
            "steady_len": steady_len, "steady_ang": float(angs[steady].max()),
            "final_len": float(lens[-1].max()), "final_ang": float(angs[-1].max()),
            "max_len": float(lens[after].max()),
            "t_converge": math.nan if tc is None else tc,
            "t_settle": math.nan if ts is None else ts,
            "believed_steady_len": float(believed[steady][:, self.is_len].max()),
            "peak_u": peak((".u", ".u_lat")), "peak_omega": peak((".omega",)),
            "peak_dq": peak(tuple(f"].dq[{k}]" for k in range(1, 5))),
        }

    def columns(self, rec):
        """Recorded columns by FMI name (plant outputs, controller outputs) plus the true
        error `true.error[m]`, over t_k."""
        out = {"time": rec["time"]}
        for i, name in enumerate(rec["y_names"]):
            out[name] = rec["Y"][:, i]
        for i, name in enumerate(rec["u_names"]):
            out.setdefault(name, rec["U"][:, i])
        e = self._true_error(rec["Y"][:, rec["ee"]], rec["U"][:, rec["zeta_d"]])
        for m in range(e.shape[1]):
            out[f"true.error[{m + 1}]"] = e[:, m]
        return out


class Workspace:
    """The two FMUs extracted into a private directory, with one Pair per thread."""

    def __init__(self, controller_fmu, plant_fmu):
        self.tmp = tempfile.mkdtemp(prefix="comanip-sweep-")
        self.ctrl = Unit(controller_fmu, self.tmp)
        self.plant = Unit(plant_fmu, self.tmp)
        self.pairs = {}
        self.lock = threading.Lock()

    def pair(self):
        key = threading.get_ident()
        with self.lock:
            if key not in self.pairs:
                self.pairs[key] = Pair(self.ctrl, self.plant)
            return self.pairs[key]

    def close(self):
        with self.lock:
            for pair in self.pairs.values():
                pair.discard()
            self.pairs.clear()
        shutil.rmtree(self.tmp, ignore_errors=True)
