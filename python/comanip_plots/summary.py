"""summary.md: final and worst errors, convergence time to 1 cm, command peaks.

Definitions (all from the CSV):
- ‖P̃‖: Euclidean norm of the point-of-interest error (formation.error[1..3]).
- lengths: the components in metres — x̃, ỹ, z̃ and every d̃_k; angles: θ̃_k, φ̃_k (rad).
- final: |value| at the last sample; worst after 30 s: max |value| over t ≥ 30 s
  ("n/a" when the run is shorter than 30 s).
- convergence time to 1 cm: the earliest sample time t_c such that every length
  component stays below 0.01 m in magnitude for all t ≥ t_c ("not reached" if the
  last sample is not below). The same for the angles with 0.01 rad.
- command peaks: max |·| over the whole run (and over t ≥ 30 s) of u, u_lat, ω, δ
  and, over all joints of the robot, of q̇.
"""
import numpy as np

from . import data as D
from .figures import component_label

AFTER = 30.0
TOL_LEN = 0.01
TOL_ANG = 0.01


def is_length(m):
    return m <= 3 or (m - 4) % 3 == 0


def convergence_time(t, err, tol):
    """Earliest t_c with |err(t)| < tol for all t ≥ t_c (err: samples × components)."""
    bad = np.nonzero(np.max(np.abs(err), axis=1) >= tol)[0]
    if len(bad) == 0:
        return float(t[0])
    if bad[-1] == len(t) - 1:
        return None
    return float(t[bad[-1] + 1])


def compute(cols, fleet=None):
    t = cols["time"]
    nz = D.n_zeta(cols)
    late = t >= AFTER - 1e-9
    err = np.column_stack([cols[f"formation.error[{m}]"] for m in range(1, nz + 1)])
    lengths = [m - 1 for m in range(1, nz + 1) if is_length(m)]
    angles = [m - 1 for m in range(1, nz + 1) if not is_length(m)]
    pnorm = np.sqrt(np.sum(err[:, :3] ** 2, axis=1))

    def worst(x):
        return float(np.max(np.abs(x[late]))) if late.any() else None

    s = {
        "duration": float(t[-1]), "samples": len(t), "M": D.n_ee(cols),
        "robots": len(D.robot_ids(cols)),
        "final_P": float(pnorm[-1]), "worst_P": worst(pnorm),
        "final_len": float(np.max(np.abs(err[-1, lengths]))),
        "worst_len": worst(err[:, lengths]) if late.any() else None,
        "final_ang": float(np.max(np.abs(err[-1, angles]))),
        "worst_ang": worst(err[:, angles]) if late.any() else None,
        "t_len": convergence_time(t, err[:, lengths], TOL_LEN),
        "t_ang": convergence_time(t, err[:, angles], TOL_ANG),
        "final_V": float(cols["formation.V"][-1]),
        "components": [],
        "robots_peaks": [],
    }
    for m in range(1, nz + 1):
        x = err[:, m - 1]
        s["components"].append({
            "m": m, "name": component_label(m), "unit": "m" if is_length(m) else "rad",
            "initial": float(x[0]), "final": float(x[-1]), "worst": worst(x)})
    for i in D.robot_ids(cols):
        r = {"i": i, "kind": fleet.robots[i - 1].platform if fleet else ""}
        for key in ("u", "u_lat", "omega", "delta"):
            name = f"robot[{i}].{key}"
            r[key] = (float(np.max(np.abs(cols[name]))), worst(cols[name])) if name in cols else None
        dq = np.column_stack([cols[f"robot[{i}].arm[{j}].dq[{k}]"]
                              for j in range(1, D.arms_of(cols, i) + 1) for k in range(1, 5)])
        r["dq"] = (float(np.max(np.abs(dq))), worst(dq))
        s["robots_peaks"].append(r)
    s["peak_u"] = max(r["u"][0] for r in s["robots_peaks"])
    s["peak_omega"] = max(r["omega"][0] for r in s["robots_peaks"])
    s["peak_dq"] = max(r["dq"][0] for r in s["robots_peaks"])
    return s


def num(x):
    return "n/a" if x is None else f"{x:.4g}"


def tim(x):
    return "not reached" if x is None else f"{x:.2f}"


HEADLINE = ("| fleet | robots | M | final ‖P̃‖ (m) | worst ‖P̃‖ t≥30 s (m) | final lengths (m) "
            "| worst lengths t≥30 s (m) | final angles (rad) | worst angles t≥30 s (rad) "
            "| t to 1 cm (s) | t to 0.01 rad (s) | peak u (m/s) | peak ω (rad/s) | peak q̇ (rad/s) |")


def headline_row(name, s):
    cells = [name, str(s["robots"]), str(s["M"]), num(s["final_P"]), num(s["worst_P"]),
             num(s["final_len"]), num(s["worst_len"]), num(s["final_ang"]), num(s["worst_ang"]),
             tim(s["t_len"]), tim(s["t_ang"]), num(s["peak_u"]), num(s["peak_omega"]),
             num(s["peak_dq"])]
    return "| " + " | ".join(cells) + " |"


def _sep(header):
    return "|" + "---|" * (header.count("|") - 1)


def markdown(name, s, step=None):
    lines = [f"# {name}: closed-loop results", "",
             f"{s['duration']:g} s, {s['samples']} samples"
             + (f" (Δt = {step:g} s)" if step else "")
             + f", {s['robots']} robots, M = {s['M']} end-effectors. "
             "Errors ζ̃ = ζ_d − ζ (angles wrapped). Lengths: max abs over x̃, ỹ, z̃, d̃_k; angles: "
             "max abs over θ̃_k, φ̃_k; peaks: max abs. Definitions in `python/comanip_plots/summary.py`.",
             "", "## Headline", "", HEADLINE, _sep(HEADLINE), headline_row(name, s), "",
             f"Final V = ½ ζ̃ᵀζ̃ = {num(s['final_V'])}.", "",
             "## Formation errors", "",
             "| m | component | unit | initial | final | worst abs t≥30 s |",
             "|---|---|---|---|---|---|"]
    for c in s["components"]:
        lines.append(f"| {c['m']} | {c['name']} | {c['unit']} | {num(c['initial'])} | "
                     f"{num(c['final'])} | {num(c['worst'])} |")
    lines += ["", "## Command peaks (max abs: whole run / t ≥ 30 s)", "",
              "| robot | platform | u (m/s) | u_lat (m/s) | ω (rad/s) | δ (rad) | q̇ (rad/s) |",
              "|---|---|---|---|---|---|---|"]
    for r in s["robots_peaks"]:
        cells = [str(r["i"]), r["kind"]]
        for key in ("u", "u_lat", "omega", "delta", "dq"):
            cells.append("—" if r[key] is None else f"{num(r[key][0])} / {num(r[key][1])}")
        lines.append("| " + " | ".join(cells) + " |")
    return "\n".join(lines) + "\n"


def overview(rows):
    """rows: [(fleet name, summary dict)] → the four-fleet table."""
    return "\n".join([HEADLINE, _sep(HEADLINE)] + [headline_row(n, s) for n, s in rows]) + "\n"
