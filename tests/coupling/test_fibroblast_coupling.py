#!/usr/bin/python3
"""gap_junction with fibroblast cells (field `fibroblast`, G_mf_nS, G_ff_nS),
tissue.edges of layout cells, and the random population selector.

usage: test_fibroblast_coupling.py CASE CARDEM TEST_MODULE_DIR WORKDIR SOURCE_DIR

kinds_formula: a 6-cell network of passive myocytes (test_passive) and
  MacCannell fibroblasts: every step's I_gap equals, bit for bit, the sum
  of G_cj (V_j - V_c) recomputed here from the previous step's Vm with the
  pair conductance by kind (D, G_mf, G_ff); without fibroblasts (all cells
  passive) it equals D sum (V_j - V_c), the formula of gap_junction 1.0.0,
  and setting G_mf/G_ff there changes no bit.
conservation: G_cj = G_jc: a myocyte-fibroblast pair has I_0 = -I_1 bit for
  bit every step, and on the 6-cell network sum_c I_gap = 0 to rounding.
closed_form: a passive myocyte (g 10 nS, E 0, 100 pA injected) coupled by
  G_mf to a fibroblast clamped at -20 mV reaches V = (I + G_mf V_c)/(g + G_mf);
  a free fibroblast coupled by G_ff to one clamped at -20 mV reaches the root
  of C_f I_ion(V) = G_ff (V_c - V) (the paper's equations, bisection here).
unset: fibroblasts without G_mf_nS / G_ff_nS: exit 2, one line naming them.
bound: dt above C_f / sum_j G_fj of a fibroblast: exit 2, one line naming it.
edges_bad: out-of-range, self and repeated edges, edges on a grid: exit 2,
  one line with file:line:column.
random: random: {fraction, seed} selects round(f N) cells, the same on 1 and
  2 threads, another seed another set, nested in the fraction.
stim_region: a stimulus with a population and a region reaches exactly the
  population's cells inside the region; an empty intersection is refused.
"""
import os
import runpy
import re
import sys

import h5py
import numpy as np
from coupling_util import run_pipeline

case, cardem, modpath, work, src = sys.argv[1:6]
os.makedirs(work, exist_ok=True)
transcription = runpy.run_path(os.path.join(src, "studies", "fibroblast_iv.py"))["transcription"]  # the paper's equations


def run(text, *extra, expect=0, name=None):
    return run_pipeline(cardem, work, name or case, text, ["--threads", "1", "--module-path", modpath, *extra],
                        expect)


EDGES6 = "[[0, 1], [0, 2], [1, 3], [2, 3], [3, 4], [4, 5], [1, 4]]"


def network(fib_cells, D=50, G_mf=3, G_ff=7, dt=0.02, ms=20, extra_coupling=""):
    fib = ""
    if fib_cells:
        fib = f"""
    - {{module: fibroblast_maccannell2007, population: fib}}"""
    pops = f"""populations:
  fib: {{cells: {list(fib_cells)}}}
  myo: {{all_except: [fib]}}
""" if fib_cells else "populations:\n  myo: {all: true}\n"
    probes = "\n".join(f"  - {{label: c{c}, cell: {c}, fields: [Vm, I_gap], every_ms: {dt}}}" for c in range(6))
    return f"""
tissue: {{layout: cells, count: 6, edges: {EDGES6}}}
time: {{duration_ms: {ms}, dt_ms: {dt}}}
{pops}stages:
  coupling: {{module: gap_junction, D_nS: {D}{', G_mf_nS: %s, G_ff_nS: %s' % (G_mf, G_ff) if G_mf is not None else ''}{extra_coupling}}}
  ionic:
    - {{module: test_passive, population: myo, g_m_nS: 10, Cm_pF: 100, E_mV: -80}}{fib}
  mechanics: {{module: static_grid}}
stimuli:
  - {{name: inject, t_ms: 1, duration_ms: 5, amplitude_nA: 0.3, region: {{cells: [0]}}}}
probes:
{probes}
output: {{file: unused.h5}}
"""


def neighbours(edges, n):
    nb = [[] for _ in range(n)]
    for a, b in edges:
        nb[a].append(b)
        nb[b].append(a)
    return [sorted(x) for x in nb]


def traces(out, n=6):
    with h5py.File(out, "r") as f:
        V = np.array([f[f"probes/c{c}/Vm"][:] for c in range(n)])
        I = np.array([f[f"probes/c{c}/I_gap"][:] for c in range(n)])
    return V, I


def recompute(V, F, nb, D, G_mf, G_ff):
    """I_gap of step k from Vm after step k-1, in gap_junction's order."""
    n, T = V.shape
    out = np.zeros((n, T - 1))
    for k in range(1, T):
        v = [float(x) for x in V[:, k - 1]]
        for c in range(n):
            sm = sf = 0.0
            for j in nb[c]:
                if F[j]:
                    sf += v[j] - v[c]
                else:
                    sm += v[j] - v[c]
            if not any(F):
                out[c, k - 1] = D * sm  # gap_junction 1.0.0
            elif F[c]:
                out[c, k - 1] = G_mf * sm + G_ff * sf
            else:
                out[c, k - 1] = D * sm + G_mf * sf
    return out


def expect_bad(text, pattern, name):
    out, r, path = run(text, expect=2, name=name)
    lines = r.stderr.strip().splitlines()
    if len(lines) != 1 or not re.search(pattern, lines[0]):
        sys.exit(f"{case}/{name}: stderr {r.stderr!r} is not one line matching /{pattern}/")
    if os.path.exists(out):
        sys.exit(f"{case}/{name}: an output file was written")
    print(f"ok {name}: {lines[0]}")


edges = [tuple(map(int, e)) for e in re.findall(r"\[(\d+), (\d+)\]", EDGES6)]
nb = neighbours(edges, 6)

if case == "kinds_formula":
    fibs = (2, 3, 5)
    out, _, _ = run(network(fibs))
    V, I = traces(out)
    F = [c in fibs for c in range(6)]
    want = recompute(V, F, nb, 50.0, 3.0, 7.0)
    got = I[:, 1:]
    diff = np.max(np.abs(got - want))
    print(f"with fibroblasts {fibs}: {got.size} I_gap values, max |difference| {diff:.3g} pA, "
          f"max |I_gap| {np.max(np.abs(got)):.3g} pA, V range {V.min():.2f}..{V.max():.2f} mV")
    if not np.array_equal(got, want):
        sys.exit("FAIL: I_gap differs from sum G_cj (V_j - V_c) by kind")
    # without fibroblasts: D sum (V_j - V_c), and G_mf/G_ff change nothing
    out0, _, _ = run(network((), G_mf=None), name="nofib")
    V0, I0 = traces(out0)
    want0 = recompute(V0, [False] * 6, nb, 50.0, 0, 0)
    out1, _, _ = run(network((), G_mf=3, G_ff=7), name="nofib_set")
    V1, I1 = traces(out1)
    if not np.array_equal(I0[:, 1:], want0):
        sys.exit("FAIL: without fibroblasts I_gap is not D sum (V_j - V_c) bit for bit")
    if not (np.array_equal(V0, V1) and np.array_equal(I0, I1)):
        sys.exit("FAIL: G_mf_nS/G_ff_nS changed a pipeline without fibroblasts")
    print("without fibroblasts: D sum (V_j - V_c) bit for bit; G_mf/G_ff set or not: identical")

elif case == "conservation":
    pair = """
tissue: {layout: cells, count: 2, edges: [[0, 1]]}
time: {duration_ms: 50, dt_ms: 0.02}
populations:
  fib: {cells: [1]}
  myo: {all_except: [fib]}
stages:
  coupling: {module: gap_junction, D_nS: 600, G_mf_nS: 4, G_ff_nS: 4}
  ionic:
    - {module: test_passive, population: myo, g_m_nS: 10, Cm_pF: 100, E_mV: -80}
    - {module: fibroblast_maccannell2007, population: fib}
  mechanics: {module: static_grid}
stimuli:
  - {name: inject, t_ms: 1, duration_ms: 5, amplitude_nA: 0.3, region: {cells: [0]}}
probes:
  - {label: c0, cell: 0, fields: [Vm, I_gap]}
  - {label: c1, cell: 1, fields: [Vm, I_gap]}
output: {file: unused.h5}
"""
    out, _, _ = run(pair, name="pair")
    V, I = traces(out, 2)
    if not np.array_equal(I[0], -I[1]):
        sys.exit(f"FAIL: pair currents do not cancel: max |I0 + I1| {np.max(np.abs(I[0] + I[1]))}")
    print(f"pair: I_0 = -I_1 bit for bit over {I.shape[1]} samples (max |I| {np.max(np.abs(I)):.3f} pA)")
    out, _, _ = run(network((2, 3, 5)), name="net")
    V, I = traces(out)
    s = np.abs(I.sum(axis=0)) / np.maximum(np.abs(I).sum(axis=0), 1e-300)
    print(f"network: max |sum I_gap| / sum |I_gap| = {s.max():.3g}")
    if s.max() > 1e-12:
        sys.exit("FAIL: the network's gap currents do not sum to zero")

elif case == "closed_form":
    G, g, Iinj, Vc = 2.5, 10.0, 100.0, -20.0
    mf = f"""
tissue: {{layout: cells, count: 2, edges: [[0, 1]]}}
time: {{duration_ms: 400, dt_ms: 0.02}}
populations:
  fib: {{cells: [1]}}
  myo: {{all_except: [fib]}}
stages:
  coupling: {{module: gap_junction, D_nS: 600, G_mf_nS: {G}, G_ff_nS: 0}}
  ionic:
    - {{module: test_passive, population: myo, g_m_nS: {g}, Cm_pF: 100, E_mV: 0}}
    - {{module: fibroblast_maccannell2007, population: fib, clamp: on, V_clamp_mV: {Vc}}}
  mechanics: {{module: static_grid}}
stimuli:
  - {{name: inject, t_ms: 0, duration_ms: 400, amplitude_nA: {Iinj / 1000}, region: {{cells: [0]}}}}
probes:
  - {{label: c0, cell: 0, fields: [Vm, I_gap]}}
  - {{label: c1, cell: 1, fields: [Vm, I_gap]}}
output: {{file: unused.h5}}
"""
    out, _, _ = run(mf, name="mf")
    V, I = traces(out, 2)
    want = (Iinj + G * Vc) / (g + G)
    print(f"myocyte-fibroblast: V_m = {V[0, -1]:.6f} mV, closed form {want:.6f}; I_gap(f) = {I[1, -1]:.6f} pA, "
          f"G (V_m - V_c) = {G * (V[0, -1] - Vc):.6f}")
    if abs(V[0, -1] - want) > 1e-6 or abs(I[1, -1] - G * (V[0, -2] - Vc)) > 1e-9:
        sys.exit("FAIL: myocyte-fibroblast steady state differs from the closed form")
    Gff = 0.5
    ff = mf.replace("G_mf_nS: 2.5, G_ff_nS: 0", f"G_mf_nS: 0, G_ff_nS: {Gff}").replace(
        "- {module: test_passive, population: myo, g_m_nS: 10.0, Cm_pF: 100, E_mV: 0}",
        "- {module: fibroblast_maccannell2007, population: myo}").replace("amplitude_nA: 0.1", "amplitude_nA: 0")
    ff = ff.replace("time: {duration_ms: 400", "time: {duration_ms: 60000").replace("duration_ms: 400,", "duration_ms: 60000,")
    ff = ff.replace("dt_ms: 0.02", "dt_ms: 0.1")
    out, _, _ = run(ff, name="ff")
    V, I = traces(out, 2)
    lo, hi = -90.0, -20.0
    f = lambda v: 6.3 * transcription(v)[0]["fb_I_ion"] - Gff * (Vc - v)  # noqa: E731
    for _ in range(200):
        mid = 0.5 * (lo + hi)
        lo, hi = (mid, hi) if f(mid) < 0 else (lo, mid)
    print(f"fibroblast-fibroblast: V = {V[0, -1]:.5f} mV after 60 s, root of the equations {lo:.5f} mV")
    if abs(V[0, -1] - lo) > 0.01:
        sys.exit("FAIL: fibroblast-fibroblast steady state differs from the equations' root")

elif case == "unset":
    expect_bad(network((2, 3, 5), G_mf=None), r"unset\.yaml:\d+:\d+: .*3 fibroblast cells \(first: cell 2\) "
               r"but G_mf_nS and G_ff_nS are unset", "unset")
    expect_bad(network((2, 3, 5), G_mf=None, extra_coupling=", G_mf_nS: 2"), r"but G_ff_nS is unset", "unset_ff")

elif case == "bound":
    # fibroblast 3: neighbours 1 (myocyte), 2 (fibroblast), 4 (myocyte):
    # sum G = 2 G_mf + G_ff = 2 * 100 + 200 = 400 nS; 6.3 pF / 400 nS = 0.01575 ms
    expect_bad(network((2, 3, 5), G_mf=100, G_ff=200), r"dt = 0\.02 ms exceeds the explicit coupling bound dt <= "
               r"C_m / sum_j G_cj = 0\.01575 ms \(fibroblast cell 3: C_m 6\.3 pF, sum G 400 nS over 3 neighbours\)",
               "bound")
    run(network((2, 3, 5), G_mf=100, G_ff=200, dt=0.0125), name="bound_ok")
    print("ok bound_ok: dt 0.0125 ms runs")

elif case == "edges_bad":
    base = network(())
    expect_bad(base.replace(EDGES6, "[[0, 1], [1, 6]]"), r"edges_range\.yaml:2:\d+: tissue\.edges\[1\]: cell 6 is "
               r"outside the tissue's cells 0\.\.5", "edges_range")
    expect_bad(base.replace(EDGES6, "[[0, 1], [2, 2]]"), r"edges_self\.yaml:2:\d+: tissue\.edges\[1\] = \[2, 2\] joins "
               r"a cell to itself", "edges_self")
    expect_bad(base.replace(EDGES6, "[[0, 1], [1, 2], [1, 0]]"), r"edges_dup\.yaml:2:\d+: tissue\.edges\[2\] = \[1, 0\] "
               r"repeats tissue\.edges\[0\] \(line 2\)", "edges_dup")
    expect_bad(base.replace("{layout: cells, count: 6, edges: " + EDGES6 + "}",
                            "{layout: grid, cells_x: 3, cells_y: 2, edges: [[0, 1]]}"),
               r"edges_grid\.yaml:2:\d+: tissue\.edges is for layout 'cells'", "edges_grid")

elif case == "random":
    def scene(seed, frac=0.3):
        return f"""
tissue: {{layout: grid, cells_x: 30, cells_y: 20}}
time: {{duration_ms: 0.2, dt_ms: 0.1}}
populations:
  fib: {{random: {{fraction: {frac}, seed: {seed}}}}}
  myo: {{all_except: [fib]}}
stages:
  ionic:
    - {{module: test_passive, population: myo}}
    - {{module: fibroblast_maccannell2007, population: fib}}
output: {{file: unused.h5, snapshot_every_ms: 0.1, snapshot_fields: [fibroblast]}}
"""

    def chosen(seed, threads, frac=0.3):
        out, _, _ = run(scene(seed, frac), "--threads", str(threads), name=f"r{seed}_{threads}")
        with h5py.File(out, "r") as f:
            return f["fields/fibroblast"][-1, :].copy()
    a, b, c = chosen(5, 1), chosen(5, 2), chosen(6, 1)
    print(f"seed 5: {int(a.sum())} of {a.size} cells (want {round(0.3 * a.size)}); 2 threads same: "
          f"{np.array_equal(a, b)}; seed 6 shares {int((a * c).sum())} cells")
    if int(a.sum()) != round(0.3 * a.size) or not np.array_equal(a, b) or np.array_equal(a, c):
        sys.exit("FAIL: random selector")
    d = chosen(5, 1, frac=0.1)
    if int(d.sum()) != 60 or np.any(d > a):
        sys.exit("FAIL: fraction 0.1 of seed 5 is not 60 cells inside fraction 0.3's set")
    print("fraction 0.1 of seed 5: 60 cells, a subset of fraction 0.3 (nested densities)")
elif case == "stim_region":
    # a stimulus with a population and a region reaches the population's cells in the region only
    text = """
tissue: {layout: grid, cells_x: 30, cells_y: 20}
time: {duration_ms: 0.2, dt_ms: 0.1}
populations:
  fib: {random: {fraction: 0.3, seed: 5}}
  myo: {all_except: [fib]}
stages:
  ionic:
    - {module: test_passive, population: myo}
    - {module: fibroblast_maccannell2007, population: fib}
stimuli:
  - {name: s1, t_ms: 0, duration_ms: 0.2, amplitude_nA: 0.5, population: myo, region: {y_cells: [16, 20]}}
output: {file: unused.h5, snapshot_every_ms: 0.1, snapshot_fields: [fibroblast, I_stim]}
"""
    out, _, _ = run(text)
    with h5py.File(out, "r") as f:
        k = int(np.flatnonzero(np.isclose(f["fields/time_ms"][:], 0.1))[0])  # inside the pulse
        F = f["fields/fibroblast"][k, :] != 0
        S = f["fields/I_stim"][k, :]
    row = np.arange(600) // 30
    want = np.where((row >= 16) & ~F, 500.0, 0.0)
    print(f"stimulated {int((S != 0).sum())} cells: the {int((want != 0).sum())} myocytes of rows 16-19 "
          f"({int(((row >= 16) & F).sum())} fibroblasts there left out)")
    if not np.array_equal(S, want):
        sys.exit("FAIL: population + region did not select the population's cells in the region")
    expect_bad(text.replace("y_cells: [16, 20]", "cells: [%d]" % int(np.flatnonzero(F)[0])),
               r"stim_region_empty\.yaml:\d+:\d+: stimulus 's1': the region holds no cell of population 'myo'",
               "stim_region_empty")
else:
    sys.exit(f"unknown case {case}")
print(f"{case}: ok")
