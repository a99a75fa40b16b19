"""The figures of a run: stroboscopic 3-D view (paper Figs. 5/8), position errors
(Fig. 6), shape errors (Fig. 7), commands, and an animated GIF.

Pixel sizes are exactly figsize × dpi (no tight bounding box), so a caller can
check them: see SIZES.
"""
import math

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402
from matplotlib.animation import FuncAnimation, PillowWriter  # noqa: E402
from matplotlib.lines import Line2D  # noqa: E402
from matplotlib.patches import Patch  # noqa: E402
from mpl_toolkits.mplot3d.art3d import Poly3DCollection  # noqa: E402

from . import data as D  # noqa: E402
from .fleet import arm_points  # noqa: E402

DPI = 100
# file → (width in, height in); pixels = inches × DPI
SIZES = {
    "stroboscopic.png": (9.0, 7.0),
    "position_errors.png": (8.0, 6.0),
    "shape_errors.png": (8.0, 8.0),
    "commands.png": (8.0, 8.0),
    "limits.png": (8.0, 8.0),
}
GIF_SIZE, GIF_DPI, GIF_FRAMES, GIF_FPS = (6.0, 4.5), 60, 120, 12

KIND_COLOR = {"unicycle": "tab:orange", "car-like": "tab:green", "omnidirectional": "tab:purple"}
WHEEL_R = 0.10
BODY_Z0 = 0.08


def pixel_size(name, dpi=DPI):
    w, h = SIZES[name]
    return int(round(w * dpi)), int(round(h * dpi))


# ---------------------------------------------------------------- 3-D scene

def _to_world(pose, pts):
    x, y, psi = pose
    c, s = math.cos(psi), math.sin(psi)
    pts = np.asarray(pts, dtype=float)
    return np.column_stack([x + c * pts[:, 0] - s * pts[:, 1], y + s * pts[:, 0] + c * pts[:, 1]])


def _prism(pose, footprint, z0, z1):
    """Faces of a vertical prism over a local footprint polygon."""
    xy = _to_world(pose, footprint)
    n = len(xy)
    bottom = [(*p, z0) for p in xy]
    top = [(*p, z1) for p in xy]
    sides = [[bottom[k], bottom[(k + 1) % n], top[(k + 1) % n], top[k]] for k in range(n)]
    return [top, bottom] + sides


def _wheel(pose, center, heading, radius=WHEEL_R, n=14):
    """A wheel: disc in the vertical plane through `center` (local) along local `heading`."""
    x, y, psi = pose
    c = _to_world(pose, [center])[0]
    a = psi + heading
    t = np.linspace(0, 2 * np.pi, n, endpoint=False)
    return [(c[0] + radius * math.cos(a) * math.cos(tk),
             c[1] + radius * math.sin(a) * math.cos(tk),
             radius + radius * math.sin(tk)) for tk in t]


def platform_parts(robot, pose, delta=0.0):
    """(body faces, wheel polygons, roller segments) of one platform at `pose`."""
    w = 0.20  # half width
    wheels, rollers = [], []
    if robot.platform == "car-like":
        L = robot.wheelbase
        body = _prism(pose, [(-0.12, -w), (L + 0.12, -w), (L + 0.12, w), (-0.12, w)],
                      BODY_Z0, robot.height)
        for side in (-1, 1):
            wheels.append(_wheel(pose, (0.0, side * (w + 0.04)), 0.0))
            wheels.append(_wheel(pose, (L, side * (w + 0.04)), delta))  # steered
    elif robot.platform == "omnidirectional":
        reach = max([math.hypot(*a.mount) for a in robot.arms] + [0.2])
        R = max(0.28, reach + 0.08)
        poly = [(R * math.cos(a), R * math.sin(a)) for a in np.linspace(0, 2 * np.pi, 8, endpoint=False)
                + np.pi / 8]
        body = _prism(pose, poly, BODY_Z0, robot.height)
        for ang in np.radians([60.0, 180.0, 300.0]):
            cxy = ((R + 0.03) * math.cos(ang), (R + 0.03) * math.sin(ang))
            wheels.append(_wheel(pose, cxy, ang + np.pi / 2))
            # rollers: short segments across the rim, along the wheel's axle
            ax_dir = np.array([math.cos(pose[2] + ang), math.sin(pose[2] + ang)])
            c = _to_world(pose, [cxy])[0]
            a = pose[2] + ang + np.pi / 2
            for tk in np.linspace(0, 2 * np.pi, 8, endpoint=False):
                p = np.array([c[0] + WHEEL_R * math.cos(a) * math.cos(tk),
                              c[1] + WHEEL_R * math.sin(a) * math.cos(tk),
                              WHEEL_R + WHEEL_R * math.sin(tk)])
                d = 0.035 * np.array([*ax_dir, 0.0])
                rollers.append((p - d, p + d))
    else:  # unicycle: differential drive, two wheels on one axle
        body = _prism(pose, [(-0.20, -w), (0.30, -w), (0.30, w), (-0.20, w)], BODY_Z0, robot.height)
        for side in (-1, 1):
            wheels.append(_wheel(pose, (0.0, side * (w + 0.04)), 0.0))
    return body, wheels, rollers


def _ordered(points):
    """End-effector points ordered around their centroid (a simple polygon for the object)."""
    c = points.mean(axis=0)
    ang = np.arctan2(points[:, 1] - c[1], points[:, 0] - c[0])
    return points[np.argsort(ang)]


def draw_scene(ax, fleet, cols, k, alpha=0.55, label_time=True):
    """One stroboscopic snapshot at sample k: platforms, arms, carried object."""
    ees = []
    for i, robot in enumerate(fleet.robots, 1):
        pose = (cols[f"robot[{i}].x"][k], cols[f"robot[{i}].y"][k], cols[f"robot[{i}].psi"][k])
        delta = cols[f"robot[{i}].delta"][k] if f"robot[{i}].delta" in cols else 0.0
        body, wheels, rollers = platform_parts(robot, pose, delta)
        ax.add_collection3d(Poly3DCollection(wheels, facecolor="0.15", edgecolor="k",
                                             linewidths=0.3, alpha=min(1.0, alpha + 0.3), zorder=1))
        for a, b in rollers:
            ax.plot(*zip(a, b), color="0.8", lw=0.6, zorder=1.5)
        ax.add_collection3d(Poly3DCollection(body, facecolor=KIND_COLOR[robot.platform],
                                             edgecolor="k", linewidths=0.3, alpha=alpha, zorder=2))
        for j, arm in enumerate(robot.arms, 1):
            q = [cols[f"robot[{i}].arm[{j}].q[{m}]"][k] for m in range(1, 5)]
            p = arm_points(*pose, q, arm, robot.height)
            ax.plot(p[:, 0], p[:, 1], p[:, 2], color="0.1", lw=2.2, solid_capstyle="round", zorder=3)
            ax.scatter(p[1:-1, 0], p[1:-1, 1], p[1:-1, 2], color="0.35", s=4, depthshade=False,
                       zorder=3.5)
            ees.append(p[-1])
    ees = np.array(ees)
    if len(ees) == 2:
        ax.plot(ees[:, 0], ees[:, 1], ees[:, 2], color="goldenrod", lw=4, solid_capstyle="round",
                zorder=4)
    else:
        ax.add_collection3d(Poly3DCollection([_ordered(ees)], facecolor="gold", edgecolor="goldenrod",
                                             linewidths=1.5, alpha=0.75, zorder=4))
    if label_time:
        top = ees.mean(axis=0)
        ax.text(top[0], top[1], top[2] + 0.25, f"{cols['time'][k]:.0f} s", fontsize=7,
                ha="center", color="0.2", zorder=5)


def _limits(ax, fleet, cols):
    xs = [cols[f"robot[{i}].x"] for i in range(1, len(fleet.robots) + 1)]
    ys = [cols[f"robot[{i}].y"] for i in range(1, len(fleet.robots) + 1)]
    xs += [cols[f"ee[{e}].x"] for e in range(1, fleet.n_ee + 1)]
    ys += [cols[f"ee[{e}].y"] for e in range(1, fleet.n_ee + 1)]
    zmax = max(np.max(cols[f"ee[{e}].z"]) for e in range(1, fleet.n_ee + 1))
    x0, x1 = min(map(np.min, xs)) - 0.5, max(map(np.max, xs)) + 0.5
    y0, y1 = min(map(np.min, ys)) - 0.5, max(map(np.max, ys)) + 0.5
    z1 = max(1.0, zmax + 0.3)
    ax.set_xlim(x0, x1)
    ax.set_ylim(y0, y1)
    ax.set_zlim(0.0, z1)
    # z drawn ×1.4 so the arms read; zoom fills the figure
    ax.set_box_aspect((x1 - x0, y1 - y0, 1.4 * z1), zoom=1.15)
    ax.set_xlabel("X (m)")
    ax.set_ylabel("Y (m)")
    ax.set_zlabel("Z (m)")


def snapshot_indices(fleet, cols, n=6):
    """n snapshots over the first lap (circle, figure-eight) or over the whole run."""
    t = cols["time"]
    span = t[-1]
    period = fleet.trajectory.get("period")
    kind = fleet.trajectory.get("kind")
    if kind in ("circle", "figure-eight") and period and period <= span:
        times = np.linspace(0.0, period, n, endpoint=False)
        if kind == "figure-eight":  # 8 snapshots, less the one on the crossing at T/2
            times = [tk for tk in np.linspace(0.0, period, 8, endpoint=False)
                     if abs(tk - period / 2) > 0.05 * period]
    else:
        times = np.linspace(0.0, span, n)
    return sorted({int(np.argmin(np.abs(t - tk))) for tk in times})


def _paths(ax, fleet, cols, upto=None):
    s = slice(None, upto)
    z = [cols[f"formation.zeta_d[{m}]"] for m in (1, 2, 3)]
    a = [cols[f"formation.zeta[{m}]"] for m in (1, 2, 3)]
    for i in range(1, len(fleet.robots) + 1):
        ax.plot(cols[f"robot[{i}].x"][s], cols[f"robot[{i}].y"][s], 0 * cols[f"robot[{i}].x"][s],
                color=KIND_COLOR[fleet.robots[i - 1].platform], lw=0.6, alpha=0.7, zorder=0)
    ax.plot(*(c[s] for c in z), color="tab:red", lw=3.0, alpha=0.45, zorder=3.7)
    ax.plot(*(c[s] for c in a), color="tab:blue", lw=1.0, zorder=3.8)


def _legend(ax, fleet):
    kinds = []
    for r in fleet.robots:
        if r.platform not in kinds:
            kinds.append(r.platform)
    handles = [Patch(facecolor=KIND_COLOR[k], edgecolor="k", label=k) for k in kinds]
    handles += [Line2D([], [], color="0.1", lw=2.2, label="arm links"),
                Patch(facecolor="gold", edgecolor="goldenrod", label="carried object"),
                Line2D([], [], color="tab:red", lw=3, alpha=0.45, label="desired point of interest"),
                Line2D([], [], color="tab:blue", label="actual point of interest")]
    ax.legend(handles=handles, loc="upper left", fontsize=7, framealpha=0.8)


def stroboscopic(fleet, cols, path, dpi=DPI):
    fig = plt.figure(figsize=SIZES["stroboscopic.png"], dpi=dpi)
    ax = fig.add_subplot(projection="3d", computed_zorder=False)
    _paths(ax, fleet, cols)
    for k in snapshot_indices(fleet, cols):
        draw_scene(ax, fleet, cols, k)
    _limits(ax, fleet, cols)
    ax.view_init(elev=32, azim=-58)
    _legend(ax, fleet)
    ax.set_title(f"{fleet.name}: stroboscopic view", fontsize=10)
    fig.subplots_adjust(left=0.0, right=1.0, bottom=0.02, top=0.95)
    fig.savefig(path, dpi=dpi)
    plt.close(fig)


# ---------------------------------------------------------------- time plots

COMPONENT = ["d", "θ", "φ"]
TRANSIENT = 30.0  # s: the linear panels show the transient, a log panel the whole run


def component_label(m):
    """Name of ζ component m (1-based): x̃, ỹ, z̃ of the point of interest, then d̃_k, θ̃_k, φ̃_k."""
    if m <= 3:
        return ["x̃", "ỹ", "z̃"][m - 1]
    k, c = divmod(m - 4, 3)
    return f"{COMPONENT[c]}̃{k + 1}"


def position_errors(cols, path, name="", dpi=DPI):
    t = cols["time"]
    fig, (a1, a2) = plt.subplots(2, 1, figsize=SIZES["position_errors.png"], dpi=dpi,
                                 gridspec_kw={"height_ratios": [3, 2]})
    for m, c in zip((1, 2, 3), ("tab:blue", "tab:red", "tab:green")):
        a1.plot(t, cols[f"formation.error[{m}]"], color=c, label=component_label(m))
    a1.set_xlim(0, min(t[-1], TRANSIENT))
    a1.set_xlabel(f"time (s), first {min(t[-1], TRANSIENT):g} s", fontsize=8)
    a1.axhline(0, color="0.5", lw=0.5)
    a1.set_ylabel("error (m)")
    a1.legend(loc="upper right")
    a1.set_title(f"{name}: position errors of the point of interest (Fig. 6)", fontsize=10)
    norm = np.sqrt(sum(cols[f"formation.error[{m}]"] ** 2 for m in (1, 2, 3)))
    a2.semilogy(t, np.maximum(norm, 1e-12), color="k", lw=1.0, label="‖P̃‖")
    a2.axhline(0.01, color="tab:red", ls=":", lw=1.0, label="1 cm")
    a2.set_ylabel("‖P̃‖ (m)")
    a2.set_xlabel("time (s), whole run")
    a2.legend(loc="upper right")
    for a in (a1, a2):
        a.grid(alpha=0.3)
    fig.subplots_adjust(left=0.11, right=0.97, top=0.94, bottom=0.09, hspace=0.3)
    fig.savefig(path, dpi=dpi)
    plt.close(fig)


def shape_errors(cols, path, name="", dpi=DPI):
    t = cols["time"]
    links = (D.n_zeta(cols) - 3) // 3
    fig, axes = plt.subplots(4, 1, figsize=SIZES["shape_errors.png"], dpi=dpi,
                             gridspec_kw={"height_ratios": [2, 2, 2, 2.4]})
    units = ["m", "rad", "rad"]
    span = min(t[-1], TRANSIENT)
    colors = plt.rcParams["axes.prop_cycle"].by_key()["color"]
    for c, ax in enumerate(axes[:3]):
        for k in range(links):
            m = 4 + 3 * k + c
            ax.plot(t, cols[f"formation.error[{m}]"], color=colors[k % 10], label=f"link {k + 1}")
        ax.axhline(0, color="0.5", lw=0.5)
        ax.set_xlim(0, span)
        ax.set_ylabel(f"{COMPONENT[c]}̃ ({units[c]})")
        ax.legend(loc="upper right", fontsize=8)
        if c < 2:
            ax.tick_params(labelbottom=False)
    axes[2].set_xlabel(f"time (s), first {span:g} s", fontsize=8)
    ax = axes[3]
    for k in range(links):
        d = np.abs(cols[f"formation.error[{4 + 3 * k}]"])
        a = np.maximum(np.abs(cols[f"formation.error[{5 + 3 * k}]"]),
                       np.abs(cols[f"formation.error[{6 + 3 * k}]"]))
        ax.semilogy(t, np.maximum(d, 1e-14), color=colors[k % 10], lw=1.0, label=f"|d̃{k + 1}| (m)")
        ax.semilogy(t, np.maximum(a, 1e-14), color=colors[k % 10], lw=1.0, ls="--",
                    label=f"max(|θ̃{k + 1}|, |φ̃{k + 1}|) (rad)")
    ax.axhline(0.01, color="tab:red", ls=":", lw=1.0)
    ax.set_ylabel("magnitude")
    ax.set_xlabel("time (s), whole run")
    ax.legend(loc="upper right", fontsize=7, ncol=2)
    for ax in axes:
        ax.grid(alpha=0.3)
    axes[0].set_title(f"{name}: shape errors (Fig. 7): distance d̃, angles θ̃ (XY), φ̃ (elevation)",
                      fontsize=10)
    fig.subplots_adjust(left=0.11, right=0.97, top=0.95, bottom=0.07, hspace=0.35)
    fig.savefig(path, dpi=dpi)
    plt.close(fig)


def commands(fleet, cols, path, dpi=DPI):
    t = cols["time"]
    ids = D.robot_ids(cols)
    has_delta = any(f"robot[{i}].delta" in cols for i in ids)
    n = 4 if has_delta else 3
    fig, axes = plt.subplots(n, 1, figsize=SIZES["commands.png"], dpi=dpi, sharex=True)
    colors = plt.rcParams["axes.prop_cycle"].by_key()["color"]
    styles = ["-", "--", ":", "-."]
    for i in ids:
        c = colors[(i - 1) % len(colors)]
        kind = fleet.robots[i - 1].platform if fleet else ""
        axes[0].plot(t, cols[f"robot[{i}].u"], color=c, label=f"u{i} ({kind})")
        if f"robot[{i}].u_lat" in cols:
            axes[0].plot(t, cols[f"robot[{i}].u_lat"], color=c, ls="--", label=f"u_lat{i}")
        axes[1].plot(t, cols[f"robot[{i}].omega"], color=c, label=f"ω{i}")
        if has_delta and f"robot[{i}].delta" in cols:
            axes[2].plot(t, cols[f"robot[{i}].delta"], color=c, label=f"δ{i}")
        for j in range(1, D.arms_of(cols, i) + 1):
            for k in range(1, 5):
                axes[-1].plot(t, cols[f"robot[{i}].arm[{j}].dq[{k}]"], color=c, lw=0.8,
                              ls=styles[(k - 1 + 2 * (j - 1)) % 4],
                              label=f"r{i} arm {j}" if k == 1 else None)
    labels = ["platform u, u_lat (m/s)", "platform ω (rad/s)"]
    if has_delta:
        labels.append("steering δ (rad)")
    labels.append("joint dq/dt (rad/s)")
    for ax, lab in zip(axes, labels):
        ax.set_ylabel(lab, fontsize=8)
        ax.grid(alpha=0.3)
        ax.legend(loc="upper right", fontsize=7, ncol=3)
    axes[0].set_title(f"{fleet.name if fleet else ''}: commands (joints: line style = joint 1–4)",
                      fontsize=10)
    axes[-1].set_xlabel("time (s)")
    fig.subplots_adjust(left=0.11, right=0.97, top=0.95, bottom=0.06, hspace=0.1)
    fig.savefig(path, dpi=dpi)
    plt.close(fig)


# ---------------------------------------------------------------- animation

def animation(fleet, cols, path, frames=GIF_FRAMES, fps=GIF_FPS, dpi=GIF_DPI):
    """Animated GIF: the fleet moving, paths drawn so far. Returns the number of frames."""
    t = cols["time"]
    idx = np.unique(np.linspace(0, len(t) - 1, frames).round().astype(int))
    fig = plt.figure(figsize=GIF_SIZE, dpi=dpi)
    ax = fig.add_subplot(projection="3d", computed_zorder=False)
    fig.subplots_adjust(left=0.0, right=1.0, bottom=0.0, top=0.95)

    def frame(n):
        ax.cla()
        k = idx[n]
        _paths(ax, fleet, cols, upto=k + 1)
        draw_scene(ax, fleet, cols, k, alpha=0.8, label_time=False)
        _limits(ax, fleet, cols)
        ax.view_init(elev=32, azim=-58)
        ax.set_title(f"{fleet.name}  t = {t[k]:5.1f} s", fontsize=9)
        return []

    anim = FuncAnimation(fig, frame, frames=len(idx), blit=False)
    anim.save(path, writer=PillowWriter(fps=fps), dpi=dpi)
    plt.close(fig)
    return len(idx)


# ---------------------------------------------------------------- limits

def _or(own, fleet_wide):
    return own if math.isfinite(own) else fleet_wide


def limit_ratios(fleet, cols):
    """Each limit of the fleet (DESIGN §4.5.5) against the run, as ratios that must stay
    ≤ 1: `{"range": {name: r}, "velocity": {...}, "change": {...}}`, with r the joint's
    distance-normalised position (0 at mid-range, 1 on a bound), |command| / limit, and
    |command change over a period| / (acceleration limit × period). Only finite limits."""
    res = fleet.resolved
    ctl, dt = res["control"], fleet.step
    out = {"range": {}, "velocity": {}, "change": {}}

    def add(kind, name, values, lim):
        if math.isfinite(lim) and lim > 0 and name in cols:
            out[kind][name] = np.abs(values(cols[name])) / lim

    step = lambda x: np.diff(x, prepend=0.0)  # the robots start at rest
    for i, r in enumerate(res["robot"], 1):
        speed = _or(r["max_speed"], ctl["max_speed"])
        yaw = _or(r["max_yaw_rate"], ctl["max_yaw_rate"])
        for v in ("u", "u_lat"):
            add("velocity", f"robot[{i}].{v}", lambda x: x, speed)
            add("change", f"robot[{i}].{v}", step, r["max_accel"] * dt)
        if r["platform"] == "car-like":
            add("change", f"robot[{i}].delta", step, (r["max_steer_rate"] or math.inf) * dt)
        else:
            add("velocity", f"robot[{i}].omega", lambda x: x, yaw)
            add("change", f"robot[{i}].omega", step, r["max_yaw_accel"] * dt)
        for j, a in enumerate(r["arm"], 1):
            for k in range(1, 5):
                lo, hi = a["q_min"][k - 1], a["q_max"][k - 1]
                q = f"robot[{i}].arm[{j}].q[{k}]"
                if math.isfinite(lo) and math.isfinite(hi) and hi > lo and q in cols:
                    out["range"][q] = np.abs(cols[q] - (lo + hi) / 2) / ((hi - lo) / 2)
                dq = f"robot[{i}].arm[{j}].dq[{k}]"
                add("velocity", dq, lambda x: x, _or(a["dq_max"][k - 1], ctl["max_joint_rate"]))
                add("change", dq, step, a["ddq_max"][k - 1] * dt)
    return out


def has_limits(fleet):
    """True when the fleet sets any finite limit of its own (robot or arm keys)."""
    keys = ("max_speed", "max_yaw_rate", "max_accel", "max_yaw_accel", "max_steer_rate")
    return any(math.isfinite(r[k] or math.inf) for r in fleet.resolved["robot"] for k in keys) or \
        any(math.isfinite(x) for r in fleet.resolved["robot"] for a in r["arm"]
            for k in ("q_min", "q_max", "dq_max", "ddq_max") for x in a[k])


def limits(fleet, cols, path, dpi=DPI):
    """limits.png: joint positions within their ranges, commands against their velocity
    limits and their changes against their acceleration limits, all as ratios (1 = on
    the limit), for every finite limit of the fleet."""
    t = cols["time"]
    r = limit_ratios(fleet, cols)
    fig, axes = plt.subplots(3, 1, figsize=SIZES["limits.png"], dpi=dpi, sharex=True)
    titles = {"range": "joint position in its range (|q − mid| / half-range)",
              "velocity": "|command| / velocity limit",
              "change": "|change per period| / (acceleration limit × period)"}
    for ax, kind in zip(axes, ("range", "velocity", "change")):
        for name, v in r[kind].items():
            ax.plot(t, v, lw=0.8, label=name)
        ax.axhline(1.0, color="red", lw=1.2, ls="--")
        ax.set_ylim(0, 1.15)
        ax.set_ylabel(titles[kind], fontsize=7)
        ax.grid(alpha=0.3)
        if r[kind] and len(r[kind]) <= 12:
            ax.legend(loc="lower right", fontsize=6, ncol=3)
    axes[0].set_title(f"{fleet.name}: every limit of the fleet (red: the limit)", fontsize=10)
    axes[-1].set_xlabel("time (s)")
    fig.subplots_adjust(left=0.1, right=0.97, top=0.95, bottom=0.06, hspace=0.12)
    fig.savefig(path, dpi=dpi)
    plt.close(fig)
