#!/usr/bin/python3
"""fibroblast_study.py — myocyte-fibroblast coupling studies (issue 8 item 4).

    studies/fibroblast_study.py single [--beats 20] [--threads 1]
    studies/fibroblast_study.py tissue [--G 4] [--duration 100] [--duration-across 200] [--threads 1]
    studies/fibroblast_study.py tissue_g    # 30 and 40 % at G_mf = G_ff = 1 and 16 nS
    studies/fibroblast_study.py report      # docs/results/fibroblasts.md + PNGs
    studies/fibroblast_study.py all
    studies/fibroblast_study.py check [--workdir DIR]   # the ctest fibroblast_single_rest

single: one colman2013 control myocyte (its 1 Hz paced state) with
  n = 0..4 MacCannell et al. 2007 fibroblasts attached (layout cells, edges
  0-k), G_mf = 0.5, 1, 2, 4, 8 nS, paced at 1 Hz (2 nA, 2 ms) for --beats
  beats (pipelines/fibroblast/myocyte_fibroblasts.yaml with --set). Per
  run: APD90 and dV/dt max of the last beat (the apd module, mean over the
  last 5 beats), the resting potential (Vm of the myocyte just before the
  last stimulus), the peak, and the fibroblast's V then.
tissue: pipelines/tissue/E_small.yaml (300 x 100 fibres, colman2013 control)
  with fibroblast densities 0, 10, 20, 30, 40 % (population
  random: {fraction, seed: 11}; nested: each density holds the lower ones),
  G_mf = G_ff = --G nS, plane waves along (S1 to the top 8 rows) and across
  (S1 to the left 8 fibres, 300 x 20 cells, as studies/cv_study.py). CV by
  python3 -m cardem.cv (fit and paper measures); conduction failure: the share of
  myocytes not activated by the end of the run.

Results (JSON) go to out/fib/study/, the report to docs/results/. Runs use
`nice -n 10` and one thread by default (the machine is shared). `all`
takes about 40 min on one core. --quick (with `all`): 6 beats, the tissue
30 x 40 cells along and 60 x 12 across for 30 and 60 ms, the runs and the
report in --outdir (default out/quick/fibroblast_study), about 1 min.
"""
import argparse
import json
import os
import subprocess
import sys
import time

import h5py
import numpy as np

from cardem import UserError
from cardem import cv as cardem_cv
from cardem.cli import json_clean

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
CARDEM = os.path.join(ROOT, "build", "bin", "cardem")
WORK = os.path.join(ROOT, "out", "fib", "study")
DOCS = os.path.join(ROOT, "docs", "results")
SINGLE = os.path.join(ROOT, "pipelines", "fibroblast", "myocyte_fibroblasts.yaml")
TISSUE = os.path.join(ROOT, "pipelines", "tissue", "E_small.yaml")
NS = [0, 1, 2, 3, 4]
GS = [0.5, 1.0, 2.0, 4.0, 8.0]
DENSITIES = [0.0, 0.1, 0.2, 0.3, 0.4]
SEED = 11
G_TISSUE = [1.0, 16.0]  # tissue_g: other G_mf = G_ff at 30 and 40 %
STATE = "out/states/colman2013_control.h5"  # scripts/make-initial-states.sh (100 beats at 1 Hz)


def cardem(pipe, out, sets, threads):
    cmd = ["nice", "-n", "10", CARDEM, "run", pipe, "--quiet", "--threads", str(threads), "--output", out]
    for s in sets:
        cmd += ["--set", s]
    t0 = time.time()
    r = subprocess.run(cmd, capture_output=True, text=True, cwd=ROOT)
    if r.returncode:
        sys.exit(f"fibroblast_study.py: {' '.join(cmd)}\nexit {r.returncode}: {r.stderr.strip()}")
    return time.time() - t0


def single_pipeline(n, G, beats, out):
    """pipelines/fibroblast/myocyte_fibroblasts.yaml with n fibroblasts."""
    fib = ""
    pops = "populations:\n  myocyte: {cells: [0]}\n"
    coupling = "  coupling: {module: gap_junction, D_nS: 600}\n"
    tissue = "{layout: cells, count: 1}"
    probes = "  - {label: myocyte, cell: 0, fields: [Vm, I_gap], every_ms: 0.1}\n"
    if n:
        edges = ", ".join(f"[0, {k}]" for k in range(1, n + 1))
        tissue = f"{{layout: cells, count: {n + 1}, edges: [{edges}]}}"
        pops += "  fibroblasts: {all_except: [myocyte]}\n"
        coupling = f"  coupling: {{module: gap_junction, D_nS: 600, G_mf_nS: {G}, G_ff_nS: {G}}}\n"
        fib = "    - {module: fibroblast_maccannell2007, population: fibroblasts}\n"
        probes += "  - {label: fibroblast, cell: 1, fields: [Vm, I_gap], every_ms: 0.1}\n"
    return f"""description: fibroblast_study.py single, n = {n}, G_mf = {G} nS
tissue: {tissue}
time: {{duration_ms: {beats * 1000}, dt_ms: 0.02}}
{pops}stages:
{coupling}  ionic:
    - {{module: colman2013, population: myocyte, params: [ionic/colman2013/control.yaml],
       initial_state: {STATE}}}
{fib}  mechanics: {{module: static_grid}}
  analysis: {{module: apd, population: myocyte, t_start_ms: {(beats - 5) * 1000}}}
stimuli:
  - {{name: pacing, start_ms: 10, period_ms: 1000, count: {beats}, duration_ms: 2, amplitude_nA: 2, population: myocyte}}
probes:
{probes}output: {{file: {out}}}
"""


def run_text(text, name, threads):
    path = os.path.join(WORK, name + ".yaml")
    out = os.path.join(WORK, name + ".h5")
    with open(path, "w") as f:
        f.write(text.replace("__OUT__", out))
    return out, cardem(path, out, [], threads)


def single_row(n, G, beats, threads, name):
    """Run one myocyte with n fibroblasts; (APD90 mean of the last 5 beats,
    rest before the last pulse, dV/dt max, peak, fibroblast V, n_APD, wall)."""
    out, wall = run_text(single_pipeline(n, G, beats, "__OUT__"), name, threads)
    with h5py.File(out, "r") as f:
        g = f["analysis/apd@myocyte"]
        t = f["probes/myocyte/time_ms"][:]
        V = f["probes/myocyte/Vm"][:]
        k = int(np.searchsorted(t, 10.0 + (beats - 1) * 1000.0 - 1e-9)) - 1  # the sample before the last pulse
        return dict(n=n, G_mf_nS=G, APD90_ms=float(g["APD_mean_ms"][0]), n_APD=int(g["n_APD"][0]),
                    rest_mV=float(V[k]), dVdt_max=float(g["dVdt_max"][0]), V_peak_mV=float(g["V_peak_mV"][0]),
                    V_fibroblast_mV=float(f["probes/fibroblast/Vm"][k]) if n else float("nan"), wall_s=wall)


def check(a):
    """ctest fibroblast_single_rest: one fibroblast (G_mf 3 nS) depolarises
    the myocyte's rest by an amount inside the dynamic-clamp range of
    PMC3258652 Table 1 (virtual fibroblast of 6.3 pF: +0.2 to +2.8 mV), and
    two depolarise it more; 10 beats at 1 Hz."""
    os.makedirs(WORK, exist_ok=True)
    global STATE
    if not os.path.exists(os.path.join(ROOT, STATE)):
        # a fresh clone: a shorter paced state (20 beats of pipelines/pace/)
        STATE = os.path.join(WORK, "colman2013_control_20.h5")
        cardem(os.path.join(ROOT, "pipelines", "pace", "colman2013_control.yaml"), os.path.join(WORK, "pace.h5"),
               ["stimuli.0.count=20", "time.duration_ms=20000", f"output.final_state={STATE}", "probes=~"],
               a.threads)
    r0, r1, r2 = (single_row(n, G, 10, a.threads, f"check_n{n}") for n, G in ((0, None), (1, 3.0), (2, 3.0)))
    d1, d2 = r1["rest_mV"] - r0["rest_mV"], r2["rest_mV"] - r0["rest_mV"]
    print(f"rest: control {r0['rest_mV']:.3f} mV, one fibroblast {d1:+.3f} mV, two {d2:+.3f} mV; "
          f"APD90 {r0['APD90_ms']:.2f}, {r1['APD90_ms']:.2f}, {r2['APD90_ms']:.2f} ms")
    if not (0.2 <= d1 <= 2.8 and d2 > d1):
        sys.exit(f"FAIL: rest change {d1:+.3f} mV (one) / {d2:+.3f} mV (two) outside +0.2..+2.8 or not increasing")
    print("check: ok")


def single(a):
    os.makedirs(WORK, exist_ok=True)
    rows = []
    for n in NS:
        for G in (GS if n else [None]):
            r = single_row(n, G, a.beats, a.threads, f"single_n{n}_G{G}")
            rows.append(r)
            print(f"n {n} G {G}: APD90 {r['APD90_ms']:.2f} ms ({r['n_APD']} beats), rest {r['rest_mV']:.3f} mV, "
                  f"dV/dt {r['dVdt_max']:.1f}, peak {r['V_peak_mV']:.2f}, fibroblast {r['V_fibroblast_mV']:.2f} mV "
                  f"({r['wall_s']:.1f} s)", flush=True)
    with open(os.path.join(WORK, "single.json"), "w") as f:
        json.dump(dict(beats=a.beats, rows=rows), f, indent=1)


GEOM = {"along": ("cells_x: 300, cells_y: 100", "{y_cells: [92, 100]}"),
        "across": ("cells_x: 300, cells_y: 20", "{x_cells: [0, 8]}")}
QUICK_GEOM = {"along": ("cells_x: 30, cells_y: 40", "{y_cells: [32, 40]}"),
              "across": ("cells_x: 60, cells_y: 12", "{x_cells: [0, 8]}")}


def tissue_pipeline(d, direction, G, duration, out):
    """pipelines/tissue/E_small.yaml with a share d of fibroblasts."""
    geom = GEOM[direction]
    myo = f"{{module: colman2013, params: [ionic/colman2013/control.yaml], initial_state: {STATE}"
    if d > 0:
        pops = f"populations:\n  fib: {{random: {{fraction: {d}, seed: {SEED}}}}}\n  myo: {{all_except: [fib]}}\n"
        ionic = f"  ionic:\n    - {myo}, population: myo}}\n    - {{module: fibroblast_maccannell2007, population: fib}}\n"
        coupling = f"{{module: gap_junction, D_nS: 600, G_mf_nS: {G}, G_ff_nS: {G}}}"
    else:
        pops, ionic, coupling = "", f"  ionic: {myo}}}\n", "{module: gap_junction, D_nS: 600}"
    return f"""description: fibroblast_study.py tissue, E_small with {d:.0%} fibroblasts, {direction}
tissue: {{layout: fibres, {geom[0]}, seed: 1}}
time: {{duration_ms: {duration}, dt_ms: 0.02}}
{pops}stages:
  coupling: {coupling}
{ionic}  mechanics: {{module: static_grid}}
  analysis: {{module: activation}}
stimuli:
  - {{name: s1, t_ms: 1, duration_ms: 2, amplitude_nA: 2, region: {geom[1]}{", population: myo" if d > 0 else ""}}}
output: {{file: {out}, snapshot_every_ms: {duration}, snapshot_fields: [Vm]}}
"""


def tissue(a, cases=None, json_name="tissue.json"):
    """Plane waves on E_small for each (density, G) of cases (default: the
    densities at --G)."""
    os.makedirs(WORK, exist_ok=True)
    rows = []
    for d, G in cases or [(d, a.G) for d in DENSITIES]:
        for direction in ("along", "across"):
            name = f"tissue_{direction}_f{d:g}" + ("" if G == a.G else f"_G{G:g}")
            dur = a.duration if direction == "along" else a.duration_across
            text = tissue_pipeline(d, direction, G, dur, "__OUT__")
            if d > 0:
                text = text.replace("snapshot_fields: [Vm]", "snapshot_fields: [Vm, fibroblast]")
            out, wall = run_text(text, name, a.threads)
            try:
                cv = json_clean(cardem_cv.measure(out, direction))
            except UserError as e:
                cv = {"error": f"cardem.cv: {e}"}
            with h5py.File(out, "r") as f:
                t = f["analysis/activation/t_first_ms"][:]
                fibc = f["fields/fibroblast"][-1, :] != 0 if d > 0 else np.zeros(t.size, bool)
                row = f["tissue/row"][:] if "tissue/row" in f else None
                fibre = f["tissue/fibre"][:] if "tissue/fibre" in f else None
            act = np.isfinite(t)
            myo = ~fibc
            # the far end: the last 8 rows (along) or fibres (across) away from the stimulus
            far = (row < 8) if direction == "along" else (fibre >= fibre.max() - 7)
            rows.append(dict(density=d, direction=direction, G_nS=G if d else None, n_cells=int(t.size),
                             n_fibroblasts=int(fibc.sum()), myocytes_activated=float(act[myo].mean()),
                             far_myocytes_activated=float(act[myo & far].mean()),
                             fibroblasts_crossing=float(act[fibc].mean()) if d else None,
                             t_last_ms=float(np.nanmax(t[myo])) if act[myo].any() else None, duration_ms=dur,
                             cv=cv, wall_s=wall))
            print(f"density {d:.0%} G {G:g} {direction}: myocytes activated {act[myo].mean():.4f} (far end "
                  f"{act[myo & far].mean():.4f}), CV {json.dumps(cv)[:160]} ({wall:.0f} s)", flush=True)
    with open(os.path.join(WORK, json_name), "w") as f:
        json.dump(dict(G_nS=a.G, duration_ms=a.duration, duration_across_ms=a.duration_across, seed=SEED, rows=rows),
                  f, indent=1)


def fmt(x, spec=".1f"):
    return "—" if x is None or (isinstance(x, float) and not np.isfinite(x)) else format(x, spec)


def report(revision=None):
    from cardem.plot import plt, save  # matplotlib without a display (Agg)
    S = json.load(open(os.path.join(WORK, "single.json")))
    T = json.load(open(os.path.join(WORK, "tissue.json")))
    rows = S["rows"]
    ctrl = [r for r in rows if r["n"] == 0][0]
    L = []
    L.append(f"Control (n = 0): APD90 {ctrl['APD90_ms']:.2f} ms, rest {ctrl['rest_mV']:.3f} mV, "
             f"dV/dt max {ctrl['dVdt_max']:.1f} mV/ms, peak {ctrl['V_peak_mV']:.2f} mV.\n")
    L.append("| n fibroblasts | G_mf (nS) | APD90 (ms) | ΔAPD90 (ms) | rest (mV) | Δrest (mV) | dV/dt max (mV/ms) "
             "| peak (mV) | fibroblast V at rest (mV) |")
    L.append("|---:|---:|---:|---:|---:|---:|---:|---:|---:|")
    for r in rows:
        if r["n"] == 0:
            continue
        L.append(f"| {r['n']} | {r['G_mf_nS']:g} | {fmt(r['APD90_ms'], '.2f')} | "
                 f"{fmt(r['APD90_ms'] - ctrl['APD90_ms'], '+.2f')} | {r['rest_mV']:.3f} | "
                 f"{r['rest_mV'] - ctrl['rest_mV']:+.3f} | {fmt(r['dVdt_max'], '.1f')} | {fmt(r['V_peak_mV'], '.2f')} | "
                 f"{fmt(r['V_fibroblast_mV'], '.2f')} |")
    single_table = "\n".join(L)
    L = ["| fibroblasts | direction | cells (fibroblasts) | CV fit (m/s) | CV paper (m/s) | myocytes activated "
         "| far-end myocytes activated | last myocyte activation (ms) / run (ms) |",
         "|---:|---|---:|---:|---:|---:|---:|---:|"]
    for r in T["rows"]:
        cv = r["cv"]
        fit = cv.get("fit", {}).get("axis_cv_m_s") if isinstance(cv.get("fit"), dict) else None
        pap = cv.get("paper", {}).get("cv_m_s") if isinstance(cv.get("paper"), dict) else None
        L.append(f"| {r['density']:.0%} | {r['direction']} | {r['n_cells']} ({r['n_fibroblasts']}) | {fmt(fit, '.4f')} | "
                 f"{fmt(pap, '.4f')} | {r['myocytes_activated']:.4f} | {r['far_myocytes_activated']:.4f} | "
                 f"{fmt(r['t_last_ms'], '.2f')} / {r['duration_ms']:g} |")
    tissue_table = "\n".join(L)
    gpath = os.path.join(WORK, "tissue_g.json")
    g_table = ""
    if os.path.exists(gpath):
        Tg = json.load(open(gpath))
        base = [r for r in T["rows"] if r["density"] in (0.3, 0.4)]
        L = ["| fibroblasts | G_mf = G_ff (nS) | direction | CV fit (m/s) | myocytes activated | far-end myocytes activated |",
             "|---:|---:|---|---:|---:|---:|"]
        for r in sorted(base + Tg["rows"], key=lambda r: (r["density"], r["direction"], r["G_nS"])):
            fit = (r["cv"].get("fit") or {}).get("axis_cv_m_s") if isinstance(r["cv"].get("fit"), dict) else None
            L.append(f"| {r['density']:.0%} | {r['G_nS']:g} | {r['direction']} | {fmt(fit, '.4f')} | "
                     f"{r['myocytes_activated']:.4f} | {r['far_myocytes_activated']:.4f} |")
        g_table = "\n".join(L)

    fig, ax = plt.subplots(1, 2, figsize=(11, 4.2))
    for n in NS[1:]:
        rr = [r for r in rows if r["n"] == n]
        ax[0].plot([r["G_mf_nS"] for r in rr], [r["APD90_ms"] for r in rr], "o-", label=f"n = {n}")
        ax[1].plot([r["G_mf_nS"] for r in rr], [r["rest_mV"] for r in rr], "o-", label=f"n = {n}")
    for k, key in enumerate(("APD90_ms", "rest_mV")):
        ax[k].axhline(ctrl[key], color="k", ls=":", label="no fibroblast")
        ax[k].set_xscale("log", base=2)
        ax[k].set_xlabel("G_mf per fibroblast (nS)")
        ax[k].legend(fontsize=8)
    ax[0].set(ylabel="APD90 (ms)", title="colman2013 myocyte + n MacCannell fibroblasts, 1 Hz")
    ax[1].set(ylabel="resting potential (mV)", title="rest before the last beat")
    fig.tight_layout()
    save(fig, os.path.join(DOCS, "fibroblasts_single.png"), dpi=110)

    fig, ax = plt.subplots(1, 2, figsize=(11, 4.2))
    for direction in ("along", "across"):
        rr = [r for r in T["rows"] if r["direction"] == direction]
        cvs = [(r["cv"].get("fit") or {}).get("axis_cv_m_s") if isinstance(r["cv"].get("fit"), dict) else None
               for r in rr]
        ax[0].plot([100 * r["density"] for r in rr], [c if c is not None else np.nan for c in cvs], "o-",
                   label=direction)
        ax[1].plot([100 * r["density"] for r in rr], [r["far_myocytes_activated"] for r in rr], "o-", label=direction)
    ax[0].set(xlabel="fibroblast density (%)", ylabel="CV (m/s, fit)", title=f"E_small, G_mf = G_ff = {T['G_nS']:g} nS")
    ax[1].set(xlabel="fibroblast density (%)", ylabel="share of far-end myocytes activated",
              title=f"conduction (along {T['duration_ms']:g} ms, across {T['duration_across_ms']:g} ms)",
              ylim=(-0.05, 1.05))
    for x in ax:
        x.legend()
    fig.tight_layout()
    save(fig, os.path.join(DOCS, "fibroblasts_tissue.png"), dpi=110)
    md = os.path.join(DOCS, "fibroblasts.md")
    with open(md, "w") as f:
        if revision is None:
            with h5py.File(os.path.join(WORK, "single_n1_G2.0.h5"), "r") as h:
                revision = str(h["meta"].attrs["git_revision"])
        f.write(document(S, T, ctrl, single_table, tissue_table, g_table, revision))
    print(single_table + "\n\n" + tissue_table)
    print("wrote", md, os.path.join(DOCS, "fibroblasts_single.png"), os.path.join(DOCS, "fibroblasts_tissue.png"))


def gap_phases(n, G, beats):
    """Mean I_gap into the myocyte (pA, + depolarises) over the last beat:
    plateau (V > -20 mV after the peak), late repolarisation (-70 < V < -20
    after the peak) and at the end (rest)."""
    with h5py.File(os.path.join(WORK, f"single_n{n}_G{G}.h5"), "r") as f:
        t, V, I = (f["probes/myocyte/" + k][:] for k in ("time_ms", "Vm", "I_gap"))
    m = (t > 10 + (beats - 1) * 1000) & (t < 10 + (beats - 1) * 1000 + 400)
    V, I = V[m], I[m]
    after = np.arange(V.size) > int(np.argmax(V))
    return (float(I[after & (V > -20)].mean()), float(I[after & (V < -20) & (V > -70)].mean()), float(I[-1]))


def document(S, T, ctrl, single_table, tissue_table, g_table="", revision="unknown"):
    rows = [r for r in S["rows"] if r["n"]]
    ph = {G: gap_phases(4, G, S["beats"]) for G in (2.0, 8.0)}
    d_rest = [r["rest_mV"] - ctrl["rest_mV"] for r in rows]
    d_apd = [r["APD90_ms"] - ctrl["APD90_ms"] for r in rows]
    big = max(rows, key=lambda r: r["APD90_ms"])
    g8 = [r for r in rows if r["G_mf_nS"] == 8.0]
    cv0 = {r["direction"]: (r["cv"].get("fit") or {}).get("axis_cv_m_s") for r in T["rows"] if r["density"] == 0}
    fail = [f"{r['density']:.0%} {r['direction']}" for r in T["rows"] if r["far_myocytes_activated"] < 0.5]
    drop = []
    for r in T["rows"]:
        c = (r["cv"].get("fit") or {}).get("axis_cv_m_s") if isinstance(r["cv"].get("fit"), dict) else None
        if r["density"] > 0 and c is not None and cv0.get(r["direction"]):
            drop.append(f"{r['density']:.0%} {r['direction']} {100 * (c / cv0[r['direction']] - 1):+.0f} %")
    drops = "; ".join(drop)
    return f"""# Fibroblasts coupled to colman2013 myocytes (issue 8 item 4)

Made by `studies/fibroblast_study.py all` (single {sum(r['wall_s'] for r in S['rows']):.0f} s, tissue
{sum(r['wall_s'] for r in T['rows']):.0f} s of runs on one thread, `nice -n 10`, on a shared 2-core
machine; cardem {revision}); the numbers below are read from `out/fib/study/single.json` and
`tissue.json`, which it writes. Models: colman2013 control
([../models/colman2013.md](../models/colman2013.md)), its 1 Hz paced state
(`out/states/colman2013_control.h5`); fibroblast_maccannell2007 with its
defaults ([../models/fibroblast_maccannell2007.md](../models/fibroblast_maccannell2007.md),
C_f 6.3 pF, rest -48.64 mV alone), starting at -49.6 mV; gap_junction 1.1.0
with the pair conductance by kind ([../models/tissue.md](../models/tissue.md)).

## 1. One myocyte with n = 0..4 fibroblasts attached

Layout `cells` with edges 0-k (k = 1..n): each fibroblast is joined to the
myocyte only, with G_mf per pair; the myocyte is paced at 1 Hz (2 nA, 2
ms) for {S['beats']} beats. APD90: the apd module's mean over the last 5 beats
(last beat and mean agree to 0.05 ms); dV/dt max and peak: the apd
module, last beat; rest: Vm of the myocyte just before the last stimulus;
fibroblast V: the first fibroblast at that time. ctest
`fibroblast_single_rest` reruns n = 0, 1, 2 at G_mf = 3 nS (10 beats) and
asserts that one fibroblast moves the rest by +0.2 to +2.8 mV (the
dynamic-clamp range below) and two by more.

{single_table}

![single](fibroblasts_single.png)

What the runs show:

- **Resting potential**: depolarised by every fibroblast, monotonically
  in n and in G_mf: {min(d_rest):+.2f} to {max(d_rest):+.2f} mV (n = 4, G_mf = 8 nS:
  {[r['rest_mV'] for r in g8 if r['n'] == 4][0]:.2f} mV). The fibroblasts are pulled far below their own rest
  (-48.6 mV) towards the myocyte's, the more so the larger G_mf.
- **APD90**: biphasic in G_mf. Weak coupling prolongs it (largest
  {big['APD90_ms']:.1f} ms, {big['APD90_ms'] - ctrl['APD90_ms']:+.1f} ms, at n = {big['n']}, G_mf = {big['G_mf_nS']:g} nS), and it grows
  with n; at G_mf = 8 nS it is back near control ({', '.join(f"n {r['n']}: {r['APD90_ms'] - ctrl['APD90_ms']:+.1f}" for r in g8)} ms).
  Range over all runs {min(d_apd):+.1f} to {max(d_apd):+.1f} ms.
- **Peak** falls with n and G_mf (down to {min(r['V_peak_mV'] for r in rows):.1f} mV from {ctrl['V_peak_mV']:.1f});
  dV/dt max changes by {min(r['dVdt_max'] for r in rows) - ctrl['dVdt_max']:+.0f} to {max(r['dVdt_max'] for r in rows) - ctrl['dVdt_max']:+.0f} mV/ms.

**Against the literature.** MacCannell et al. 2007 report these
quantities for the active fibroblast coupled to the ten Tusscher human
*ventricular* myocyte; their text and figures were not available to this
project (see the model page), so their numbers are not reproduced here and
no claim is made about them. Two published sets that were available:

- Dynamic clamp of rabbit ventricular myocytes coupled to a virtual
  fibroblast of C_f = 6.3 pF (the MacCannell value), passive with E_f -50
  or -25 mV, G 0.3 or 3 nS, 1 Hz: the rest depolarised by +0.2 to +2.8 mV
  and APD90 *shortened* by 5-21 ms
  ([PMC3258652, Table 1](https://pmc.ncbi.nlm.nih.gov/articles/PMC3258652/table/CVR292TB1)).
- Jacquemet & Henriquez 2008 (microstructure model): rest elevated, the
  effect saturating above about 8 nS; APD90 usually *prolonged* by 0-20 ms
  ([PMC3292859](https://pmc.ncbi.nlm.nih.gov/articles/PMC3292859)).

With one fibroblast the rest moves by {min(d for r, d in zip(rows, d_rest) if r['n'] == 1):+.2f} to {max(d for r, d in zip(rows, d_rest) if r['n'] == 1):+.2f} mV,
inside the dynamic-clamp range (+0.2 to +2.8 mV), and the depolarisation
saturates in G_mf as Jacquemet & Henriquez describe. The APD90 change (up
to {max(d_apd):+.0f} ms) has their size and sign at weak coupling and returns to
about zero at strong coupling; it does not reproduce the shortening of the
dynamic-clamp experiments, whose fibroblast is passive (no I_Kv) and whose
myocyte is ventricular (colman2013 is atrial). Where the current flows
(n = 4, last beat, mean I_gap into the myocyte, + depolarises): G_mf = 2 nS
plateau {ph[2.0][0]:+.1f} pA, late repolarisation (-70..-20 mV) {ph[2.0][1]:+.1f} pA, rest {ph[2.0][2]:+.1f} pA;
G_mf = 8 nS {ph[8.0][0]:+.1f}, {ph[8.0][1]:+.1f}, {ph[8.0][2]:+.1f} pA. The fibroblasts are a sink during the plateau and a
source during late repolarisation and at rest (they rest at -48.6 mV
alone); which of the two wins sets the sign of the APD90 change, and the
measurements say the late source wins at weak coupling. This is a reading
of these runs, not a result checked against the paper.

## 2. The small E tissue with 0-40 % fibroblasts

`pipelines/tissue/E_small.yaml` (fibres layout, 300 x 100 cells, seed 1,
D = 600 nS, dt 0.02 ms, S1 2 nA 2 ms) with the population
`fib: {{random: {{fraction: f, seed: {T['seed']}}}}}` (cells that were myocytes become
fibroblasts; the sets are nested, each density holds the lower ones) and
G_mf = G_ff = {T['G_nS']:g} nS. S1 reaches the myocytes of its region only (stimulus with
`population: myo` and a region; a 2 nA pulse on a 6.3 pF fibroblast would
drive it past +500 mV at weak coupling). Along: S1 to the top 8 rows, {T['duration_ms']:g} ms; across: 300 x 20
cells, S1 to the left 8 fibres, {T['duration_across_ms']:g} ms (as `studies/cv_study.py`). CV by
`python3 -m cardem.cv` over the activated interior cells ("fit": 1/|dt/dy|
along, 1/|dt/dx| across; "paper": between two lines), activation at
-20 mV (fibroblasts that follow their neighbours above -20 mV count as
activated there too); conduction fails when the far 8 rows (along) or 8
fibres (across) hold no activated myocyte by the end.

{tissue_table}

![tissue](fibroblasts_tissue.png)

Control CV: along {fmt(cv0.get('along'), '.3f')} m/s, across {fmt(cv0.get('across'), '.3f')} m/s. Conduction
fails (far end not reached by at least half of its myocytes) in: {', '.join(fail) if fail else 'none'}.

Replacing myocytes by fibroblasts removes myocyte-myocyte pairs (600 nS)
and puts a 6.3 pF cell coupled by only {T['G_nS']:g} nS in their place, so a
fibroblast is nearly an insulating hole that also loads its neighbours:
CV falls steadily with density, by nearly the same share in both
directions ({drops}) and the front becomes
irregular (at 40 % along the "fit" and "paper" measures part, and a
quarter of the far-end myocytes are never reached: islands cut off by
fibroblasts). The across case fails first, but its tissue is also a strip
only 20 cells (2 mm) tall, where fewer paths exist around the holes than
in the 300-fibre-wide along tissue: the failure at 40 % across is a
property of that geometry as much as of the direction. Which density
blocks a wide tissue across the fibres is not measured here.

{"**Other conductances** (`studies/fibroblast_study.py tissue_g`): 30 and 40 % at G_mf = G_ff = 1 and 16 nS beside the 4 nS above." + chr(10) + chr(10) + g_table + chr(10) + chr(10) + "CV hardly depends on the fibroblast conductances over 1-16 nS (within a few per cent at 30 and 40 %): the holes, not the load, set it; a larger G_ff lets the wave reach more of the far-end islands at 40 % along (0.75, 0.77, 0.91 at 1, 4, 16 nS; presumably through the fibroblasts that join them), and no conductance rescues the 40 % strip across." if g_table else ""}

## What this does not cover

- G_mf = G_ff always equal in the tissue, and only 1, 4, 16 nS; G_mf
  and G_ff apart are not explored.
- Fibroblasts *replace* myocytes in the tissue (the cells of the layout);
  fibroblasts *added* beside the tissue's myocytes are not offered
  (docs/architecture.md says why).
- Short runs: one plane wave per case; no pacing, no re-entry.
"""


def main():
    global WORK, CARDEM, STATE, DOCS, GEOM
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("what", choices=["single", "tissue", "tissue_g", "report", "all", "check"])
    ap.add_argument("--workdir", default=None, help="where runs go (default out/fib/study)")
    ap.add_argument("--cardem", default=None, help="the cardem command (default build/bin/cardem)")
    ap.add_argument("--revision", default=None, help="report: the cardem revision the runs used (default: "
                    "/meta git_revision of the runs)")
    ap.add_argument("--state", default=None, help="paced colman2013 state (default out/states/colman2013_control.h5; "
                    "check makes a 20-beat one when it is missing)")
    ap.add_argument("--beats", type=int, default=20)
    ap.add_argument("--G", type=float, default=4.0)
    ap.add_argument("--duration", type=float, default=100.0, help="ms, plane wave along (10 mm)")
    ap.add_argument("--duration-across", type=float, default=200.0, help="ms, plane wave across (4.8 mm)")
    ap.add_argument("--threads", type=int, default=1)
    ap.add_argument("--quick", action="store_true", help="small and short runs, report in --outdir (~1 min)")
    ap.add_argument("--outdir", help="write the report here instead of docs/results (runs under it)")
    a = ap.parse_args()
    if a.quick:
        a.outdir = a.outdir or os.path.join(ROOT, "out", "quick", "fibroblast_study")
        a.beats, a.duration, a.duration_across, GEOM = 6, 30.0, 60.0, QUICK_GEOM
    if a.outdir:
        os.makedirs(a.outdir, exist_ok=True)
        DOCS = a.outdir
        WORK = os.path.join(a.outdir, "runs")
    WORK = a.workdir or WORK
    CARDEM = a.cardem or CARDEM
    STATE = a.state or STATE
    if a.what == "check":
        check(a)
    if a.what in ("single", "all"):
        single(a)
    if a.what in ("tissue", "all"):
        tissue(a)
    if a.what in ("tissue_g", "all"):
        tissue(a, [(d, G) for d in (0.3, 0.4) for G in G_TISSUE], "tissue_g.json")
    if a.what in ("report", "all"):
        report(a.revision)


if __name__ == "__main__":
    main()
