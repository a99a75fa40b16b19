"""Trajectory CSV I/O (columns named as the FMU variables, DESIGN §7)."""
import numpy as np


def read_csv(path):
    """dict column → np.array; a native CSV's `t` column is also available as `time`."""
    with open(path) as f:
        head = f.readline().strip().split(",")
    data = np.loadtxt(path, delimiter=",", skiprows=1, ndmin=2)
    cols = {h: data[:, i] for i, h in enumerate(head)}
    if "time" not in cols and "t" in cols:
        cols["time"] = cols["t"]
    return cols


def write_csv(path, header, columns):
    """columns: dict name → sequence, all of one length; written with 12 significant digits."""
    data = np.column_stack([np.asarray(columns[h], dtype=float) for h in header])
    np.savetxt(path, data, delimiter=",", header=",".join(header), comments="", fmt="%.12g")


def robot_ids(cols):
    ids = set()
    for k in cols:
        if k.startswith("robot[") and k.endswith("].x"):
            ids.add(int(k[6:k.index("]")]))
    return sorted(ids)


def n_zeta(cols):
    m = 0
    while f"formation.error[{m + 1}]" in cols:
        m += 1
    return m


def n_ee(cols):
    e = 0
    while f"ee[{e + 1}].x" in cols:
        e += 1
    return e


def arms_of(cols, i):
    j = 0
    while f"robot[{i}].arm[{j + 1}].q[1]" in cols:
        j += 1
    return j
