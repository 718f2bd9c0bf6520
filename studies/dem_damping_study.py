#!/usr/bin/python3
"""dem_damping_study.py — the damping models of the dem module on a tissue
(issue 18 item 3; docs/models/dem.md, "Damping models").

    studies/dem_damping_study.py [--pipeline pipelines/tissue/M_strip.yaml]
        [--duration-ms 150] [--every 10] [--threads 1] [--reuse]
        [--cardem BIN] [--csv docs/results/data/dem_damping_strip.csv]

Runs the pipeline's explicit DEM (real mass, every_steps --every, the fewest
substeps below 0.97 of each model's critical step as the module reports it)
with: the bond dashpots (beta 0.3, the default), local damping alpha 0.7 and
0.3, a drag of 0.1/ms and none, one run at a time (none at 0.8 of its
critical step: at 0.95 it blew up at 106 ms, once the contraction had pumped
its stiff modes, which nothing damps). From the 1 ms snapshots:
  top_um     the top row's mean shortening -(y - y0) (um), its largest value
             (the contraction amplitude) and when;
  fibre      the most negative tissue-mean fibre strain;
  ring_um    the ringing: the top row's shortening minus a cubic
             Savitzky-Golay fit over 37 ms (one period of the quarter-wave
             mode of the 4 cm strip), largest |.|, the ends left out;
  dev        the largest difference of the top row's shortening from the
             dashpot run's, over the dashpot run's largest shortening (up to
             a blow-up).
Full (150 ms, five models): about 10 min on 2 cores. --quick: 25 ms of
each model (the ringing needs 74 ms, so ring_um is nan), the runs and the
CSV in --outdir (default out/quick/dem_damping_study), about 25 s.
"""
import argparse
import math
import os
import re
import subprocess
import sys
import time

import h5py
import numpy as np
from scipy.signal import savgol_filter

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
VARIANTS = [("dashpot 0.3", ["damping=dashpot"]), ("local 0.7", ["damping=local", "local_alpha=0.7"]),
            ("local 0.3", ["damping=local", "local_alpha=0.3"]), ("drag 0.1/ms", ["damping=drag", "drag_per_ms=0.1"]),
            ("none", ["damping=none"], 0.8)]


def sets(kv):
    out = []
    for k in kv:
        out += ["--set", "stages.mechanics." + k]
    return out


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--pipeline", default="pipelines/tissue/M_strip.yaml")
    ap.add_argument("--duration-ms", type=float, default=150.0)
    ap.add_argument("--every", type=int, default=10)
    ap.add_argument("--threads", type=int, default=1)
    ap.add_argument("--cardem", default=os.path.join(ROOT, "build", "bin", "cardem"))
    ap.add_argument("--reuse", action="store_true")
    ap.add_argument("--csv", default="")
    ap.add_argument("--outdir", default=os.path.join(ROOT, "out", "damping"), help="where the runs go")
    ap.add_argument("--quick", action="store_true", help="25 ms per model, CSV in --outdir (~25 s)")
    a = ap.parse_args()
    if a.quick:
        if a.outdir == ap.get_default("outdir"):
            a.outdir = os.path.join(ROOT, "out", "quick", "dem_damping_study")
        a.duration_ms, a.csv = 25.0, a.csv or os.path.join(a.outdir, "dem_damping_strip.csv")
    os.makedirs(a.outdir, exist_ok=True)
    rows = []
    top = {}
    blew = {}
    for name, kv, *frac in VARIANTS:
        frac = frac[0] if frac else 0.97
        tag = name.replace(" ", "_").replace("/", "_").replace(".", "")
        out = os.path.join(a.outdir, tag + ".h5")
        base = [a.pipeline] + sets(kv) + sets([f"every_steps={a.every}"])
        r = subprocess.run([a.cardem, "check"] + base + ["--verbose"] + sets(["stability=warn"]),
                           capture_output=True, text=True, cwd=ROOT)
        m = re.search(r"critical step ([0-9.eE+-]+) ms", r.stderr)
        if r.returncode or not m:
            sys.exit(f"{name}: no critical step: {r.stderr}")
        crit = float(m.group(1))
        sub = math.ceil(0.02 * a.every / (frac * crit))
        wall = float("nan")
        if not (a.reuse and os.path.exists(out)):
            t0 = time.time()
            cmd = [a.cardem, "run"] + base + sets([f"substeps={sub}"]) + [
                "--set", f"time.duration_ms={a.duration_ms}", "--output", out, "--threads", str(a.threads), "--quiet"]
            r = subprocess.run(cmd, capture_output=True, text=True, cwd=ROOT)
            wall = time.time() - t0
            bad = re.search(r"at t = ([0-9.]+) ms: position .* not finite", r.stderr)
            if r.returncode and not bad:
                sys.exit(f"{name}: {r.stderr}")
            if bad:  # the snapshots flushed before the blow-up are kept
                print(f"{name}: blew up at t = {bad.group(1)} ms", file=sys.stderr)
                blew[name] = float(bad.group(1))
        with h5py.File(out, "r") as f:
            t = f["/fields/time_ms"][:]
            y = f["/fields/y"][:]
            fs = f["/fields/fibre_strain"][:]
            nx = int(f["/tissue"].attrs.get("cells_x", 8)) if "cells_x" in f["/tissue"].attrs else 8
        s = -(y[:, -nx:].mean(axis=1) - y[0, -nx:].mean())  # top row shortening (um)
        top[name] = (t, s)
        w = int(round(37.0 / (t[1] - t[0]))) | 1
        ring = float("nan")  # a run shorter than two periods (--quick) has no ringing measure
        if len(s) > 2 * w:
            smooth = savgol_filter(s, w, 3)  # cubic over one period of the slowest mode
            ring = np.abs(s - smooth)[w // 2:-(w // 2)].max()
        k = int(np.argmax(s))
        rows.append(dict(model=name, crit_us=crit * 1e3, substeps=sub, wall_s=wall, top_um=s[k], t_top_ms=t[k],
                         fibre=fs.mean(axis=1).min(), ring_um=ring, blew_up_ms=blew.get(name, float("nan"))))
    t0, s0 = top["dashpot 0.3"]  # the study's model (up to a blow-up of the other, if it blew up)
    for r in rows:
        t, s = top[r["model"]]
        n0 = min(len(s), len(s0))
        r["dev"] = np.abs(s[:n0] - s0[:n0]).max() / np.abs(s0).max()
    t0 = top["dashpot 0.3"][0]
    for n in top:  # traces padded with NaN after a blow-up
        top[n] = (t0, np.concatenate([top[n][1], np.full(len(t0) - len(top[n][1]), np.nan)]))
    hdr = ["model", "crit_us", "substeps", "wall_s", "top_um", "t_top_ms", "fibre", "ring_um", "dev", "blew_up_ms"]
    print("| " + " | ".join(hdr) + " |")
    for r in rows:
        print("| " + " | ".join(f"{r[h]:.4g}" if isinstance(r[h], float) else str(r[h]) for h in hdr) + " |")
    if a.csv:
        with open(a.csv, "w") as f:
            f.write(",".join(hdr) + "\n")
            for r in rows:
                f.write(",".join(f"{r[h]:.6g}" if isinstance(r[h], float) else str(r[h]) for h in hdr) + "\n")
        tr = os.path.splitext(a.csv)[0] + "_top.csv"
        with open(tr, "w") as f:
            f.write("time_ms," + ",".join(n.replace(" ", "_") for n, *_ in VARIANTS) + "\n")
            for i in range(len(t0)):
                f.write(f"{t0[i]:g}," + ",".join(f"{top[n][1][i]:.6g}" for n, *_ in VARIANTS) + "\n")


if __name__ == "__main__":
    main()
