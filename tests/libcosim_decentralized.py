"""libcosim runs the decentralized FMUs multi-rate (a test helper, run in a subprocess by
test_fmu_decentralized.py): an OspSystemStructure.xml with the coordinator's stepSize five
times the base step (libcosim's per-simulator decimation), every connection by name
(network inputs `sent.<name>`), network delay 50 ms and loss 10 %.

usage: python libcosim_decentralized.py FMU_DIR STEPS OUT_DIR
Prints the worst length component of the coordinator's formation.error over the last
2000 steps (sampled every 100) and the final clock.
"""
import pathlib
import sys


from fmpy import read_model_description
d = pathlib.Path(sys.argv[1])
out = pathlib.Path(sys.argv[3]) / "OspSystemStructure.xml"
names = ['coordinator','plant','network'] + sorted(p.stem for p in d.glob('robot-*.fmu'))
md = {n: read_model_description(str(d / f'{n}.fmu')) for n in names}
outs = {n: {v.name for v in m.modelVariables if v.causality == 'output'} for n, m in md.items()}
ins = {n: [v.name for v in m.modelVariables if v.causality == 'input'] for n, m in md.items()}
conns = []
for to in names:
    for i in ins[to]:
        src = i.removeprefix('sent.')
        frm = [n for n in names if n != to and src in outs[n]]
        if to != 'network' and 'network' in frm:
            frm = ['network']
        assert len(frm) == 1, (to, i, frm)
        conns.append((frm[0], src, to, i))
x = ['<?xml version="1.0" encoding="utf-8"?>',
     '<OspSystemStructure xmlns="http://opensimulationplatform.com/MSMI/OSPSystemStructure" version="0.1">',
     '<StartTime>0.0</StartTime><BaseStepSize>0.01</BaseStepSize><Algorithm>fixedStep</Algorithm><Simulators>']
for n in names:
    step = ' stepSize="0.05"' if n == 'coordinator' else ''
    iv = ''
    if n == 'network':
        iv = '<InitialValues><InitialValue variable="network.delay"><Real value="0.05"/></InitialValue><InitialValue variable="network.loss"><Real value="0.1"/></InitialValue></InitialValues>'
    x.append(f'<Simulator name="{n}" source="{d / (n + ".fmu")}"{step}>{iv}</Simulator>')
x.append('</Simulators><Connections>')
for f, o, t, i in conns:
    x.append(f'<VariableConnection><Variable simulator="{f}" name="{o}"/><Variable simulator="{t}" name="{i}"/></VariableConnection>')
x.append('</Connections></OspSystemStructure>')
out.write_text('\n'.join(x))
from libcosimpy.CosimExecution import CosimExecution
from libcosimpy.CosimObserver import CosimObserver
ex = CosimExecution.from_osp_config_file(str(out))
obs = CosimObserver.create_last_value(); ex.add_observer(obs)
ci = ex.slave_index_from_instance_name('coordinator')
cv = {v.name.decode(): v.reference for v in ex.slave_variables(ci)}
refs = [cv[f'formation.error[{m}]'] for m in range(1, 13)]
import numpy as np
worst = 0
for k in range(1, int(sys.argv[2]) + 1):
    assert ex.step() is not False
    if k % 100 == 0:
        e = np.abs(obs.last_real_values(ci, refs))
        L = [e[m] for m in range(12) if m < 3 or (m - 3) % 3 == 0]
        if k > int(sys.argv[2]) - 2000: worst = max(worst, max(L))
print(f"slaves {ex.num_slaves()} worst {float(worst)} clock {ex.status().current_time}")
