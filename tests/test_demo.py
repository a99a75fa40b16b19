"""The demo pipeline on the shortest fleet run: FMU closed loop → CSV →
figures, GIF and summary.md, with every number of the summary recomputed here from
the CSV, independently of comanip_plots.summary.

`cargo xtask demo` runs exactly this entry point (`python -m comanip_plots.demo`)
per fleet; here with `--duration 40` on paper-2 (the smallest fleet) to stay short.
"""
import math
import os
import pathlib
import re
import subprocess
import sys
import tomllib

import numpy as np
import pytest
from PIL import Image

from conftest import ROOT, fmu_path, read_csv

FLEET = "paper-2"
DURATION = 40.0
FRAMES = 20
# matplotlib figsize (in) × dpi (100) of each figure; the GIF at 6 × 4.5 in, dpi 60
PNG_PIXELS = {
    "stroboscopic.png": (900, 700),
    "position_errors.png": (800, 600),
    "shape_errors.png": (800, 800),
    "commands.png": (800, 800),
}
GIF_PIXELS = (360, 270)


def _py(*args, cwd=ROOT):
    env = dict(os.environ, PYTHONPATH=str(ROOT / "python"), MPLBACKEND="Agg")
    subprocess.run([sys.executable, *args], cwd=cwd, env=env, check=True,
                   capture_output=True, text=True)


@pytest.fixture(scope="module")
def run(tmp_path_factory):
    ctrl = fmu_path(FLEET, "controller")
    out = tmp_path_factory.mktemp("demo") / FLEET
    fleet = ROOT / "examples" / "fleets" / f"{FLEET}.toml"
    _py("-m", "comanip_plots.demo", "--fleet", str(fleet), "--fmus", str(ctrl.parent),
        "--out", str(out), "--duration", str(DURATION), "--gif", "--frames", str(FRAMES))
    with open(fleet, "rb") as f:
        cfg = tomllib.load(f)
    return out, cfg, read_csv(out / "trajectory.csv")


def test_every_file_is_written(run):
    out, _, _ = run
    for name in ["trajectory.csv", "summary.md", "animation.gif", *PNG_PIXELS]:
        p = out / name
        assert p.is_file(), name
        assert p.stat().st_size > 10_000 or name == "summary.md", (name, p.stat().st_size)
    assert (out / "summary.md").stat().st_size > 500


def test_csv_rows_columns_and_values(run):
    out, cfg, c = run
    step = cfg["simulation"]["step"]
    n = int(round(DURATION / step)) + 1
    assert len(c["time"]) == n
    np.testing.assert_allclose(c["time"], np.arange(n) * step, atol=1e-9)
    robots = cfg["robot"]
    M = sum(len(r["arm"]) for r in robots)
    expect = ["time"]
    for i, r in enumerate(robots, 1):
        expect += [f"robot[{i}].{v}" for v in ("x", "y", "psi", "u", "omega", "status")]
        expect += [f"robot[{i}].u_lat"] if r["platform"] == "omnidirectional" else []
        expect += [f"robot[{i}].delta"] if r["platform"] == "car-like" else []
        for j in range(1, len(r["arm"]) + 1):
            expect += [f"robot[{i}].arm[{j}].{v}[{k}]" for v in ("q", "dq") for k in range(1, 5)]
    expect += [f"ee[{e}].{v}" for e in range(1, M + 1) for v in "xyz"]
    expect += [f"formation.{v}[{m}]" for v in ("zeta", "zeta_d", "error")
               for m in range(1, 3 * M + 1)] + ["formation.V", "status"]
    assert sorted(c) == sorted(expect)
    for k, v in c.items():
        assert np.all(np.isfinite(v)), k
    # starts where the fleet file says, and is the loop of the FMUs (= the native loop)
    for i, r in enumerate(robots, 1):
        np.testing.assert_allclose([c[f"robot[{i}].{v}"][0] for v in ("x", "y", "psi")], r["pose"])
    native = read_csv(fmu_path(FLEET, "controller").parent / "native.csv")
    k = min(len(native["time"]), n)
    for name in expect[1:]:
        np.testing.assert_allclose(c[name][:k], native[name][:k], atol=1e-9, err_msg=name)
    # the end-effector columns are the forward kinematics of the state (DESIGN §2)
    e = 0
    for i, r in enumerate(robots, 1):
        x, y, psi = (c[f"robot[{i}].{v}"] for v in ("x", "y", "psi"))
        for j, arm in enumerate(r["arm"], 1):
            e += 1
            q1, q2, q3, q4 = (c[f"robot[{i}].arm[{j}].q[{m}]"] for m in range(1, 5))
            l1, l2, l3, l4 = arm["links"]
            mx, my = arm["mount"]
            rr = l2 * np.cos(q2) + l3 * np.cos(q2 + q3) + l4 * np.cos(q2 + q3 + q4)
            za = l1 + l2 * np.sin(q2) + l3 * np.sin(q2 + q3) + l4 * np.sin(q2 + q3 + q4)
            hx = x + mx * np.cos(psi) - my * np.sin(psi) + rr * np.cos(psi + q1)
            hy = y + mx * np.sin(psi) + my * np.cos(psi) + rr * np.sin(psi + q1)
            np.testing.assert_allclose(c[f"ee[{e}].x"], hx, atol=1e-9)
            np.testing.assert_allclose(c[f"ee[{e}].y"], hy, atol=1e-9)
            np.testing.assert_allclose(c[f"ee[{e}].z"], r["height"] + za, atol=1e-9)


def test_images_decode_with_expected_size(run):
    out, _, _ = run
    for name, size in PNG_PIXELS.items():
        with Image.open(out / name) as im:
            assert im.format == "PNG"
            assert im.size == size, name
            px = np.asarray(im.convert("RGB"), dtype=float)
        # non-trivial: drawn content, many colours, not a blank canvas
        assert px.std() > 10, name
        assert len(np.unique(px.reshape(-1, 3), axis=0)) > 100, name
    with Image.open(out / "animation.gif") as im:
        assert im.format == "GIF"
        assert im.size == GIF_PIXELS
        assert im.n_frames == FRAMES
        im.seek(0)
        first = np.asarray(im.convert("RGB"), dtype=float)
        im.seek(im.n_frames - 1)
        last = np.asarray(im.convert("RGB"), dtype=float)
    assert np.abs(first - last).mean() > 1.0  # the fleet moves


def _table(md, header_start):
    lines = md.splitlines()
    i = next(k for k, l in enumerate(lines) if l.startswith(header_start))
    rows = []
    for l in lines[i + 2:]:
        if not l.startswith("|"):
            break
        rows.append([x.strip() for x in l.strip().strip("|").split("|")])
    return rows


def _num(cell):
    return None if cell in ("n/a", "not reached") else float(cell)


def _close(cell, value, what):
    if value is None:
        assert cell in ("n/a", "not reached", "—"), (what, cell)
        return
    # 4 significant digits are printed
    assert float(cell) == pytest.approx(value, rel=6e-4, abs=1e-300), (what, cell, value)


def _settle(t, err, tol):
    bad = [k for k in range(len(t)) if np.max(np.abs(err[k])) >= tol]
    if not bad:
        return t[0]
    return None if bad[-1] == len(t) - 1 else t[bad[-1] + 1]


def test_summary_numbers_equal_the_csv(run):
    out, cfg, c = run
    md = (out / "summary.md").read_text()
    t = c["time"]
    M = sum(len(r["arm"]) for r in cfg["robot"])
    nz = 3 * M
    err = np.column_stack([c[f"formation.error[{m}]"] for m in range(1, nz + 1)])
    length = [m for m in range(nz) if m < 3 or (m - 3) % 3 == 0]
    angle = [m for m in range(nz) if m not in length]
    late = t >= 30.0 - 1e-9
    assert late.any()
    pn = np.linalg.norm(err[:, :3], axis=1)

    (head,) = _table(md, "| fleet |")
    assert head[:3] == [cfg["name"], str(len(cfg["robot"])), str(M)]
    dq = {i: np.column_stack([c[k] for k in c if k.startswith(f"robot[{i}].arm[") and ".dq[" in k])
          for i in range(1, len(cfg["robot"]) + 1)}
    expect = [
        pn[-1], pn[late].max(),
        np.abs(err[-1, length]).max(), np.abs(err[late][:, length]).max(),
        np.abs(err[-1, angle]).max(), np.abs(err[late][:, angle]).max(),
    ]
    for cell, v, what in zip(head[3:9], expect, ["final P", "worst P", "final len", "worst len",
                                                 "final ang", "worst ang"]):
        _close(cell, v, what)
    t_len = _settle(t, err[:, length], 0.01)
    t_ang = _settle(t, err[:, angle], 0.01)
    for cell, v in ((head[9], t_len), (head[10], t_ang)):
        assert (cell == "not reached") if v is None else abs(float(cell) - v) < 1e-6, (cell, v)
    assert t_len is not None and t_len < 30.0  # the paper-2 formation converges to 1 cm
    n_r = len(cfg["robot"])
    _close(head[11], max(np.abs(c[f"robot[{i}].u"]).max() for i in range(1, n_r + 1)), "peak u")
    _close(head[12], max(np.abs(c[f"robot[{i}].omega"]).max() for i in range(1, n_r + 1)), "peak ω")
    _close(head[13], max(np.abs(dq[i]).max() for i in dq), "peak dq")

    comps = _table(md, "| m | component |")
    assert len(comps) == nz
    for row in comps:
        m = int(row[0])
        assert row[2] == ("m" if m - 1 in length else "rad")
        x = err[:, m - 1]
        _close(row[3], x[0], f"initial {m}")
        _close(row[4], x[-1], f"final {m}")
        _close(row[5], np.abs(x[late]).max(), f"worst {m}")

    peaks = _table(md, "| robot | platform |")
    assert len(peaks) == n_r
    for row, r in zip(peaks, cfg["robot"]):
        i = int(row[0])
        assert row[1] == r["platform"]
        for cell, key in zip(row[2:7], ("u", "u_lat", "omega", "delta", None)):
            if key is None:
                v = dq[i]
            elif f"robot[{i}].{key}" in c:
                v = c[f"robot[{i}].{key}"]
            else:
                assert cell == "—", (i, key, cell)
                continue
            whole, after = cell.split(" / ")
            _close(whole, np.abs(v).max(), f"peak {key} {i}")
            _close(after, np.abs(v[late]).max(), f"peak {key} {i} after 30 s")
    v_cell = re.search(r"Final V = ½ ζ̃ᵀζ̃ = (\S+)\.", md).group(1)
    _close(v_cell, c["formation.V"][-1], "V")
    assert math.isclose(c["formation.V"][-1], 0.5 * float(err[-1] @ err[-1]), rel_tol=1e-6,
                        abs_tol=1e-15)


def test_replot_from_the_csv_alone(run, tmp_path):
    """`python -m comanip_plots CSV --fleet TOML --out DIR`: same summary, same figures."""
    out, _, _ = run
    fleet = ROOT / "examples" / "fleets" / f"{FLEET}.toml"
    _py("-m", "comanip_plots", str(out / "trajectory.csv"), "--fleet", str(fleet),
        "--out", str(tmp_path))
    assert (tmp_path / "summary.md").read_text() == (out / "summary.md").read_text()
    for name, size in PNG_PIXELS.items():
        with Image.open(tmp_path / name) as im:
            assert im.size == size


def test_limits_figure_and_ratios(tmp_path):
    """The limits fleet's native run (target/fmu-test/limits/native.csv) plotted with
    its limits: every ratio ≤ 1 (an independent check of the limits from the CSV), and
    the figure written."""
    from conftest import FMU_DIR
    from comanip_plots import data as D
    from comanip_plots import figures as F
    from comanip_plots.fleet import load

    fleet = load(ROOT / "examples" / "fleets" / "limits.toml")
    cols = D.read_csv(FMU_DIR / "limits" / "native.csv")
    assert F.has_limits(fleet) and not F.has_limits(load(ROOT / "examples" / "fleets" / "paper-2.toml"))
    r = F.limit_ratios(fleet, cols)
    assert r["range"] and r["velocity"] and r["change"]
    for kind, ratios in r.items():
        for name, v in ratios.items():
            assert np.max(v) <= 1 + 1e-9, (kind, name, float(np.max(v)))
    assert max(float(np.max(v)) for v in r["change"].values()) > 0.999, "a change limit binds"
    F.limits(fleet, cols, tmp_path / "limits.png")
    assert (tmp_path / "limits.png").stat().st_size > 10_000


def test_decentralized_run_next_to_the_centralized(run):
    """`cargo xtask demo`'s decentralized run (python -m comanip_plots.decentral_report
    demo) beside the centralized one: its CSV, figures and comparison figure, and from
    the CSV alone: every robot's reference age is the time since the stamp of the
    sequence number it received (stamps every 5 steps, delivered no earlier than
    stamp + delay), flag 64 is set exactly when that age exceeds the timeout, and the
    formation converges."""
    out, cfg, _ = run
    fleet = ROOT / "examples" / "fleets" / f"{FLEET}.toml"
    delay, loss = 0.05, 0.1
    _py("-m", "comanip_plots.decentral_report", "demo", "--fleet", str(fleet),
        "--fmus", str(fmu_path(FLEET, "coordinator").parent), "--out", str(out),
        "--delay", str(delay), "--loss", str(loss), "--duration", str(DURATION))
    d = out / "decentralized"
    for name in ["trajectory.csv", "summary.md", *PNG_PIXELS]:
        assert (d / name).is_file(), name
    with Image.open(out / "decentralized.png") as im:
        assert im.size == (800, 600)
    c = read_csv(d / "trajectory.csv")
    t = c["time"]
    step = cfg["simulation"]["step"]
    period = 5 * step
    timeout = cfg.get("control", {}).get("reference_timeout", 0.25)
    for i in range(1, len(cfg["robot"]) + 1):
        seq, age = c[f"robot[{i}].ref.seq"], c[f"robot[{i}].ref.age"]
        got = seq >= 1
        stamp = (seq - 1) * period
        assert np.all(stamp[got] + delay <= t[got] + 1e-9), i
        np.testing.assert_allclose(age[got], (t - stamp)[got], atol=1e-9, err_msg=str(i))
        assert np.all(np.isinf(age[~got]))
        stale = c[f"robot[{i}].status"].astype(int) & 64 > 0
        np.testing.assert_array_equal(stale, ~got | (t - stamp > timeout + 1e-9))
    lost, sent = c["network.lost"][-1], c["network.sent"][-1]
    assert sent == len(cfg["robot"]) * (int(round(DURATION / period)) + 1)
    assert 0 < lost < 0.3 * sent
    err = np.column_stack([c[k] for k in c if k.startswith("formation.error[")])
    assert np.abs(err[-1]).max() < 0.01
