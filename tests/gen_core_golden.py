"""Writes controller-core/tests/fixtures/numpy_golden.txt: golden vectors of the numpy
reference step (tests/numpy_ref.py, written from docs/DESIGN.md) that the core's own
tests (controller-core/tests/numpy_golden.rs) compare with, so that the core's tests
check the laws against an independent implementation without Python.

    .venv/bin/python tests/gen_core_golden.py      # numpy as pinned in requirements.txt

The file is line-based, whitespace-separated, `#` starts a comment:

    fleet NAME mode M weighting W theta T traj KIND center X Y Z radius R period P velocity VX VY VZ
    shape D THETA PHI                              (M − 1 lines)
    robot PLATFORM height H pose X Y PSI wheelbase L max_steer DMAX
    arm mount MX MY links L1 L2 L3 L4 q_nominal Q1 Q2 Q3 Q4 reach R
    end
    case FLEET t T
    state I X Y PSI Q…                             (4 joints per arm)
    zeta … / zeta_d … / error … / lyapunov V / ee_d … / xdot_ref …   (3M values)
    target I …  w_inv I …  nu I …  lambda2 I L2…  v_solve I …
    cmd I U U_LAT OMEGA DELTA DQ…
    flags I DAMPED STEER_CLAMPED LIMITED           (0 or 1)
    end

Cases cover: angle errors crossing ±π (θ_d near π, measured θ near −π), damping (arms
stretched upright, σ_min → 0), the car-like yaw clamp, the velocity scaling, paper mode
(the steering clamp after the solve) and both weightings.
"""
import math
import pathlib

import numpy as np

import numpy_ref

ROOT = pathlib.Path(__file__).resolve().parent.parent
OUT = ROOT / "controller-core" / "tests" / "fixtures" / "numpy_golden.txt"

LINKS_A = [0.10, 0.35, 0.30, 0.10]
LINKS_B = [0.12, 0.30, 0.25, 0.15]
Q0 = [0.0, 0.6, -0.9, 0.3]


def arm(mount, links, qn):
    return dict(mount=mount, links=links, q=qn, q_nominal=qn,
                reach=numpy_ref.reach(links, qn))


FLEETS = {
    # m = 3: eq. 7's 3m rows, all three platforms, a car whose yaw clamp binds.
    "trio": dict(
        trajectory=dict(kind="circle", center=[0.2, 0.1, 0.55], radius=0.5, period=20.0),
        formation=dict(weighting="midpoint", theta="tangent",
                       shape=[[1.2, 3.0, 0.0], [0.9, -1.4, 0.05]]),
        control=dict(mode="robust"),
        robot=[
            dict(platform="unicycle", height=0.3, pose=[0.8, 0.1, 3.1],
                 arm=[arm([0.2, -0.05], LINKS_A, Q0)]),
            dict(platform="car-like", height=0.3, pose=[-0.4, 0.05, 0.1],
                 wheelbase=0.5, max_steer=0.35, arm=[arm([0.2, -0.05], LINKS_A, Q0)]),
            dict(platform="omnidirectional", height=0.25, pose=[0.2, 0.9, -1.5],
                 arm=[arm([0.15, 0.05], LINKS_B, Q0)]),
        ]),
    # m = 4: dual-arm robots (the dual-arm ν term, 6-row solves), centroid weighting;
    # mounts not symmetric about the platform's axes (the mean mount point matters).
    "duo": dict(
        trajectory=dict(kind="figure-eight", center=[0.0, 0.0, 0.6], radius=0.8, period=30.0),
        formation=dict(weighting="centroid", theta="fixed",
                       shape=[[0.6, 0.0, 0.0], [0.8, 1.6, 0.0], [0.6, -3.1, 0.02]]),
        control=dict(mode="robust"),
        robot=[
            dict(platform="unicycle", height=0.3, pose=[-0.2, -0.3, 0.2],
                 arm=[arm([0.2, -0.25], LINKS_A, Q0), arm([0.25, 0.35], LINKS_B, Q0)]),
            dict(platform="omnidirectional", height=0.3, pose=[0.2, 0.5, 3.0],
                 arm=[arm([0.1, 0.3], LINKS_A, [0.3, 0.5, -0.8, 0.2]),
                      arm([0.15, -0.2], LINKS_B, Q0)]),
        ]),
    # paper mode: W = I, no damping, no ν, the car-like steering clamped after the solve.
    "paper": dict(
        trajectory=dict(kind="line", center=[0.0, 0.0, 0.55], velocity=[0.1, 0.05, 0.0]),
        formation=dict(weighting="midpoint", theta="tangent", shape=[[1.0, 1.5, 0.0]]),
        control=dict(mode="paper"),
        robot=[
            dict(platform="unicycle", height=0.3, pose=[0.0, -0.5, 1.5],
                 arm=[arm([0.2, 0.0], LINKS_A, Q0)]),
            dict(platform="car-like", height=0.3, pose=[0.0, 0.5, 1.6],
                 wheelbase=0.4, max_steer=0.5, arm=[arm([0.2, 0.0], LINKS_A, Q0)]),
        ]),
}


def fmt(xs):
    return " ".join(repr(float(x)) for x in xs)


def fleet_lines(name, d):
    tr, fo = d["trajectory"], d["formation"]
    lines = [f"fleet {name} mode {d['control']['mode']} weighting {fo['weighting']} "
             f"theta {fo['theta']} traj {tr['kind']} center {fmt(tr['center'])} "
             f"radius {float(tr.get('radius', 1.0))!r} period {float(tr.get('period', 60.0))!r} "
             f"velocity {fmt(tr.get('velocity', [0.0] * 3))}"]
    lines += [f"shape {fmt(s)}" for s in fo["shape"]]
    for r in d["robot"]:
        lines.append(f"robot {r['platform']} height {r['height']!r} pose {fmt(r['pose'])} "
                     f"wheelbase {float(r.get('wheelbase', 0.0))!r} "
                     f"max_steer {float(r.get('max_steer', 0.0))!r}")
        for a in r["arm"]:
            lines.append(f"arm mount {fmt(a['mount'])} links {fmt(a['links'])} "
                         f"q_nominal {fmt(a['q_nominal'])} reach {a['reach']!r}")
    lines.append("end")
    return lines


def random_states(fleet, rng, upright):
    states = []
    for r in fleet.robots:
        pose = [p + rng.uniform(-0.3, 0.3) for p in r["pose"][:2]]
        pose.append(r["pose"][2] + rng.uniform(-0.6, 0.6))
        qs = []
        for a in r["arms"]:
            if upright:
                # stretched upright: the z row of J vanishes, σ_min → 0, damping engages
                q = [rng.uniform(-1, 1), math.pi / 2 + rng.uniform(-0.02, 0.02),
                     rng.uniform(-0.02, 0.02), rng.uniform(-0.02, 0.02)]
            else:
                q = [x + rng.uniform(-0.4, 0.4) for x in a["q0"]]
            qs.append(q)
        states.append((pose, qs))
    return states


def case_lines(name, fleet, t, states):
    fks = [[numpy_ref.arm_fk(r["height"], a, s[0], q) for a, q in zip(r["arms"], s[1])]
           for r, s in zip(fleet.robots, states)]
    h = np.array([f[0] for fk in fks for f in fk])
    zeta = numpy_ref.formation_forward(fleet, h)
    zd, zdd = numpy_ref.desired(fleet, t)
    err = zd - zeta
    for k in range(1, fleet.m):
        err[3 * k + 1] = numpy_ref.wrap(err[3 * k + 1])
        err[3 * k + 2] = numpy_ref.wrap(err[3 * k + 2])
    xdot_ref = numpy_ref.inverse_jacobian(fleet, zeta) @ (zdd + fleet.k1 * np.tanh(fleet.k2 * err))
    hd = numpy_ref.formation_inverse(fleet, zd)
    lines = [f"case {name} t {t!r}"]
    for i, (pose, qs) in enumerate(states):
        lines.append(f"state {i} {fmt(pose)} {fmt([x for q in qs for x in q])}")
    lines += [f"zeta {fmt(zeta)}", f"zeta_d {fmt(zd)}", f"error {fmt(err)}",
              f"lyapunov {0.5 * float(err @ err)!r}", f"ee_d {fmt(hd.ravel())}",
              f"xdot_ref {fmt(xdot_ref)}"]
    e = 0
    for i, (r, s, fk) in enumerate(zip(fleet.robots, states, fks)):
        target = []
        for f in fk:
            target.append(xdot_ref[3 * e:3 * e + 3]
                          + fleet.k3 * np.tanh(fleet.k4 * (hd[e] - f[0])))
            e += 1
        info = {}
        v = numpy_ref.robot_velocity(fleet, r, s, fk, target, info)
        c = numpy_ref.command(r, v)
        lines.append(f"target {i} {fmt(np.concatenate(target))}")
        if fleet.mode == "robust":
            lines += [f"w_inv {i} {fmt(info['w_inv'])}", f"nu {i} {fmt(info['nu'])}",
                      f"lambda2 {i} {fmt(info['lambda2'])}", f"v_solve {i} {fmt(info['v_solve'])}"]
            steer = info["yaw_clamped"]
        else:
            steer = False
        if r["platform"] == "car-like" and c["u"] != 0:
            raw = math.atan(r["wheelbase"] * v[1] / c["u"])
            steer = steer or abs(raw) > r["max_steer"] * (1 + 2.2e-16)
        damped = any(x > 0 for x in info.get("lambda2", []))
        lines.append(f"cmd {i} {fmt([c['u'], c['u_lat'], c['omega'], c['delta']])} "
                     f"{fmt([x for dq in c['dq'] for x in dq])}")
        lines.append(f"flags {i} {int(damped)} {int(steer)} {int(info.get('scaled', False))}")
    lines.append("end")
    return lines


def main():
    rng = np.random.default_rng(20261216)
    lines = ["# Generated by tests/gen_core_golden.py from tests/numpy_ref.py; do not edit."]
    for name, d in FLEETS.items():
        lines += fleet_lines(name, d)
        fleet = numpy_ref.Fleet({**d, "robot": [
            {**r, "arm": [{k: a[k] for k in ("mount", "links", "q", "q_nominal", "reach")}
                          for a in r["arm"]]} for r in d["robot"]]})
        for n in range(14):
            t = float(rng.uniform(0.0, 40.0))
            lines += case_lines(name, fleet, t, random_states(fleet, rng, upright=n % 4 == 3))
    OUT.parent.mkdir(parents=True, exist_ok=True)
    OUT.write_text("\n".join(lines) + "\n")
    print(f"wrote {OUT}")


if __name__ == "__main__":
    main()
