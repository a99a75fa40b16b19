"""Fleet geometry from the fleet TOML (DESIGN §6, keys and defaults from the core's schema)
and the arm's forward kinematics (DESIGN §2)."""
import math
import tomllib
from dataclasses import dataclass, field

import numpy as np

from . import schema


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
    wheelbase: float = None  # car-like only
    max_steer: float = None  # car-like only


@dataclass
class Fleet:
    name: str
    robots: list
    weighting: str
    trajectory: dict
    step: float
    duration: float
    resolved: dict

    @property
    def n_ee(self):
        return sum(len(r.arms) for r in self.robots)

    @property
    def n_zeta(self):
        return 3 * self.n_ee

    def ee_owner(self):
        """[(robot index 0-based, arm index 0-based)] per end-effector, in DESIGN §1 order."""
        return [(i, j) for i, r in enumerate(self.robots) for j in range(len(r.arms))]


def load(path):
    """A fleet file with every key filled from the core's schema (`schema.resolve`)."""
    with open(path, "rb") as f:
        raw = tomllib.load(f)
    res = schema.resolve(raw)
    robots = [Robot(name=r["name"], platform=r["platform"], height=float(r["height"]),
                    arms=[Arm(tuple(a["mount"]), tuple(a["links"])) for a in r["arm"]],
                    wheelbase=r["wheelbase"], max_steer=r["max_steer"])
              for r in res["robot"]]
    return Fleet(
        name=res["name"],
        robots=robots,
        weighting=res["formation"]["weighting"],
        trajectory=res["trajectory"],
        step=float(res["simulation"]["step"]),
        duration=float(res["simulation"]["duration"]),
        resolved=res,
    )


def csv_header(fleet):
    """Column names of a trajectory CSV, as `comanip_fleet::csv_header` (from the schema)."""
    return schema.csv_columns(fleet.resolved)


def arm_points(x, y, psi, q, arm, height):
    """Joint positions of one arm, shape (5, 3): base on the platform top, shoulder
    (after the vertical link l1), elbow, wrist, end-effector (DESIGN §2.1, eq. 1)."""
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
