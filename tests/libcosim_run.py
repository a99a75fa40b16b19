"""Second importer: OSP libcosim (libcosimpy) runs controller.fmu ↔ plant.fmu,
connected by name with libcosim's own connections. Run in a subprocess by
test_fmu_libcosim.py (a bad FMU can crash the process).

usage: python libcosim_run.py CONTROLLER.fmu PLANT.fmu STEP DURATION OUT.csv
Writes, after every step k = 1..n, the controller's formation.error[*] and V.
"""
import sys

from libcosimpy.CosimExecution import CosimExecution
from libcosimpy.CosimObserver import CosimObserver
from libcosimpy.CosimSlave import CosimLocalSlave


def main():
    ctrl_fmu, plant_fmu, step, duration, out = sys.argv[1:6]
    step, duration = float(step), float(duration)
    ns = int(round(step * 1e9))
    ex = CosimExecution.from_step_size(step_size=ns)
    c = ex.add_local_slave(CosimLocalSlave(fmu_path=ctrl_fmu, instance_name="controller"))
    p = ex.add_local_slave(CosimLocalSlave(fmu_path=plant_fmu, instance_name="plant"))

    def variables(i):
        return {v.name.decode(): (v.reference, v.causality) for v in ex.slave_variables(i)}

    cv, pv = variables(c), variables(p)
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
    print(f"connections: {n_conn}, steps: {n}")


if __name__ == "__main__":
    main()
