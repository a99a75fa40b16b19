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

#: Extra columns a decentralized run records besides the centralized CSV's.
EXTRA = ("ref.seq", "ref.age")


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
        self.slaves["observer"] = self._start("observer", self.units["coordinator"], 0, 0, 0)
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

    def free(self):
        for s in self.slaves.values():
            s.terminate()
            s.freeInstance()


def _recorders(sys_, header):
    """(unit name, slave, names, getter) per column source: plant states and ee, robot
    commands and flags, observer formation signals."""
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
    recs = []
    for name in {v for v in src.values()}:
        unit, slave = sys_.units[name], sys_.slaves[name]
        for kind, get in (("Real", slave.getReal), ("Integer", slave.getInteger)):
            names = [h for h, v in src.items() if v == name and unit.type[h] == kind]
            if names:
                recs.append((names, [unit.vr[n] for n in names], get))
    return recs


def run(fmus, fleet, duration, step, every=5, delay=0.0, loss=0.0, seed=1, silence=None,
        network=True, header=None, params=None, label="", progress=False):
    """Returns dict column → list over t_k = k·step, k = 0..round(duration/step): the
    centralized CSV's columns (`header`, formation signals of the true formation) plus
    `robot[i].ref.seq` (as received), `robot[i].ref.age`, `network.sent`, `network.lost`.
    `params`: {fmu name: {parameter: value}} set during initialisation."""
    import pathlib
    fmus = pathlib.Path(fmus)
    n_robots = len(fleet.robots)
    tmp = tempfile.mkdtemp()
    try:
        s = System(fmus, n_robots, tmp, delay, loss, seed, network, params)
        header = list(header)
        recs = _recorders(s, header)
        extra = [(r, f"robot[{i}].{x}") for i, r in enumerate(s.robots, 1) for x in EXTRA]
        ex_recs = []
        for r, name in extra:
            unit, slave = s.units[r], s.slaves[r]
            get = slave.getInteger if unit.type[name] == "Integer" else slave.getReal
            ex_recs.append((name, unit.vr[name], get))
        status_vr = [(s.slaves[r], s.units[r].vr[f"robot[{i}].status"])
                     for i, r in enumerate(s.robots, 1)]
        obs_status = (s.slaves["observer"], s.units["observer"].vr["status"])
        net = ("network" in s.slaves and
               (s.slaves["network"], [s.units["network"].vr[n] for n in ("network.sent", "network.lost")]))
        out = {h: [] for h in header + [n for _, n in extra] + ["network.sent", "network.lost"]}
        n = int(round(duration / step))
        t0 = _time.monotonic()
        for k in range(n + 1):
            t = k * step
            coord = k % every == 0
            silent = silence is not None and silence[0] <= t < silence[1]
            for link in s.states:
                link()
            if coord:
                for link in s.reports:
                    link()
                if not silent:
                    for link in s.send:
                        link()
            if network or (coord and not silent):
                for link in s.receive:
                    link()
            for link in s.commands:
                link()
            s.observe()
            out["time"].append(t)
            for names, vrs, get in recs:
                for name, v in zip(names, get(vrs)):
                    out[name].append(v)
            for name, vr, get in ex_recs:
                out[name].append(get([vr])[0])
            flags = obs_status[0].getInteger([obs_status[1]])[0]
            for sl, vr in status_vr:
                flags |= sl.getInteger([vr])[0]
            out["status"].append(flags)
            counts = net[0].getInteger(net[1]) if net else [0, 0]
            out["network.sent"].append(counts[0])
            out["network.lost"].append(counts[1])
            if k == n:
                break
            if coord:
                s.slaves["coordinator"].doStep(t, every * step)
            for name, sl in s.slaves.items():
                if name != "coordinator":
                    sl.doStep(t, step)
        if progress:
            print(f"  {label}: {n} steps ({duration:g} s) of the decentralized FMU loop in "
                  f"{_time.monotonic() - t0:.1f} s", file=sys.stderr)
        s.free()
        return out
    finally:
        shutil.rmtree(tmp, ignore_errors=True)
