"""Multi-rate closed loop of the decentralized FMUs with fmpy (DESIGN §12).

coordinator.fmu (every `every`-th base step: 20 Hz for paper-4's 0.01 s and every = 5)
→ network.fmu (delay, loss, seed) → robot-<i>.fmu (every base step: 100 Hz) ↔ plant.fmu,
every connection by name (the network's inputs are `sent.<name>`). The coordinator's
inputs are the robots' reports `ee[e].h.*`. An observer — a second coordinator.fmu
instance fed with the plant's end-effector positions at every base step, connected to
nothing else — gives the true formation signals (`formation.*`).

At each base point t_k (Gauss-Seidel, no co-simulation delay): plant → robot states;
at coordinator points robots' reports → coordinator, coordinator references → network
(not while `silence` = (t0, t1) covers t_k: the coordinator is silent); network →
robot references; robot commands → plant; plant end-effectors → observer; record;
then every FMU steps (the coordinator over `every` base steps at its points).
With `network=False` the coordinator's references go to the robots directly.
"""
import shutil
import sys
import tempfile
import time as _time

from .loop import _Unit

#: Per-robot columns a decentralized run records besides the centralized CSV's.
EXTRA = ("ref.seq", "ref.age")
#: The network's counters, recorded when it is there.
NETWORK = ("network.sent", "network.lost")


class _Link:
    """Copies the outputs `src_names` of one slave to the inputs `dst_names` of another
    (Reals and Integers separately)."""

    def __init__(self, src, su, src_names, dst, du, dst_names):
        self.parts = []
        for kind, get, setf in (("Real", "getReal", "setReal"),
                                ("Integer", "getInteger", "setInteger")):
            pairs = [(a, b) for a, b in zip(src_names, dst_names) if su.type[a] == kind]
            if pairs:
                self.parts.append((getattr(src, get), [su.vr[a] for a, _ in pairs],
                                   getattr(dst, setf), [du.vr[b] for _, b in pairs]))

    def __call__(self):
        for get, svr, setf, dvr in self.parts:
            setf(dvr, get(svr))


def _by_name(src, su, dst, du, rename=lambda n: n):
    """Link every input of `du` whose (renamed) name is an output of `su`."""
    names = [n for n in du.inputs if rename(n) in su.outputs]
    return _Link(src, su, [rename(n) for n in names], dst, du, names), names


class System:
    """The decentralized FMUs of one fleet, instantiated and connected."""

    def __init__(self, fmus, n_robots, tmp, delay=0.0, loss=0.0, seed=1, network=True,
                 params=None):
        u = lambda name: _Unit(fmus / f"{name}.fmu", tmp)  # noqa: E731
        self.units = {"coordinator": u("coordinator"), "plant": u("plant")}
        self.robots = [f"robot-{i}" for i in range(1, n_robots + 1)]
        for r in self.robots:
            self.units[r] = u(r)
        if network:
            self.units["network"] = u("network")
        self.slaves = {k: self._start(k, v, delay, loss, seed, (params or {}).get(k))
                       for k, v in self.units.items()}
        self.slaves["observer"] = self._start("observer", self.units["coordinator"], 0, 0, 0,
                                              (params or {}).get("coordinator"))
        self.units["observer"] = self.units["coordinator"]
        self._connect(network)

    def _start(self, name, unit, delay, loss, seed, params=None):
        from fmpy.fmi2 import FMU2Slave
        sl = FMU2Slave(guid=unit.md.guid, unzipDirectory=unit.dir,
                       modelIdentifier=unit.md.coSimulation.modelIdentifier, instanceName=name)
        sl.instantiate()
        sl.setupExperiment(startTime=0.0)
        sl.enterInitializationMode()
        if name == "network":
            sl.setReal([unit.vr["network.delay"], unit.vr["network.loss"]], [delay, loss])
            sl.setInteger([unit.vr["network.seed"]], [seed])
        for k, v in (params or {}).items():
            sl.setReal([unit.vr[k]], [v])
        sl.exitInitializationMode()
        return sl

    def _link(self, a, b, rename=lambda n: n):
        link, names = _by_name(self.slaves[a], self.units[a], self.slaves[b], self.units[b],
                               rename)
        return link, names

    def _connect(self, network):
        c, p = "coordinator", "plant"
        self.states = [self._link(p, r)[0] for r in self.robots]
        self.commands = [self._link(r, p)[0] for r in self.robots]
        self.reports = [self._link(r, c)[0] for r in self.robots]
        if network:
            self.send = [self._link(c, "network", lambda n: n.removeprefix("sent."))[0]]
            self.receive = [self._link("network", r)[0] for r in self.robots]
        else:
            self.send = []
            self.receive = [self._link(c, r)[0] for r in self.robots]
        # the observer: plant end-effectors ee[e].x → ee[e].h.x
        self.observe = self._link(p, "observer", lambda n: n.replace(".h.", "."))[0]
        cu, pu = self.units[c], self.units[p]
        missing = [n for n in pu.inputs if not any(n in self.units[r].outputs for r in self.robots)]
        missing += [n for n in cu.inputs if n.startswith("ee[")
                    and not any(n in self.units[r].outputs for r in self.robots)]
        if missing:
            raise ValueError(f"unconnected inputs: {missing}")

    def point(self, k, t, every, silence=None):
        """The exchange at base point k (time t); `silence`: (t0, t1) or None."""
        coord = k % every == 0
        silent = silence is not None and silence[0] <= t < silence[1]
        for link in self.states:
            link()
        if coord:
            for link in self.reports:
                link()
            if not silent:
                for link in self.send:
                    link()
        if self.send or (coord and not silent):
            for link in self.receive:
                link()
        for link in self.commands:
            link()
        self.observe()

    def advance(self, k, t, step, every):
        """Every FMU steps from base point k (the coordinator at its own points only)."""
        if k % every == 0:
            self.slaves["coordinator"].doStep(t, every * step)
        for name, sl in self.slaves.items():
            if name != "coordinator":
                sl.doStep(t, step)

    def snapshot(self):
        """Every FMU's state (fmi2GetFMUstate)."""
        return {k: s.getFMUstate() for k, s in self.slaves.items()}

    def restore(self, snap):
        for k, st in snap.items():
            self.slaves[k].setFMUstate(st)

    def free(self):
        for s in self.slaves.values():
            s.terminate()
            s.freeInstance()


def _recorders(sys_, header):
    """(names, value references, getter) per column source: plant states and ee,
    robot commands and flags, observer formation signals; then the extra columns."""
    src = {}
    for h in header[1:]:
        if h == "status":
            continue
        if sys_.units["plant"].causality.get(h) == "output":
            src[h] = "plant"
        elif h.startswith("formation."):
            src[h] = "observer"
        else:
            src[h] = next((r for r in sys_.robots if sys_.units[r].causality.get(h) == "output"),
                          None)
            if src[h] is None:
                raise ValueError(f"column {h} not in the FMUs")
    for i, r in enumerate(sys_.robots, 1):
        for x in EXTRA:
            src[f"robot[{i}].{x}"] = r
    if "network" in sys_.slaves:
        for x in NETWORK:
            src[x] = "network"
    recs = []
    for name in sorted(set(src.values())):
        unit, slave = sys_.units[name], sys_.slaves[name]
        for kind, get in (("Real", slave.getReal), ("Integer", slave.getInteger)):
            names = [h for h, v in src.items() if v == name and unit.type[h] == kind]
            if names:
                recs.append((names, [unit.vr[n] for n in names], get))
    flags = [(sys_.slaves[r], [sys_.units[r].vr[f"robot[{i}].status"]])
             for i, r in enumerate(sys_.robots, 1)]
    flags.append((sys_.slaves["observer"], [sys_.units["observer"].vr["status"]]))
    return recs, flags


def run(fmus, fleet, duration, step, every=5, delay=0.0, loss=0.0, seed=1, silence=None,
        network=True, header=None, params=None, label="", progress=False):
    """Returns dict column → list over t_k = k·step, k = 0..round(duration/step): the
    centralized CSV's columns (`header`; the formation signals of the true formation,
    `status` the OR of every robot's and the observer's flags) plus
    `robot[i].ref.seq` (as received), `robot[i].ref.age` and, with the network,
    `network.sent`, `network.lost`. `params`: {FMU name: {parameter: value}} set
    during initialisation."""
    import pathlib
    tmp = tempfile.mkdtemp()
    try:
        s = System(pathlib.Path(fmus), len(fleet.robots), tmp, delay, loss, seed, network,
                   params)
        recs, flags = _recorders(s, list(header))
        out = {h: [] for h in list(header) + [n for names, _, _ in recs for n in names]}
        n = int(round(duration / step))
        t0 = _time.monotonic()
        for k in range(n + 1):
            t = k * step
            s.point(k, t, every, silence)
            out["time"].append(t)
            for names, vrs, get in recs:
                for name, v in zip(names, get(vrs)):
                    out[name].append(v)
            f = 0
            for sl, vr in flags:
                f |= sl.getInteger(vr)[0]
            out["status"].append(f)
            if k == n:
                break
            s.advance(k, t, step, every)
        if progress:
            print(f"  {label}: {n} steps ({duration:g} s) of the decentralized FMU loop in "
                  f"{_time.monotonic() - t0:.1f} s", file=sys.stderr)
        s.free()
        return out
    finally:
        shutil.rmtree(tmp, ignore_errors=True)
