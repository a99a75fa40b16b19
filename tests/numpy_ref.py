"""A straightforward numpy implementation of one controller step, written
from the mathematics of docs/DESIGN.md §2–§5 (robust mode: §4.5), not from the Rust
code. It is the independent oracle of
`test_numpy_oracle.py` and the numpy side of the benchmark comparison.

Deliberately plain: dense matrices, J_F⁻¹ built in full as the closed-form Jacobian
of the inverse formation map (3M × 3M), `numpy.linalg` solves, Python loops.

    fleet = Fleet.from_toml(text)            # the fleet file (DESIGN §6)
    cmds = step(fleet, t, states)            # states: [(pose[3], [q[4] per arm])]
    # cmds: per robot dict u, u_lat, omega, delta, dq (list of 4-vectors per arm)
"""
import math
import tomllib

import numpy as np

PLATFORM_INPUTS = {"unicycle": 2, "car-like": 2, "omnidirectional": 3}
ROBUST_DEFAULTS = dict(platform_weight=5.0, joint_weight=1.0, damping_threshold=0.05,
                       damping_max=0.05, posture_gain=1.0, base_heading_gain=2.0,
                       base_reach_gain=1.0, max_speed=1.5, max_yaw_rate=3.0,
                       max_joint_rate=3.0)


def wrap(a):
    """Angle to (−π, π]."""
    w = math.fmod(a + math.pi, 2 * math.pi)
    if w <= 0:
        w += 2 * math.pi
    return w - math.pi


def reach(links, q):
    l1, l2, l3, l4 = links
    return l2 * math.cos(q[1]) + l3 * math.cos(q[1] + q[2]) + l4 * math.cos(q[1] + q[2] + q[3])


class Fleet:
    """The parts of a fleet file one step needs, with DESIGN §6 / fleet-crate defaults."""

    def __init__(self, d):
        tr = d.get("trajectory", {})
        self.kind = tr.get("kind", "hold")
        self.center = np.array(tr.get("center", [0.0, 0.0, 0.0]), float)
        self.radius = float(tr.get("radius", 1.0))
        self.period = float(tr.get("period", 60.0))
        self.velocity = np.array(tr.get("velocity", [0.0, 0.0, 0.0]), float)
        fo = d.get("formation", {})
        self.weighting = fo.get("weighting", "midpoint")
        self.theta_mode = fo.get("theta", "tangent")
        self.shape = [list(map(float, s)) for s in fo.get("shape", [])]
        ctl = d.get("control", {})
        self.mode = ctl.get("mode", "robust")
        self.robust = {k: float(ctl.get(k, v)) for k, v in ROBUST_DEFAULTS.items()}
        self.robots = []
        for r in d["robot"]:
            arms = []
            for a in r["arm"]:
                q0 = list(map(float, a.get("q", [0.0] * 4)))
                qn = list(map(float, a.get("q_nominal", q0)))
                links = list(map(float, a["links"]))
                arms.append(dict(mount=list(map(float, a.get("mount", [0.0, 0.0]))),
                                 links=links, q0=q0, q_nominal=qn,
                                 reach=float(a.get("reach", reach(links, qn)))))
            self.robots.append(dict(platform=r["platform"], height=float(r.get("height", 0.0)),
                                    pose=list(map(float, r.get("pose", [0.0] * 3))),
                                    wheelbase=float(r.get("wheelbase", 0.0)),
                                    max_steer=float(r.get("max_steer", 0.0)), arms=arms))
        self.m = sum(len(r["arms"]) for r in self.robots)
        n = 3 * self.m
        g = d.get("gains", {})

        def gain(k, default, size):
            v = g.get(k, default)
            return np.full(size, float(v)) if np.isscalar(v) else np.array(v, float)
        self.k1, self.k2 = gain("k1", 0.5, n), gain("k2", 1.0, n)
        self.k3, self.k4 = gain("k3", 0.5, 3), gain("k4", 1.0, 3)

    @classmethod
    def from_toml(cls, text):
        return cls(tomllib.loads(text))

    def initial_states(self):
        return [(list(r["pose"]), [list(a["q0"]) for a in r["arms"]]) for r in self.robots]

    def alpha(self, k):
        """Weight of pair k = 1..M−1."""
        return 0.5 if self.weighting == "midpoint" else 1.0 / (k + 1)


# ---- robot layer (DESIGN §2) ----

def arm_fk(height, arm, pose, q):
    """End-effector h, the mount in the world and the 3×(1+1+4) partials
    [∂h/∂(along heading), ∂h/∂ψ, ∂h/∂q1..q4] (+ lateral for omni, added by the caller)."""
    x, y, psi = pose
    q1, q2, q3, q4 = q
    l1, l2, l3, l4 = arm["links"]
    mx, my = arm["mount"]
    s2, c2 = math.sin(q2), math.cos(q2)
    s23, c23 = math.sin(q2 + q3), math.cos(q2 + q3)
    s234, c234 = math.sin(q2 + q3 + q4), math.cos(q2 + q3 + q4)
    sp, cp = math.sin(psi), math.cos(psi)
    spq, cpq = math.sin(psi + q1), math.cos(psi + q1)
    r = l2 * c2 + l3 * c23 + l4 * c234
    za = l1 + l2 * s2 + l3 * s23 + l4 * s234
    px = x + mx * cp - my * sp
    py = y + mx * sp + my * cp
    h = np.array([px + r * cpq, py + r * spq, height + za])
    dr = [-(l2 * s2 + l3 * s23 + l4 * s234), -(l3 * s23 + l4 * s234), -l4 * s234]
    dz = [l2 * c2 + l3 * c23 + l4 * c234, l3 * c23 + l4 * c234, l4 * c234]
    cols = dict(
        u=np.array([cp, sp, 0.0]),
        lat=np.array([-sp, cp, 0.0]),
        psi=np.array([-(mx * sp + my * cp) - r * spq, (mx * cp - my * sp) + r * cpq, 0.0]),
        q=[np.array([-r * spq, r * cpq, 0.0])]
        + [np.array([cpq * dr[i], spq * dr[i], dz[i]]) for i in range(3)],
    )
    return h, np.array([px, py]), cols


def robot_jacobian(robot, cols_per_arm):
    """J of one robot: 3·arms rows, [platform inputs; 4 joints per arm] columns."""
    p = PLATFORM_INPUTS[robot["platform"]]
    na = len(robot["arms"])
    J = np.zeros((3 * na, p + 4 * na))
    for a, cols in enumerate(cols_per_arm):
        rows = slice(3 * a, 3 * a + 3)
        J[rows, 0] = cols["u"]
        if robot["platform"] == "omnidirectional":
            J[rows, 1] = cols["lat"]
        J[rows, p - 1] = cols["psi"]
        for k in range(4):
            J[rows, p + 4 * a + k] = cols["q"][k]
    return J


# ---- formation layer (DESIGN §3) ----

def formation_forward(fleet, h):
    m = fleet.m
    zeta = np.zeros(3 * m)
    c = h[0].copy()
    for k in range(1, m):
        a = fleet.alpha(k)
        b = h[k]
        dl = b - c
        zeta[3 * k:3 * k + 3] = [np.linalg.norm(dl), math.atan2(dl[1], dl[0]),
                                 math.atan2(dl[2], math.hypot(dl[0], dl[1]))]
        c = (1 - a) * c + a * b
    zeta[:3] = c
    return zeta


def shape_delta(s):
    d, th, ph = s
    u = np.array([math.cos(ph) * math.cos(th), math.cos(ph) * math.sin(th), math.sin(ph)])
    D = np.column_stack([u,
                         [-d * math.cos(ph) * math.sin(th), d * math.cos(ph) * math.cos(th), 0.0],
                         [-d * math.sin(ph) * math.cos(th), -d * math.sin(ph) * math.sin(th),
                          d * math.cos(ph)]])
    return d * u, D


def formation_inverse(fleet, zeta):
    m = fleet.m
    h = [None] * m
    c = zeta[:3].copy()
    for k in range(m - 1, 0, -1):
        a = fleet.alpha(k)
        dl, _ = shape_delta(zeta[3 * k:3 * k + 3])
        h[k] = c + (1 - a) * dl
        c = c - a * dl
    h[0] = c
    return np.array(h)


def inverse_jacobian(fleet, zeta):
    """J_F⁻¹ = ∂x/∂ζ (3M × 3M) of the inverse chain, in closed form: identity on the
    P columns; on the S_k columns (1−α_k) D_k for h_{k+1} and −α_k D_k for every
    end-effector computed from C_k (h_1..h_k)."""
    m = fleet.m
    Ji = np.zeros((3 * m, 3 * m))
    for e in range(m):
        Ji[3 * e:3 * e + 3, 0:3] = np.eye(3)
    for k in range(1, m):
        a = fleet.alpha(k)
        _, D = shape_delta(zeta[3 * k:3 * k + 3])
        Ji[3 * k:3 * k + 3, 3 * k:3 * k + 3] = (1 - a) * D
        for e in range(k):
            Ji[3 * e:3 * e + 3, 3 * k:3 * k + 3] = -a * D
    return Ji


# ---- task planning (DESIGN §5) ----

def desired(fleet, t):
    m = fleet.m
    c, R = fleet.center, fleet.radius
    z = np.zeros(3)
    if fleet.kind == "hold":
        p, v, acc = c.copy(), z, z
    elif fleet.kind == "line":
        p, v, acc = c + fleet.velocity * t, fleet.velocity, z
    else:
        w = 2 * math.pi / fleet.period
        s, co = math.sin(w * t), math.cos(w * t)
        if fleet.kind == "circle":
            p = c + R * np.array([co, s, 0.0])
            v = R * w * np.array([-s, co, 0.0])
            acc = R * w * w * np.array([-co, -s, 0.0])
        else:  # figure-eight
            p = c + np.array([R * s, R * s * co, 0.0])
            v = R * w * np.array([co, math.cos(2 * w * t), 0.0])
            acc = R * w * w * np.array([-s, -2 * math.sin(2 * w * t), 0.0])
    v2 = v[0] ** 2 + v[1] ** 2
    if fleet.theta_mode == "tangent" and v2 > 0:
        chi, chid = math.atan2(v[1], v[0]), (v[0] * acc[1] - v[1] * acc[0]) / v2
    else:
        chi, chid = 0.0, 0.0
    zd, zdd = np.zeros(3 * m), np.zeros(3 * m)
    zd[:3], zdd[:3] = p, v
    for k in range(1, m):
        d, th, ph = fleet.shape[k - 1]
        zd[3 * k:3 * k + 3] = [d, wrap(th + chi), wrap(ph)]
        zdd[3 * k + 1] = chid
    return zd, zdd


# ---- kinematic layer (DESIGN §4) ----

def solve(J, w_inv, rhs, nu, damping, info=None):
    """v = J#·rhs + (I − J# J) ν, J# = W⁻¹Jᵀ (J W⁻¹ Jᵀ + λ² I)⁻¹ (KDL-style λ).
    `info` (a list), if given, receives this solve's λ² (0: undamped)."""
    A = J @ np.diag(w_inv) @ J.T
    lam2 = 0.0
    if damping is not None:
        eps, lmax = damping
        smin2 = max(np.linalg.eigvalsh(A).min(), 0.0)
        if smin2 < eps * eps:
            lam2 = (1 - smin2 / (eps * eps)) * lmax * lmax
            A = A + lam2 * np.eye(len(A))
    if info is not None:
        info.append(lam2)
    Jsharp = np.diag(w_inv) @ J.T @ np.linalg.inv(A)
    return Jsharp @ rhs + (np.eye(J.shape[1]) - Jsharp @ J) @ nu


def null_space(fleet, robot, state, fk):
    """Robust ν (control.rs `null_space_objective` docs): joint centring of q2..q4,
    base-follows-EE of the virtual arm (mean mount → mean end-effector), omni
    translation, dual-arm pair bearing."""
    rp = fleet.robust
    p = PLATFORM_INPUTS[robot["platform"]]
    na = len(robot["arms"])
    nu = np.zeros(p + 4 * na)
    pose, qs = state
    psi = pose[2]
    hbar = np.mean([f[0][:2] for f in fk], axis=0)
    pbar = np.mean([f[1] for f in fk], axis=0)
    nom = np.mean([[a["mount"][0] + a["reach"] * math.cos(a["q_nominal"][0]),
                    a["mount"][1] + a["reach"] * math.sin(a["q_nominal"][0])]
                   for a in robot["arms"]], axis=0)
    mnt = np.mean([a["mount"] for a in robot["arms"]], axis=0)
    for a, arm in enumerate(robot["arms"]):
        for k in range(1, 4):
            nu[p + 4 * a + k] = rp["posture_gain"] * wrap(arm["q_nominal"][k] - qs[a][k])
    d = hbar - pbar
    bn = math.atan2(nom[1] - mnt[1], nom[0] - mnt[0])
    rho_n = math.hypot(nom[0] - mnt[0], nom[1] - mnt[1])
    a_err = wrap(math.atan2(d[1], d[0]) - psi - bn)
    nu[p - 1] += rp["base_heading_gain"] * a_err
    if robot["platform"] == "omnidirectional":
        cp, sp = math.cos(psi), math.sin(psi)
        ex = hbar[0] - (pose[0] + cp * nom[0] - sp * nom[1])
        ey = hbar[1] - (pose[1] + sp * nom[0] + cp * nom[1])
        nu[0] += rp["base_reach_gain"] * (cp * ex + sp * ey)
        nu[1] += rp["base_reach_gain"] * (-sp * ex + cp * ey)
    else:
        nu[0] += rp["base_reach_gain"] * (math.hypot(d[0], d[1]) - rho_n) * math.cos(a_err + bn)
    if na == 2:
        (h1, m1, _), (h2, m2, _) = fk
        hb = math.atan2(h2[1] - h1[1], h2[0] - h1[0])
        pb = math.atan2(m2[1] - m1[1], m2[0] - m1[0])
        nu[p - 1] += rp["base_heading_gain"] * wrap(hb - pb)
    return nu


def robot_velocity(fleet, robot, state, fk, target, info=None):
    """The robot's velocity vector [v_p; q̇…]. `info` (a dict), if given, receives the
    intermediate values: W⁻¹ diagonal, ν, each solve's λ², the unclamped solution,
    whether the car-like yaw clamp and the velocity scaling acted."""
    info = {} if info is None else info
    J = robot_jacobian(robot, [f[2] for f in fk])
    rhs = np.concatenate(target)
    p = PLATFORM_INPUTS[robot["platform"]]
    n = J.shape[1]
    if fleet.mode == "paper":
        return solve(J, np.ones(n), rhs, np.zeros(n), None)
    rp = fleet.robust
    w_inv = np.array([1 / rp["platform_weight"]] * p + [1 / rp["joint_weight"]] * (n - p))
    nu = null_space(fleet, robot, state, fk)
    damping = (rp["damping_threshold"], rp["damping_max"])
    info["w_inv"], info["nu"], info["lambda2"] = w_inv, nu, []
    v = solve(J, w_inv, rhs, nu, damping, info["lambda2"])
    info["v_solve"], info["yaw_clamped"] = v.copy(), False
    oi = p - 1
    if robot["platform"] == "car-like":
        L, dmax = robot["wheelbase"], robot["max_steer"]
        lim = abs(v[0]) * math.tan(dmax) / L
        if abs(v[oi]) > lim:
            info["yaw_clamped"] = True
            wc = max(-lim, min(lim, v[oi]))
            J2 = J.copy()
            rhs2 = rhs - J[:, oi] * wc
            J2[:, oi] = 0.0
            nu2 = nu.copy()
            nu2[oi] = 0.0
            v = solve(J2, w_inv, rhs2, nu2, damping, info["lambda2"])
            lim2 = abs(v[0]) * math.tan(dmax) / L
            v[oi] = max(-lim2, min(lim2, wc))
    limits = [rp["max_speed"]] * (p - 1) + [rp["max_yaw_rate"]] + [rp["max_joint_rate"]] * (n - p)
    s = 1.0
    for x, lim in zip(np.abs(v), limits):
        if x * s > lim:
            s = lim / x
    info["scaled"] = s < 1
    return v * s if s < 1 else v


def command(robot, v):
    p = PLATFORM_INPUTS[robot["platform"]]
    c = dict(u=v[0], u_lat=0.0, omega=0.0, delta=0.0,
             dq=[list(v[p + 4 * a:p + 4 * a + 4]) for a in range(len(robot["arms"]))])
    if robot["platform"] == "unicycle":
        c["omega"] = v[1]
    elif robot["platform"] == "omnidirectional":
        c["u_lat"], c["omega"] = v[1], v[2]
    else:
        L, dmax = robot["wheelbase"], robot["max_steer"]
        w = v[1]
        raw = math.atan(L * w / c["u"]) if c["u"] != 0 else math.copysign(dmax, w) * (w != 0)
        c["delta"] = max(-dmax, min(dmax, raw))
        c["omega"] = c["u"] * math.tan(c["delta"]) / L
    return c


def step(fleet, t, states):
    """One controller step: planner → formation law (eq. 7) → kinematic law (eq. 8)."""
    fks = [[arm_fk(r["height"], arm, s[0], q) for arm, q in zip(r["arms"], s[1])]
           for r, s in zip(fleet.robots, states)]
    h = np.array([f[0] for fk in fks for f in fk])
    zeta = formation_forward(fleet, h)
    zd, zdd = desired(fleet, t)
    err = zd - zeta
    for k in range(1, fleet.m):
        err[3 * k + 1] = wrap(err[3 * k + 1])
        err[3 * k + 2] = wrap(err[3 * k + 2])
    xdot_ref = inverse_jacobian(fleet, zeta) @ (zdd + fleet.k1 * np.tanh(fleet.k2 * err))
    hd = formation_inverse(fleet, zd)
    cmds, e = [], 0
    for r, s, fk in zip(fleet.robots, states, fks):
        target = []
        for f in fk:
            target.append(xdot_ref[3 * e:3 * e + 3] + fleet.k3 * np.tanh(fleet.k4 * (hd[e] - f[0])))
            e += 1
        cmds.append(command(r, robot_velocity(fleet, r, s, fk, target)))
    return cmds
