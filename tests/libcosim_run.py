"""Second importer: OSP libcosim (libcosimpy) runs controller.fmu ↔ plant.fmu,
connected by name with libcosim's own connections. Run in a subprocess by
test_fmu_libcosim.py and test_fmu_ssp.py (a bad FMU can crash the process).

usage: python libcosim_run.py CONTROLLER.fmu PLANT.fmu STEP DURATION OUT.csv
       python libcosim_run.py --ssp CLOSED-LOOP.ssp STEP DURATION OUT.csv
The first form adds both FMUs and connects them here, by name; the second loads the
system (components, connections, fixed-step algorithm and its step) from the SSP
(STEP then only labels the time column; the printed clock shows the step used).
Writes, after every step k = 1..n, the controller's formation.error[*] and V.
"""
import sys

from libcosimpy.CosimExecution import CosimExecution
from libcosimpy.CosimObserver import CosimObserver
from libcosimpy.CosimSlave import CosimLocalSlave


def variables(ex, i):
    return {v.name.decode(): (v.reference, v.causality) for v in ex.slave_variables(i)}


def by_hand(ctrl_fmu, plant_fmu, step):
    """Execution, controller index and connection count of the by-name loop."""
    ns = int(round(step * 1e9))
    ex = CosimExecution.from_step_size(step_size=ns)
    c = ex.add_local_slave(CosimLocalSlave(fmu_path=ctrl_fmu, instance_name="controller"))
    p = ex.add_local_slave(CosimLocalSlave(fmu_path=plant_fmu, instance_name="plant"))
    cv, pv = variables(ex, c), variables(ex, p)
    n_conn = 0
    # causality enum: 0 input, 1 parameter, 2 output, ... (libcosim's order)
    for name, (ref, _) in cv.items():
        if name in pv:
            pref = pv[name][0]
            if name.startswith("ee["):
                continue  # outputs on both sides
            if cv[name][1] == pv[name][1]:
                continue
            # decide direction by the names: commands flow controller → plant
            if any(name.endswith(s) for s in (".u", ".omega", ".u_lat", ".delta")) or ".dq[" in name:
                ex.connect_real_variables(c, ref, p, pref)
            else:
                ex.connect_real_variables(p, pref, c, ref)
            n_conn += 1
    return ex, c, n_conn


def record(ex, c, step, duration, out):
    cv = variables(ex, c)
    obs = CosimObserver.create_last_value()
    ex.add_observer(obs)
    rec = [n for n in cv if n.startswith("formation.error[")] + ["formation.V"]
    refs = [cv[n][0] for n in rec]
    n = int(round(duration / step))
    with open(out, "w") as f:
        f.write(",".join(["time"] + rec) + "\n")
        for k in range(1, n + 1):
            ok = ex.step()
            if ok is False:
                raise SystemExit(f"libcosim step {k} failed")
            vals = obs.last_real_values(c, refs)
            f.write(",".join([repr(k * step)] + [repr(v) for v in vals]) + "\n")
    return n


def main():
    if sys.argv[1] == "--ssp":
        ssp, step, duration, out = sys.argv[2:6]
        ex = CosimExecution.from_ssp_file(ssp)
        c = ex.slave_index_from_instance_name("controller")
        n_conn = "from the SSP"
    else:
        ctrl_fmu, plant_fmu, step, duration, out = sys.argv[1:6]
        ex, c, n_conn = by_hand(ctrl_fmu, plant_fmu, float(step))
    n = record(ex, c, float(step), float(duration), out)
    print(f"connections: {n_conn}, steps: {n}, clock: {ex.status().current_time} ns")


if __name__ == "__main__":
    main()
