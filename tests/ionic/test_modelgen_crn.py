#!/usr/bin/python3
"""courtemanche1998_cdm, generated from modules/ionic/cdm/courtemanche1998.cdm by
cardem-modelgen, against the hand-written courtemanche1998 on the same scheme
(scheme rush_larsen, rates direct, simd off, ca_step free: Rush-Larsen gates
with the coefficients at the start of the step, forward Euler for V, Nai, Ki
and the free Ca2+ pools) in one run: one cell each, paced ten times at 1 Hz
(2 nA, 2 ms), 10 s at dt 0.02 ms. Every state within 1e-9 relative at every
step (V relative to max(|V|, 1 mV)) with the generated module's scalar step
(simd off), within 1e-8 with its vector kernel (simd auto, libmvec), and the
biomarkers of each beat (activation time, dV/dt max, peak, APD90 by
cardem.biomarkers) within 1e-6 in both (round-off of the interpolated crossings).
And in a tissue by changing one line (stages.ionic.module in gap_junction's
conformance scene): every cell's activation time within 1e-6 ms.

usage: test_modelgen_crn.py CARDEM"""
import os
import shutil
import subprocess
import sys
import tempfile

import h5py
import numpy as np

from cardem import biomarkers

cardem = sys.argv[1]
W = tempfile.mkdtemp(prefix="cardem_crngen_")
PIPE = f"""description: hand-written against generated CRN (ctest modelgen_crn_equivalence)
tissue: {{layout: cells, count: 2}}
time: {{duration_ms: 10000, dt_ms: 0.02}}
populations:
  hand: {{cells: [0]}}
  gen: {{cells: [1]}}
stages:
  ionic:
    - {{module: courtemanche1998, population: hand, scheme: rush_larsen, rates: direct, simd: off, ca_step: free,
       troponin: ionic}}
    - {{module: courtemanche1998_cdm, population: gen, simd: %s}}
stimuli:
  - {{name: pacing, start_ms: 10, period_ms: 1000, count: 10, duration_ms: 2, amplitude_nA: 2,
     region: {{index_range: [0, 2]}}}}
probes:
  - {{label: hand, cell: 0, fields: [Vm, Cai], states: all}}
  - {{label: gen, cell: 1, fields: [Vm, Cai], states: all}}
output: {{file: {W}/out.h5}}
"""

def compare(simd, tol):
    path = os.path.join(W, f"crn_{simd}.yaml")
    with open(path, "w") as fh:
        fh.write(PIPE.replace("out.h5", f"out_{simd}.h5") % simd)
    subprocess.run([cardem, "run", path, "--quiet", "--threads", "1"], check=True)
    with h5py.File(os.path.join(W, f"out_{simd}.h5"), "r") as f:
        t = f["probes/hand/time_ms"][:]
        hand = {k: f[f"probes/hand/ionic/{k}"][:] for k in f["probes/hand/ionic"]}
        gen = {k: f[f"probes/gen/ionic/{k}"][:] for k in f["probes/gen/ionic"]}
    assert sorted(hand) == sorted(gen) and len(hand) == 21, (sorted(hand), sorted(gen))
    worst = {}
    for k in hand:
        a, b = hand[k], gen[k]
        scale = np.maximum(np.abs(a), 1.0) if k == "V" else np.maximum(np.abs(a), 1e-300)
        worst[k] = float(np.max(np.abs(a - b) / scale))
        assert worst[k] < tol, f"simd {simd}: state {k}: generated and hand-written differ by {worst[k]:.3g}"
    bh, bg = biomarkers.beats(t, hand["V"]), biomarkers.beats(t, gen["V"])
    assert len(bh) == len(bg) == 10, (len(bh), len(bg))
    for x, y in zip(bh, bg):
        for key in ("t_act_ms", "dVdt_max", "V_peak_mV", "APD_ms"):
            assert abs(x[key] - y[key]) <= 1e-6 * max(1.0, abs(x[key])), (simd, key, x[key], y[key])
    assert 250 < bh[-1]["APD_ms"] < 350 and bh[-1]["V_peak_mV"] > 0, bh[-1]       # a CRN action potential
    k = max(worst, key=worst.get)
    return f"simd {simd}: largest state difference {worst[k]:.2e} relative, in {k}; APD90 of the last beat " \
           f"{bh[-1]['APD_ms']:.3f} vs {bg[-1]['APD_ms']:.3f} ms"


# the scalar step: 1e-9 (the item of issue 22); the vector kernel's libmvec is within 4 ulp of libm, and the
# steep SR release switch (v_inf, a sigmoid of width 1.4e-15 in Fn) carries that further: 1e-8
out = [compare("off", 1e-9), compare("auto", 1e-8)]

# in a tissue by changing one line: gap_junction's conformance scene (20 x 24 fibres, D 600 nS, a plane wave)
# with stages.ionic.module set to the generated module, against the hand-written one on the same scheme
scene = os.path.join(os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(__file__)))),
                     "pipelines", "modules", "gap_junction.yaml")
runs = {"hand": ["stages.ionic.scheme=rush_larsen", "stages.ionic.rates=direct", "stages.ionic.ca_step=free",
                 "stages.ionic.simd=off", "stages.ionic.troponin=ionic"],
        "gen": ["stages.ionic.module=courtemanche1998_cdm"]}
act = {}
for k, sets in runs.items():
    o = os.path.join(W, f"tissue_{k}.h5")
    subprocess.run([cardem, "run", scene, "--output", o, "--quiet", *[x for v in sets for x in ("--set", v)]],
                   check=True)
    with h5py.File(o, "r") as f:
        act[k] = f["analysis/activation/t_first_ms"][:]
assert np.isfinite(act["hand"]).all() and np.isfinite(act["gen"]).all(), "the wave crossed the whole tissue"
dact = float(np.max(np.abs(act["hand"] - act["gen"])))
assert dact < 1e-6, f"activation times of the tissue differ by {dact:.3g} ms"
print("generated CRN: ok (10 beats; " + "; ".join(out) + f"; in the tissue: activation times within {dact:.1e} ms)")
shutil.rmtree(W)
