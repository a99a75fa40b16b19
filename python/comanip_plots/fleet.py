"""Fleet geometry from the fleet TOML (SPEC §6) and the arm's forward kinematics (SPEC §2)."""
import math
import tomllib
from dataclasses import dataclass, field

import numpy as np


@dataclass
class Arm:
    mount: tuple
    links: tuple


@dataclass
class Robot:
    name: str
    platform: str  # unicycle | car-like | omnidirectional
    height: float
    arms: list = field(default_factory=list)
    wheelbase: float = 0.5
    max_steer: float = 0.6


@dataclass
class Fleet:
    name: str
    robots: list
    weighting: str
    trajectory: dict
    step: float
    duration: float
    raw: dict

    @property
    def n_ee(self):
        return sum(len(r.arms) for r in self.robots)

    @property
    def n_zeta(self):
        return 3 * self.n_ee

    def ee_owner(self):
        """[(robot index 0-based, arm index 0-based)] per end-effector, in SPEC §1 order."""
        return [(i, j) for i, r in enumerate(self.robots) for j in range(len(r.arms))]


def load(path):
    with open(path, "rb") as f:
        raw = tomllib.load(f)
    robots = []
    for r in raw["robot"]:
        arms = [Arm(tuple(a.get("mount", (0.0, 0.0))), tuple(a["links"])) for a in r["arm"]]
        robots.append(Robot(
            name=r.get("name", f"r{len(robots) + 1}"),
            platform=r.get("platform", "unicycle"),
            height=float(r.get("height", 0.3)),
            arms=arms,
            wheelbase=float(r.get("wheelbase", 0.5)),
            max_steer=float(r.get("max_steer", 0.6)),
        ))
    sim = raw.get("simulation", {})
    return Fleet(
        name=raw.get("name", "fleet"),
        robots=robots,
        weighting=raw.get("formation", {}).get("weighting", "midpoint"),
        trajectory=raw.get("trajectory", {}),
        step=float(sim.get("step", 0.01)),
        duration=float(sim.get("duration", 30.0)),
        raw=raw,
    )


def csv_header(fleet):
    """Column names of a trajectory CSV, in the order of `comanip_fleet::csv_header`
    (without its trailing `status`, which the FMUs do not expose)."""
    h = ["time"]
    for i, r in enumerate(fleet.robots, 1):
        h += [f"robot[{i}].{v}" for v in ("x", "y", "psi")]
        h += [f"robot[{i}].arm[{j}].q[{k}]" for j in range(1, len(r.arms) + 1) for k in range(1, 5)]
    for i, r in enumerate(fleet.robots, 1):
        h += [f"robot[{i}].u", f"robot[{i}].omega"]
        if r.platform == "omnidirectional":
            h.append(f"robot[{i}].u_lat")
        elif r.platform == "car-like":
            h.append(f"robot[{i}].delta")
        h += [f"robot[{i}].arm[{j}].dq[{k}]" for j in range(1, len(r.arms) + 1) for k in range(1, 5)]
    h += [f"ee[{e}].{v}" for e in range(1, fleet.n_ee + 1) for v in ("x", "y", "z")]
    for name in ("zeta", "zeta_d", "error"):
        h += [f"formation.{name}[{m}]" for m in range(1, fleet.n_zeta + 1)]
    h.append("formation.V")
    return h


def arm_points(x, y, psi, q, arm, height):
    """Joint positions of one arm, shape (5, 3): base on the platform top, shoulder
    (after the vertical link l1), elbow, wrist, end-effector (SPEC §2, eq. 1)."""
    mx, my = arm.mount
    l1, l2, l3, l4 = arm.links
    c, s = math.cos(psi), math.sin(psi)
    bx, by = x + mx * c - my * s, y + mx * s + my * c
    dx, dy = math.cos(psi + q[0]), math.sin(psi + q[0])
    pts = [(bx, by, height), (bx, by, height + l1)]
    r, z, a = 0.0, height + l1, 0.0
    for link, qk in zip((l2, l3, l4), q[1:]):
        a += qk
        r += link * math.cos(a)
        z += link * math.sin(a)
        pts.append((bx + r * dx, by + r * dy, z))
    return np.array(pts)
