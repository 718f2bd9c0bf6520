#!/usr/bin/python3
"""Force-pCa figure of docs/models/rice2008.md (like the paper's Fig. 1 a-b).

Runs build/bin/rice-fpca (the module's own equations) for the human atrial
and rat parameter sets, isosarcometric, and plots
  (a) human atrial, SL 2.2 um, force normalised to the force at pCa 4.5,
      with its Hill fit (the paper's Fig. 1 a; the experimental points of
      its ref. 29 are not in the repository);
  (b) human atrial at SL 1.9-2.3 um, normalised to the maximum at SL 2.3
      (the paper's Fig. 1 b);
  (c) rat (Rice 2008 Fig. 3 A), Rice's normalised force.
Usage: PYTHONPATH=build/python /usr/bin/python3 studies/plot_rice_fpca.py [--bin build/bin] [--out PNG]
It runs in a few seconds; --quick is the same figure into --outdir
(default out/quick/plot_rice_fpca) instead of docs/models.
"""
import argparse
import csv
import os
import subprocess
import tempfile

import numpy as np

from cardem.plot import plt, save  # matplotlib without a display (Agg)

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
SLS = [1.9, 2.0, 2.1, 2.2, 2.3]


def run(binary, extra, tmp, name):
    out = os.path.join(tmp, name + ".csv")
    cmd = [binary, "--set", "mode=isosarcometric", "--sl", ",".join(map(str, SLS)),
           "--pca-min", "4.0", "--pca-max", "7.5", "--points", "141", "--csv", out] + extra
    text = subprocess.run(cmd, check=True, capture_output=True, text=True, cwd=ROOT).stdout
    fits = {}
    for line in text.splitlines():
        if line.startswith("#"):
            continue
        f = line.split()
        fits[float(f[0])] = (float(f[1]), float(f[2]), float(f[3]))  # F_max, n_H, pCa50
    data = {}
    with open(out) as fh:
        for row in csv.DictReader(fh):
            data.setdefault(float(row["SL0_um"]), []).append((float(row["pCa"]), float(row["F_active"])))
    return {sl: np.array(v) for sl, v in data.items()}, fits


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--bin", default=os.path.join(ROOT, "build", "bin"))
    ap.add_argument("--out", default=os.path.join(ROOT, "docs", "models", "rice2008_fpca.png"))
    ap.add_argument("--quick", action="store_true", help="the figure into --outdir (a few seconds)")
    ap.add_argument("--outdir", help="write the figure here instead of --out")
    a = ap.parse_args()
    if a.quick:
        a.outdir = a.outdir or os.path.join(ROOT, "out", "quick", "plot_rice_fpca")
    if a.outdir:
        os.makedirs(a.outdir, exist_ok=True)
        a.out = os.path.join(a.outdir, os.path.basename(a.out))
    exe = os.path.join(a.bin, "rice-fpca")
    with tempfile.TemporaryDirectory() as tmp:
        hu, hu_fit = run(exe, ["--params", "myofilament/rice2008/human_atrial.yaml", "--set", "T_C=24"], tmp, "hu")
        rat, rat_fit = run(exe, ["--params", "myofilament/rice2008/rat.yaml", "--set", "T_C=22.5"], tmp, "rat")

    fig, ax = plt.subplots(1, 3, figsize=(13, 4.2))
    colors = plt.cm.viridis(np.linspace(0, 0.9, len(SLS)))
    d = hu[2.2]
    f45 = np.interp(4.5, d[::-1, 0], d[::-1, 1])
    Fm, nH, p50 = hu_fit[2.2]
    pc = np.linspace(4.0, 7.5, 300)
    ax[0].plot(d[:, 0], d[:, 1] / f45, "o", ms=3, color="k", label="model steady state")
    ax[0].plot(pc, Fm / (1 + 10 ** (nH * (pc - p50))) / f45, "-", color="C3",
               label=f"Hill fit: $n_H$ {nH:.2f}, pCa$_{{50}}$ {p50:.2f}")
    ax[0].set_title("(a) human atrial, SL 2.2 um, 24 degC")
    ax[0].set_ylabel("force / force at pCa 4.5")
    fmax23 = hu[2.3][:, 1].max()
    for c, sl in zip(colors, SLS):
        ax[1].plot(hu[sl][:, 0], hu[sl][:, 1] / fmax23, color=c,
                   label=f"SL {sl} um: pCa$_{{50}}$ {hu_fit[sl][2]:.2f}, $n_H$ {hu_fit[sl][1]:.2f}")
        ax[2].plot(rat[sl][:, 0], rat[sl][:, 1], color=c,
                   label=f"SL {sl} um: pCa$_{{50}}$ {rat_fit[sl][2]:.2f}, $n_H$ {rat_fit[sl][1]:.2f}")
    ax[1].set_title("(b) human atrial, fixed SL (isosarcometric)")
    ax[1].set_ylabel("force / max force at SL 2.3 um")
    ax[2].set_title("(c) rat (Rice 2008 Fig. 3A), 22.5 degC")
    ax[2].set_ylabel("normalised active force")
    for x in ax:
        x.set_xlabel("pCa")
        x.invert_xaxis()
        x.grid(alpha=0.3)
        x.legend(fontsize=7, loc="upper left")
    fig.tight_layout()
    save(fig, a.out, dpi=110)
    print(a.out)


if __name__ == "__main__":
    main()
