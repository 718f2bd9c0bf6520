#!/usr/bin/python3
"""modelgen_bench.py — a generated ionic module against its hand-written twin
(docs/model-format.md, "Speed"; not a test): courtemanche1998_cdm (generated
from modules/ionic/cdm/courtemanche1998.cdm) and courtemanche1998 on the same
scheme (scheme rush_larsen, rates direct, simd off, ca_step free), N
independent cells paced once at t = 1 ms, dt 0.02 ms, on 1 and 2 threads.
The runs alternate (hand, generated, hand, ...) so that a shared machine
slows both alike; the best of R repeats counts. Reports cell-steps/s (the
run's own timer), ns per cell-step per thread, the ratio generated / hand,
and the error of the generated module against the hand-written one in the
same run (largest relative state difference over the run at a probe cell,
and of V). Generated: its scalar step (simd off) and its vector kernel.
Also the hand-written module's own fast path (rl2, rates table, simd
auto), the bound the generated module is measured against.

    bench/modelgen_bench.py [--cells N] [--ms T] [--repeats R] [--quick] [--cardem PATH] [--out REPORT.md]

--quick: 2,000 cells, 2 ms, 1 repeat (ctest modelgen_bench_quick; numbers
not for the record). Report: --out, default $CARDEM_BUILD/bench/modelgen_bench.md.
"""
import argparse
import os
import re
import subprocess
import sys
import tempfile

import h5py
import numpy as np

SRC = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
BUILD = os.environ.get("CARDEM_BUILD", os.path.join(SRC, "build"))
RATE = re.compile(r"steps of (\d+) cells in ([0-9.]+) s \(([0-9.e+]+) cell-steps/s, (\d+) threads\)")
HAND = "courtemanche1998, scheme: rush_larsen, rates: direct, simd: off, ca_step: free, troponin: ionic"
FAST = "courtemanche1998, scheme: rl2, rates: table, simd: auto, troponin: ionic"
GEN = "courtemanche1998_cdm"
GEN_SCALAR = "courtemanche1998_cdm, simd: off"


def pipeline(d, name, module, cells, ms):
    path = os.path.join(d, name + ".yaml")
    with open(path, "w") as fh:
        fh.write(f"""description: modelgen bench, {name}
tissue: {{layout: cells, count: {cells}}}
time: {{duration_ms: {ms:g}, dt_ms: 0.02}}
stages:
  ionic: {{module: {module}}}
stimuli:
  - {{name: beat, t_ms: 1, duration_ms: 2, amplitude_nA: 2}}
probes:
  - {{label: cell, cell: {cells // 2}, fields: [Vm], states: all}}
output: {{file: {d}/{name}.h5, snapshot_every_ms: {ms:g}, snapshot_fields: [Vm]}}
""")
    return path


def run(cardem, pipe, threads):
    p = subprocess.run([cardem, "run", pipe, "--threads", str(threads)], capture_output=True, text=True)
    if p.returncode != 0:
        sys.exit(f"modelgen_bench: {pipe}: cardem exit {p.returncode}: {p.stderr.strip().splitlines()[-1:]}")
    m = RATE.search(p.stderr)
    if not m:
        sys.exit(f"modelgen_bench: no rate line in cardem's output: {p.stderr[-300:]}")
    return float(m.group(3))


def states(path):
    with h5py.File(path, "r") as f:
        v = f["probes/cell/Vm"][:]
        st = {k: f[f"probes/cell/ionic/{k}"][:] for k in f["probes/cell/ionic"]}
    return v, st


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--cells", type=int, default=100000)
    ap.add_argument("--ms", type=float, default=20.0)
    ap.add_argument("--repeats", type=int, default=3)
    ap.add_argument("--quick", action="store_true")
    ap.add_argument("--cardem", default=os.path.join(BUILD, "bin", "cardem"))
    ap.add_argument("--out", default=os.path.join(BUILD, "bench", "modelgen_bench.md"))
    a = ap.parse_args()
    if a.quick:
        a.cells, a.ms, a.repeats = 2000, 2.0, 1
    d = tempfile.mkdtemp(prefix="cardem_modelgen_bench_")
    pipes = {k: pipeline(d, k, mod, a.cells, a.ms)
             for k, mod in (("hand", HAND), ("gen_scalar", GEN_SCALAR), ("gen", GEN), ("fast", FAST))}
    rows = []
    for threads in (1, 2):
        best = {k: 0.0 for k in pipes}
        for _ in range(a.repeats):
            for k in pipes:
                best[k] = max(best[k], run(a.cardem, pipes[k], threads))
        rows.append((threads, best))
    vh, sh = states(os.path.join(d, "hand.h5"))
    vg, sg = states(os.path.join(d, "gen.h5"))
    err = max(float(np.max(np.abs(sh[k] - sg[k]) / np.maximum(np.abs(sh[k]), 1.0 if k == "V" else 1e-300)))
              for k in sh)
    errv = float(np.max(np.abs(vh - vg)))
    lines = ["# Generated against hand-written ionic module (bench/modelgen_bench.py)", "",
             f"{a.cells} independent cells, {a.ms:g} ms at dt 0.02 ms (one 2 nA, 2 ms stimulus at 1 ms), "
             f"best of {a.repeats}; hand: `{HAND}`; generated: `{GEN}`; fast: `{FAST}`.", "",
             "| threads | hand, scalar (cell-steps/s) | generated, scalar | generated / hand, scalar | "
             "generated, vector | generated vector / hand scalar | ns per cell-step (generated vector, per thread) "
             "| hand-written fast path (rl2, table, vector) | generated vector / fast |",
             "|---:|---:|---:|---:|---:|---:|---:|---:|---:|"]
    for threads, b in rows:
        lines.append(f"| {threads} | {b['hand']:.3e} | {b['gen_scalar']:.3e} | {b['gen_scalar'] / b['hand']:.3f} | "
                     f"{b['gen']:.3e} | {b['gen'] / b['hand']:.3f} | {1e9 * threads / b['gen']:.1f} | "
                     f"{b['fast']:.3e} | {b['gen'] / b['fast']:.3f} |")
    lines += ["", f"Error of the generated module against the hand-written one in the same run: largest relative "
              f"state difference over the run at cell {a.cells // 2}: {err:.2e}; largest |dV|: {errv:.2e} mV.", ""]
    text = "\n".join(lines)
    os.makedirs(os.path.dirname(a.out), exist_ok=True)
    with open(a.out, "w") as fh:
        fh.write(text)
    print(text)


if __name__ == "__main__":
    main()
