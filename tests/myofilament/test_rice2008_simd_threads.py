"""rice2008's vector step in a pipeline (tests/myofilament/CMakeLists.txt).

A colman2013 fibre tissue of 41 x 30 = 1230 cells drives rice2008 (the M
scene's human atrial, isotonic cell) for 60 ms through a wave and a twitch.
2 threads split the population at cell 615, inside a group of 4 and of 8,
so the cut groups go through the lane buffers.

- simd auto (8 lanes here) and avx2 (4 lanes): SL, F_active and J_TRPN
  snapshots bit-identical on 1 and 2 threads;
- against simd off: within rounding (relative 1e-12), and not the same bits
  (the vector step ran);
- an unknown simd value is refused in one line naming the choices.

Usage: test_rice2008_simd_threads.py CARDEM MODULE_DIR WORK_DIR
"""
import os
import sys

import h5py
import numpy as np

from coupling_util import run_pipeline  # tests/coupling, on PYTHONPATH (tests/myofilament/CMakeLists.txt)

cardem, modpath, work = sys.argv[1:4]
os.makedirs(work, exist_ok=True)

TEXT = """
tissue: {layout: fibres, cells_x: 41, cells_y: 30, seed: 5}
time: {duration_ms: 60, dt_ms: 0.02}
stages:
  coupling: {module: gap_junction, D_nS: 600}
  ionic: {module: colman2013}
  myofilament: {module: rice2008, params: [myofilament/rice2008/rat.yaml, myofilament/rice2008/human_atrial.yaml],
                mode: isotonic, release: at_start, F_afterload: 0.06293346, SL0: 1.9 um}
  mechanics: {module: static_grid}
stimuli:
  - {name: s1, t_ms: 1, duration_ms: 2, amplitude_nA: 2, region: {y_cells: [24, 30]}}
output: {file: unused.h5, snapshot_every_ms: 2, snapshot_fields: [SL, F_active, J_TRPN], snapshot_precision: double}
"""
FIELDS = ("SL", "F_active", "J_TRPN")


def run(simd, threads, expect=0):
    out, r, _ = run_pipeline(cardem, work, f"rice_{simd}_{threads}", TEXT,
                             ["--module-path", modpath, "--threads", str(threads),
                              "--set", "stages.myofilament.simd=" + simd], expect)
    if expect:
        return r
    with h5py.File(out, "r") as f:
        return {k: f["/fields/" + k][:] for k in FIELDS}


with open("/proc/cpuinfo") as f:
    flags = next((ln.split() for ln in f if ln.startswith("flags")), [])
widths = [w for w, need in (("auto", ("avx2", "fma")), ("avx2", ("avx2", "fma")))
          if all(x in flags for x in need)]
off = run("off", 1)
assert np.ptp(off["SL"]) > 0.05 and off["F_active"].max() > 0.05, "no twitch: the test tests nothing"
for simd in widths:
    one, two = run(simd, 1), run(simd, 2)
    same = all(np.array_equal(one[k], two[k]) for k in FIELDS)
    print(f"simd {simd}: SL, F_active, J_TRPN bit-identical on 1 and 2 threads: {same}")
    assert same
    rel = {k: np.max(np.abs(one[k] - off[k])) / np.max(np.abs(off[k])) for k in FIELDS}
    print(f"simd {simd} vs off: max |difference| / max |value|: "
          + ", ".join(f"{k} {v:.1e}" for k, v in rel.items()))
    assert all(v < 1e-12 for v in rel.values()), rel
    assert any(v > 0 for v in rel.values()), f"simd {simd} gave the scalar bits: the vector step did not run"
if not widths:
    print("the CPU has no AVX2: only simd off ran")
msg = run("fast", 1, expect=2).stderr.strip()
print("refused:", msg)
assert "simd" in msg and "off" in msg and "auto" in msg and "\n" not in msg, msg
