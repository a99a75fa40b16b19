"""Side-by-side comparisons and the benchmark tables of docs/BENCHMARKS.md.

    python bench/python/report.py [--write]     (run by `cargo xtask bench` after
                                                 `cargo bench -p comanip-bench`)

Reads criterion's results (target/criterion/**/new/estimates.json), times
- the numpy reference step (tests/numpy_ref.py) on the reference fleets,
- Pinocchio (if `pin` imports: tests/requirements-bench.txt) on tests/arm4.urdf from
  Python, and from C++ (bench/cpp/pin_fk.cpp, built with g++ against the wheel's
  headers and libraries when they are usable), cross-checking the core's Jacobian
  (target/release/arm_jacobian) against Pinocchio's,
- the fmpy closed loop (controller.fmu + plant.fmu of paper-4) with timers around
  every FMU call, versus the native loop,
and prints (or, with --write, puts between the bench markers of docs/BENCHMARKS.md)
the tables. Medians with the median absolute deviation as the spread.
"""
import json
import os
import pathlib
import platform
import statistics
import subprocess
import sys
import tempfile
import time

import numpy as np

ROOT = pathlib.Path(__file__).resolve().parents[2]
sys.path.insert(0, str(ROOT / "tests"))
import numpy_ref  # noqa: E402

CRIT = ROOT / "target" / "criterion"
DOC = ROOT / "docs" / "BENCHMARKS.md"
BEGIN, END = "<!-- bench:begin -->", "<!-- bench:end -->"


def crit(bid):
    """(median ns, MAD ns) of a criterion benchmark id like 'step/f64-robust/4'."""
    p = CRIT / bid / "new" / "estimates.json"
    if not p.is_file():
        a, _, b = bid.rpartition("/")
        p = CRIT / a.rpartition("/")[0] / (a.rpartition("/")[2] + "_" + b) / "new" / "estimates.json"
    if not p.is_file():
        return None
    d = json.loads(p.read_text())
    return d["median"]["point_estimate"], d["median_abs_dev"]["point_estimate"]


def fmt_ns(v):
    if v is None:
        return "—"
    m, s = v
    if m >= 1e6:
        return f"{m / 1e6:.3g} ms ± {s / 1e6:.2g}"
    if m >= 1e3:
        return f"{m / 1e3:.3g} µs ± {s / 1e3:.2g}"
    return f"{m:.3g} ns ± {s:.2g}"


def timeit(f, repeat=25, number=None):
    """(median ns, MAD ns) per call."""
    if number is None:
        t0 = time.perf_counter()
        f()
        one = max(time.perf_counter() - t0, 1e-7)
        number = max(1, int(0.02 / one))
    per = []
    for _ in range(repeat):
        t0 = time.perf_counter()
        for _ in range(number):
            f()
        per.append((time.perf_counter() - t0) / number * 1e9)
    med = statistics.median(per)
    return med, statistics.median([abs(x - med) for x in per])


def numpy_times():
    out = {}
    for name in ["paper-2", "paper-3", "paper-4", "dual-arm"]:
        fleet = numpy_ref.Fleet.from_toml((ROOT / "examples/fleets" / f"{name}.toml").read_text())
        st = fleet.initial_states()
        out[name] = timeit(lambda: numpy_ref.step(fleet, 1.0, st))
    return out


def core_arm(qs):
    exe = ROOT / "target" / "release" / "arm_jacobian"
    if not exe.is_file():
        return None
    r = subprocess.run([str(exe)] + [repr(float(x)) for q in qs for x in q],
                       capture_output=True, text=True, check=True)
    rows = [list(map(float, line.split())) for line in r.stdout.splitlines()]
    return [(np.array(v[:3]), np.array(v[3:]).reshape(3, 4)) for v in rows]


def pinocchio_part():
    try:
        import pinocchio as pin
    except ImportError as e:
        return {"error": f"pinocchio not importable ({e}); pip install -r tests/requirements-bench.txt"}
    res = {"version": pin.__version__}
    model = pin.buildModelFromUrdf(str(ROOT / "tests" / "arm4.urdf"))
    data = model.createData()
    fid = model.getFrameId("ee")
    rng = np.random.default_rng(0)
    qs = rng.uniform(-1.5, 1.5, size=(200, 4))

    def fkj(q):
        pin.forwardKinematics(model, data, q)
        pin.updateFramePlacement(model, data, fid)
        return data.oMf[fid].translation.copy(), pin.computeFrameJacobian(
            model, data, q, fid, pin.LOCAL_WORLD_ALIGNED)[:3]
    core = core_arm(qs)
    if core is not None:
        errs = [max(np.max(np.abs(h - fkj(q)[0])), np.max(np.abs(J - fkj(q)[1])))
                for q, (h, J) in zip(qs, core)]
        res["max_abs_diff_vs_core"] = float(max(errs))
    q0 = np.array([0.1, 0.6, -0.9, 0.3])
    res["python_ns"] = timeit(lambda: fkj(q0))
    # C++ (no binding overhead), if the wheel's headers and libraries work with g++.
    prefix = pathlib.Path(pin.__file__).resolve()
    while prefix.name != "site-packages" and prefix != prefix.parent:
        prefix = prefix.parent
    cm = prefix / "cmeel.prefix"
    exe = ROOT / "target" / "pin_fk"
    src = ROOT / "bench" / "cpp" / "pin_fk.cpp"
    if not exe.is_file() or exe.stat().st_mtime < src.stat().st_mtime:
        cmd = ["g++", "-O3", "-DNDEBUG", "-std=c++17", "-DBOOST_MPL_CFG_NO_PREPROCESSED_HEADERS",
               "-DBOOST_MPL_LIMIT_LIST_SIZE=30", "-DBOOST_MPL_LIMIT_VECTOR_SIZE=30",
               f"-I{cm}/include", f"-I{cm}/include/eigen3", str(src), "-o", str(exe),
               f"-L{cm}/lib", "-lpinocchio_default", f"-Wl,-rpath,{cm}/lib"]
        r = subprocess.run(cmd, capture_output=True, text=True)
        if r.returncode != 0:
            res["cpp_error"] = r.stderr[-500:]
            return res
    r = subprocess.run([str(exe)], capture_output=True, text=True, check=True)
    lines = r.stdout.split("\n")
    med, lo, hi = map(float, lines[0].split()[1:])
    res["cpp_ns"] = (med, (hi - lo) / 2)
    res["cpp_range_ns"] = (lo, hi)
    h = np.array(list(map(float, lines[1].split()[1:])))
    J = np.array([list(map(float, lines[i].split()[1:])) for i in (2, 3, 4)])
    hp, Jp = fkj(q0)
    res["cpp_model_vs_urdf"] = float(max(np.max(np.abs(h - hp)), np.max(np.abs(J - Jp))))
    return res


def fmpy_loop(duration=10.0):
    """paper-4 closed loop in fmpy with timers around each FMU call."""
    import conftest
    d = pathlib.Path(os.environ.get("COMANIP_FMU_DIR", ROOT / "target" / "fmu-test")) / "paper-4"
    if not (d / "controller.fmu").is_file():
        return {"error": f"{d}/controller.fmu missing (cargo xtask test fmu packages it)"}
    tmp = tempfile.mkdtemp()
    ctrl, plant = conftest.Unit(d / "controller.fmu", tmp), conftest.Unit(d / "plant.fmu", tmp)
    spent = {}
    orig = {}
    from fmpy.fmi2 import FMU2Slave
    for meth in ["setReal", "getReal", "doStep"]:
        orig[meth] = getattr(FMU2Slave, meth)

        def wrapped(self, *a, _m=meth, **k):
            t0 = time.perf_counter()
            try:
                return orig[_m](self, *a, **k)
            finally:
                key = (self.instanceName, _m)
                spent[key] = spent.get(key, 0.0) + time.perf_counter() - t0
        setattr(FMU2Slave, meth, wrapped)
    try:
        t0 = time.perf_counter()
        conftest.closed_loop(ctrl, plant, duration, record=[])
        total = time.perf_counter() - t0
    finally:
        for meth, f in orig.items():
            setattr(FMU2Slave, meth, f)
    n = int(round(duration / conftest.STEP))
    return {"duration": duration, "periods": n, "total_s": total,
            "calls": {f"{a}.{b}": v for (a, b), v in spent.items()}}


def ratios(rounds=200):
    exe = ROOT / "target" / "release" / "ratios"
    if not exe.is_file():
        return None
    r = subprocess.run([str(exe), str(rounds)], capture_output=True, text=True, check=True)
    return [json.loads(line) for line in r.stdout.splitlines() if line.startswith("{")]


def table(rows, head):
    out = ["| " + " | ".join(head) + " |", "|" + "---|" * len(head)]
    out += ["| " + " | ".join(map(str, r)) + " |" for r in rows]
    return "\n".join(out)


def machine():
    model = "unknown"
    try:
        for line in subprocess.run(["lscpu"], capture_output=True, text=True).stdout.splitlines():
            if line.startswith("Model name"):
                model = line.split(":", 1)[1].strip()
    except OSError:
        pass
    return f"{model}, {os.cpu_count()} cores, {platform.system()} {platform.release()}; load average {os.getloadavg()[0]:.1f} when the report was made"


def render(np_t, pin_r, loop_r, rat=None):
    """The benchmark report (Markdown): every section in turn."""
    L = [f"Machine: {machine()}. Commands: `cargo bench -p comanip-bench` "
         "(criterion, 60 samples × 3 s unless noted), then `python bench/python/report.py --write` "
         "(both run by `cargo xtask bench`). Figures: median ± median absolute deviation."]
    L += kinematics_section(pin_r)
    L += formation_section()
    L += step_section()
    L += reference_section(np_t)
    L += plant_loop_section()
    L += wrappers_section()
    if rat:
        L += interleaved_section(rat)
    L += fmpy_section(loop_r)
    L += primitives_section()
    return "\n".join(L) + "\n"


def kinematics_section(pin_r):
    """FK + Jacobian: the core versus Pinocchio (C++ and Python), and the cross-check."""
    L = ["\n#### Robot layer: FK + Jacobian of one mobile manipulator\n"]
    k64, k32 = crit("kin/fk_jac/f64"), crit("kin/fk_jac/f32")
    rows = [["core f64 (`arm_kinematics` + `jacobian`, omni platform: 3 + 4 columns)", fmt_ns(k64), ""],
            ["core f32", fmt_ns(k32), ""]]
    if "cpp_ns" in pin_r:
        rows.append([f"Pinocchio {pin_r['version']} C++ (arm only: FK + frame placement + frame Jacobian)",
                     fmt_ns(pin_r["cpp_ns"]),
                     f"core is {pin_r['cpp_ns'][0] / k64[0]:.1f}× faster" if k64 else ""])
    if "python_ns" in pin_r:
        rows.append([f"Pinocchio {pin_r['version']} from Python (binding overhead included)",
                     fmt_ns(pin_r["python_ns"]),
                     f"{pin_r['python_ns'][0] / k64[0]:.0f}×" if k64 else ""])
    L.append(table(rows, ["what", "time", "ratio"]))
    if "max_abs_diff_vs_core" in pin_r:
        L.append(f"\nCross-check: core's h and joint Jacobian equal Pinocchio's (URDF `tests/arm4.urdf`) "
                 f"to {pin_r['max_abs_diff_vs_core']:.1e} over 200 random q; the C++ model equals the URDF "
                 f"model to {pin_r.get('cpp_model_vs_urdf', float('nan')):.1e}.")
    if "error" in pin_r:
        L.append(f"\nPinocchio: {pin_r['error']}")
    return L


def formation_section():
    """Formation map forward, inverse and J_F⁻¹ apply for M = 2, 4, 8, 16."""
    rows = [[m, fmt_ns(crit(f"formation/forward/{m}")), fmt_ns(crit(f"formation/inverse/{m}")),
             fmt_ns(crit(f"formation/jf_inv_apply/{m}"))] for m in (2, 4, 8, 16)]
    return ["\n#### Formation layer (f64)\n",
            table(rows, ["M", "forward ζ = f(h)", "inverse h = f⁻¹(ζ)", "J_F⁻¹ ζ̇ (O(M) apply)"])]


def step_section():
    """One controller step of the generated fleets, per scalar and mode."""
    rows = []
    for m in (2, 4, 8, 16):
        r = [m]
        for v in ("f64-paper", "f64-robust", "f32-paper", "f32-robust", "f64-robust-dual"):
            c = crit(f"step/{v}/{m}")
            r.append(fmt_ns(c) + (f" ({c[0] / m / 1e3:.2f} µs/EE)" if c and v == "f64-robust" else ""))
        rows.append(r)
    return ["\n#### One controller step (all layers), generated fleets\n",
            table(rows, ["M", "f64 paper", "f64 robust", "f32 paper", "f32 robust",
                         "f64 robust, dual-arm robots"])]


def reference_section(np_t):
    """The core step of the reference fleets versus the numpy reference step."""
    rows = []
    for name in ["paper-2", "paper-3", "paper-4", "dual-arm"]:
        c = crit(f"step-ref/{name}")
        n = np_t.get(name)
        rows.append([name, fmt_ns(c), fmt_ns(n), f"{n[0] / c[0]:.0f}×" if c and n else "—"])
    return ["\n#### Reference fleets: core versus the numpy reference (f64, robust mode)\n",
            table(rows, ["fleet", "core step", "numpy step (tests/numpy_ref.py)", "core faster by"])]


def plant_loop_section():
    """Plant RK4 step and 100 native closed-loop periods for M = 2, 4, 8, 16."""
    rows = []
    for m in (2, 4, 8, 16):
        p, lp = crit(f"plant/rk4/{m}"), crit(f"loop/native/{m}")
        rows.append([m, fmt_ns(p), fmt_ns(lp), f"{1e9 / lp[0]:.0f}" if lp else "—"])
    return ["\n#### Plant RK4 step and native closed loop\n",
            table(rows, ["M", "plant RK4 step (10 ms)", "100 periods (1 s simulated)",
                         "simulated s per wall s"])]


def wrappers_section():
    """Criterion times of the direct step, the C API and the controller FMU, with ratios."""
    rows = []
    for name in ["paper-2", "paper-4", "gen-16"]:
        d, c, f, fa = (crit(f"wrap/{w}/{name}") for w in ("direct", "capi", "fmu", "fmu-all"))
        d32, c32 = crit(f"wrap/direct-f32/{name}"), crit(f"wrap/capi-f32/{name}")
        ratio = (lambda a, b: f"{a[0] / b[0]:.3f}" if a and b else "—")
        rows.append([name, fmt_ns(d), fmt_ns(c), ratio(c, d), fmt_ns(d32), fmt_ns(c32), ratio(c32, d32),
                     fmt_ns(f), ratio(f, d), fmt_ns(fa), ratio(fa, d)])
    return ["\n#### Wrappers: the same step through the C API and the controller FMU\n",
            table(rows, ["fleet", "core f64", "C API f64", "ratio", "core f32", "C API f32", "ratio",
                         "FMU set+get cmds+doStep", "ratio", "FMU, all outputs", "ratio"])]


def interleaved_section(rat):
    """The interleaved ratios of `target/release/ratios` (one row per fleet of `rat`)."""
    q = lambda v: f"{v[1]:.3f} [{v[0]:.2f}–{v[2]:.2f}]"
    rows = [[d["fleet"], d["m"], f"{d['direct_ns'][1] / 1e3:.2f} µs", q(d["capi_ratio"]),
             q(d["capi_f32_ratio"]), q(d["fmu_ratio"]), q(d["fmu_all_ratio"]),
             f"{d['capi_copies_ns']:.0f} ns",
             f"{d['fmu_set_ns']:.0f} ns / {d['n_inputs']}", f"{d['fmu_get_cached_ns']:.0f} ns / {d['n_cmd_outputs']}",
             f"{d['fmu_dostep_ns']:.0f} ns"] for d in rat]
    return ["\nInterleaved (`target/release/ratios`: batches of 400 calls of each path in turn, "
            "ratio per round; median [quartiles] over 200 rounds — the figures to quote, since "
            "slow load changes cancel):\n",
            table(rows, ["fleet", "M", "core f64 step", "C API / core (f64)", "C API / core (f32)",
                         "FMU period / core", "FMU all outputs / core",
                         "C API's per-step copies (config 6.2 KB + zeroed arrays)",
                         "fmi2SetReal / inputs", "cached fmi2GetReal / commands", "fmi2DoStep"])]


def fmpy_section(loop_r):
    """Where the time of the fmpy closed loop goes (per FMU call), versus the native loop."""
    L = ["\n#### Closed loop in fmpy versus native (paper-4)\n"]
    if "error" in loop_r:
        L.append(loop_r["error"])
        return L
    tot = loop_r["total_s"]
    calls = loop_r["calls"]
    in_fmu = sum(calls.values())
    nat = crit("loop/native-ref/paper-4")
    per = tot / loop_r["periods"]
    rows = [["total, per period", f"{per * 1e6:.0f} µs", "100 %"]]
    for k in sorted(calls):
        rows.append([f"fmpy `{k}` (Python wrapper + ctypes + FMU)",
                     f"{calls[k] / loop_r['periods'] * 1e6:.1f} µs", f"{100 * calls[k] / tot:.0f} %"])
    rows.append(["Python master (conftest.closed_loop) outside FMU calls",
                 f"{(tot - in_fmu) / loop_r['periods'] * 1e6:.1f} µs", f"{100 * (tot - in_fmu) / tot:.0f} %"])
    if nat:
        rows.append(["native loop (controller + plant), per period", f"{nat[0] / 100 / 1e3:.1f} µs",
                     f"fmpy is {per / (nat[0] / 100 / 1e9):.0f}× slower"])
    L.append(table(rows, ["where", "time", "share"]))
    L.append(f"\n{loop_r['duration']:.0f} s simulated in {tot:.2f} s wall: "
             f"{loop_r['duration'] / tot:.0f} simulated s per wall s in fmpy"
             + (f" versus {1e9 / nat[0]:.0f} natively." if nat else "."))
    return L


def primitives_section():
    """Scalar primitives (multiply-add throughput, transcendental functions)."""
    rows = [["4 independent multiply-add chains, 1000 rounds (8000 flops)", fmt_ns(crit("prim/madd8x1000"))]]
    for p in ("sin_cos", "atan2", "tanh", "hypot"):
        rows.append([f"64 × `{p}`", fmt_ns(crit(f"prim/{p}"))])
    return ["\n#### Scalar primitives (f64, for the FLOP limit)\n", table(rows, ["what", "time"])]


def main():
    np_t = numpy_times()
    pin_r = pinocchio_part()
    loop_r = fmpy_loop()
    rat = ratios()
    text = render(np_t, pin_r, loop_r, rat)
    (ROOT / "target").mkdir(exist_ok=True)
    (ROOT / "target" / "bench-report.json").write_text(json.dumps(
        {"numpy": np_t, "pinocchio": pin_r, "fmpy_loop": loop_r, "ratios": rat}, indent=1,
        default=str))
    if "--write" in sys.argv:
        doc = DOC.read_text() if DOC.is_file() else "# Benchmarks\n"
        if BEGIN in doc and END in doc:
            a, rest = doc.split(BEGIN, 1)
            _, b = rest.split(END, 1)
            doc = a + BEGIN + "\n" + text + END + b
        else:
            doc = doc.rstrip() + "\n\n" + BEGIN + "\n" + text + END + "\n"
        DOC.write_text(doc)
        print(f"wrote {DOC}")
    print(text)


if __name__ == "__main__":
    main()
