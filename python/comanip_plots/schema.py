"""The core's schema, as exported by `cargo xtask schema` to `schema.json` next to this
file (docs/DESIGN.md §6, §7): every fleet-file key with its default, and every signal
with its FMU name pattern. Python reads fleet files and names columns through it, so
it has no defaults or names of its own."""
import json
import math
from pathlib import Path

SCHEMA = json.loads((Path(__file__).parent / "schema.json").read_text())
PARAMS = SCHEMA["params"]
SIGNALS = SCHEMA["signals"]


def _applies(row, platform, trajectory):
    w = row["when"]
    if "platform" in w:
        return platform == w["platform"]
    if "trajectory" in w:
        return trajectory in w["trajectory"]
    return True


def _reach(links, q):
    """Horizontal reach of an arm at joints q (DESIGN §2.1: r = l2 c2 + l3 c23 + l4 c234)."""
    _, l2, l3, l4 = links
    _, q2, q3, q4 = q
    return l2 * math.cos(q2) + l3 * math.cos(q2 + q3) + l4 * math.cos(q2 + q3 + q4)


def _default(row, resolved, trajectory):
    d = row["default"]
    rule = d["rule"]
    if rule == "num":
        # one number for a scalar or a broadcast row (per ζ component, per axis)
        shape, v = row["shape"], float(d["value"])  # "inf"/"-inf": a limit that is off
        return [v] * shape["len"] if shape["kind"] == "array" else v
    if rule == "choice":
        return d["value"]
    if rule == "same":
        return resolved[d["key"]]
    if rule == "reach":
        return _reach(resolved["links"], resolved["q_nominal"])
    if rule == "laps":
        if trajectory.get("kind") in ("circle", "figure-eight"):
            return max(d["laps"] * trajectory["period"], d["min"])
        return d["min"]
    return None  # required and absent: the Rust loader refuses such a file


def _resolve_table(table, section, ctx):
    """Every key of `section` in `table` (a dict of the fleet file), defaults filled."""
    out = {}
    for row in (r for r in PARAMS if r["section"] == section):
        key = row["key"]
        if not _applies(row, ctx.get("platform"), ctx["trajectory"].get("kind")):
            out[key] = table.get(key)
        elif key in table:
            out[key] = table[key]
        else:
            out[key] = _default(row, out, ctx["trajectory"])
        if key == "platform":
            ctx["platform"] = out[key]
    return out


def resolve(raw):
    """The fleet file `raw` (as read by tomllib) with every schema key present:
    `{"name", "trajectory": {...}, …, "robot": [{…, "arm": [{…}]}]}`."""
    robots = raw.get("robot", [])
    ctx = {"trajectory": {}}
    out = {"name": raw.get("name", "fleet")}
    for sec in (s["name"] for s in SCHEMA["sections"] if s["scope"] == "fleet"):
        out[sec] = _resolve_table(raw.get(sec, {}), sec, ctx)
        if sec == "trajectory":
            ctx["trajectory"] = out[sec]
    out["robot"] = []
    for i, r in enumerate(robots):
        rr = _resolve_table(r, "robot", ctx)
        rr["name"] = r.get("name", f"r{i + 1}")
        rr["arm"] = [_resolve_table(a, "robot.arm", ctx) for a in r.get("arm", [])]
        out["robot"].append(rr)
    return out


def _fmt(pattern, **ix):
    for k, v in ix.items():
        pattern = pattern.replace("{%s}" % k, str(v))
    return pattern


def signal_names(fleet, keep=lambda s: True):
    """Concrete signal names of a resolved fleet in the core's order (consecutive
    robot- and joint-scoped rows grouped robot by robot, end-effector rows by
    end-effector), for the rows `keep` accepts."""
    robots = fleet["robot"]
    m = sum(len(r["arm"]) for r in robots)
    kind = fleet["trajectory"]["kind"]
    names, rows, i = [], SIGNALS, 0
    while i < len(rows):
        if rows[i]["scope"] in ("robot", "joint"):
            j = i
            while j < len(rows) and rows[j]["scope"] in ("robot", "joint"):
                j += 1
            for n, r in enumerate(robots, 1):
                for s in rows[i:j]:
                    if not keep(s) or not _applies(s, r["platform"], kind):
                        continue
                    if s["scope"] == "joint":
                        names += [_fmt(s["name"], i=n, j=a, k=k)
                                  for a in range(1, len(r["arm"]) + 1) for k in range(1, 5)]
                    else:
                        names.append(_fmt(s["name"], i=n))
            i = j
            continue
        if rows[i]["scope"] == "ee":
            j = i
            while j < len(rows) and rows[j]["scope"] == "ee":
                j += 1
            names += [_fmt(s["name"], e=e) for e in range(1, m + 1)
                      for s in rows[i:j] if keep(s)]
            i = j
            continue
        s = rows[i]
        if keep(s) and _applies(s, None, kind):
            count = {"ee": m, "zeta": 3 * m}.get(s["scope"], 1)
            idx = "e" if s["scope"] == "ee" else "m"
            names += [_fmt(s["name"], **{idx: x}) for x in range(1, count + 1)] \
                if s["scope"] in ("ee", "zeta") else [s["name"]]
        i += 1
    return names


def csv_columns(fleet):
    """Columns of a closed-loop CSV (`comanip_fleet::csv_header`): `time`, then every
    signal that the plant or the controller outputs."""
    return ["time"] + signal_names(
        fleet, lambda s: s["plant"] == "output" or s["controller"] == "output")
