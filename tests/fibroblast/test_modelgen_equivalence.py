#!/usr/bin/python3
"""The MacCannell fibroblast generated from its model file
(fibroblast_maccannell2007_cdm, modules/ionic/cdm/) against the hand-written
module (fibroblast_maccannell2007) in one run: each module on a fibroblast
coupled to a paced colman2013 myocyte and on one given a 20 pA, 300 ms pulse,
1000 ms at dt 0.02 ms. V, r and s of each pair agree within 1e-9 relative
at every step: bit for bit with simd off (the generated expressions are the
hand-written arithmetic), within 1e-9 with the vector kernel (simd auto, the
default; glibc's libmvec is within 4 ulp of libm); and with scheme fe the
gates must move (the generated module's forward Euler against its own rl).
A step of 2 ms is refused (exit 2, one line, no output) by the generated
forward-Euler bound of V, which must lie below the hand-written module's
1 / (sum of its conductances), 1.32 ms.

usage: test_modelgen_equivalence.py CARDEM"""
import os
import subprocess
import shutil
import sys
import tempfile

import h5py
import numpy as np

cardem = sys.argv[1]
W = tempfile.mkdtemp(prefix="cardem_fbgen_")
PIPE = """description: hand-written against generated MacCannell fibroblast
tissue: {layout: cells, count: 6, edges: [[0, 1], [2, 3]]}
time: {duration_ms: 1000, dt_ms: 0.02}
populations:
  myocytes: {cells: [0, 2]}
  hand: {cells: [1, 4]}
  gen: {cells: [3, 5]}
stages:
  coupling: {module: gap_junction, D_nS: 600, G_mf_nS: 2, G_ff_nS: 2}
  ionic:
    - {module: colman2013, population: myocytes}
    - {module: fibroblast_maccannell2007, population: hand}
    - {module: fibroblast_maccannell2007_cdm, population: gen%s}
  mechanics: {module: static_grid}
stimuli:
  - {name: pace, t_ms: 10, duration_ms: 2, amplitude_nA: 2, region: {cells: [0, 2]}}
  - {name: pulse, t_ms: 100, duration_ms: 300, amplitude_nA: 0.02, region: {cells: [4, 5]}}
probes:
  - {label: hand_coupled, cell: 1, fields: [Vm], states: all}
  - {label: gen_coupled, cell: 3, fields: [Vm], states: all}
  - {label: hand_pulsed, cell: 4, fields: [Vm], states: all}
  - {label: gen_pulsed, cell: 5, fields: [Vm], states: all}
output: {file: out.h5}
"""


def run(extra, name):
    path = os.path.join(W, name + ".yaml")
    with open(path, "w") as fh:
        fh.write(PIPE % extra)
    out = os.path.join(W, name + ".h5")
    subprocess.run([cardem, "run", path, "--output", out, "--quiet", "--threads", "1"], check=True)
    with h5py.File(out, "r") as f:     # probes/LABEL/Vm and probes/LABEL/ionic/{V, r, s}
        return {lab: {"Vm": f[f"probes/{lab}/Vm"][:], **{k: f[f"probes/{lab}/ionic/{k}"][:] for k in "Vrs"}}
                for lab in f["probes"]}


def worst_difference(r):
    worst = 0.0
    for kind in ("coupled", "pulsed"):
        h, g = r[f"hand_{kind}"], r[f"gen_{kind}"]
        for name in ("Vm", "V", "r", "s"):
            a, b = h[name], g[name]
            assert a.shape == b.shape and a.size > 40000, (kind, name, a.shape, b.shape)
            err = float(np.max(np.abs(a - b) / np.maximum(1.0 if name in ("Vm", "V") else 1e-9, np.abs(a))))
            worst = max(worst, err)
            assert err < 1e-9, f"{kind} {name}: hand-written and generated differ by {err:.3g} (relative)"
        span = np.ptp(h["Vm"])
        assert span > (5.0 if kind == "coupled" else 10.0), (kind, span)      # the cell did something
    return worst


# the scalar step evaluates the hand-written module's arithmetic: the same bits; the vector step (libmvec,
# within 4 ulp) within round-off
scalar = worst_difference(run(", simd: off", "scalar"))
assert scalar == 0.0, f"simd off: generated and hand-written differ by {scalar:.3g}; they should be bit for bit"
rl = run("", "rl")
worst = worst_difference(rl)
fe = run(", scheme: fe", "fe")
d = np.max(np.abs(fe["gen_pulsed"]["r"] - rl["gen_pulsed"]["r"]))
assert 1e-9 < d < 1e-3, f"scheme fe against rl: r differs by {d:.3g}"
# the generated forward-Euler bound of V refuses a step that would blow up: exit 2, one line, no output
path = os.path.join(W, "big_dt.yaml")
with open(path, "w") as fh:
    fh.write("description: too large a step\ntissue: {layout: cells, count: 1}\ntime: {duration_ms: 10, dt_ms: 2}\n"
             "stages:\n  ionic: {module: fibroblast_maccannell2007_cdm}\n"
             f"output: {{file: {W}/big_dt.h5}}\n")
p = subprocess.run([cardem, "run", path, "--quiet"], capture_output=True, text=True)
assert p.returncode == 2 and "exceeds" in p.stderr and "forward-Euler bound of V" in p.stderr, p.stderr
assert len(p.stderr.strip().splitlines()) == 1 and not os.path.exists(os.path.join(W, "big_dt.h5")), p.stderr
bound = float(p.stderr.split("exceeds ")[1].split(" ms")[0])
assert 0.5 < bound < 1.32, bound     # below the hand-written module's 1 / (sum of its conductances), 1.32 ms
print(f"generated fibroblast: ok (simd off: bit for bit; simd auto: largest relative difference to the hand-written "
      f"module {worst:.2e}; fe vs rl on r {d:.2e}; forward-Euler bound of V {bound:g} ms)")
shutil.rmtree(W)
