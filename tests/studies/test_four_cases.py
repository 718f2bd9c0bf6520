#!/usr/bin/python3
"""four_cases.py on synthetic outputs of the four cases (--read), with
known answers: per case a fibres tissue whose /meta/pipeline_text names the
case (ionic set, sac stage, DEM setting), S2-counted activation of a known
class (synth.s2_activation), the S1 wave as a plane wave of known CV in
/analysis/activation@all, a plane wave across the fibres in CASE_across.h5,
probes 1 and 5 with AP trains of known period, V snapshots of a spiral
(fixed or drifting centre) or of plane waves (no tips), and strain fields
of known extremes. Checks that each number lands in its case's row and
column, the coarse-DEM note, the kept text outside the markers, the
commands of --dry-run (probe cells, S2 times, DEM settings) and one-line
errors (exit 2) for a missing case file and a file of another case.

usage: test_four_cases.py [CARDEM_PSD]   (default build/bin/cardem-psd)"""
import json
import os
import shutil
import sys

import numpy as np

from common import ROOT, bad_sub, module, ok, sub, workdir
import synth

PSD = sys.argv[1] if len(sys.argv) > 1 else os.path.join(ROOT, "build", "bin", "cardem-psd")
W = workdir()
P = lambda *name: os.path.join(W, *name)  # noqa: E731
D = P("runs")
os.makedirs(D)
fc = module("four_cases.py")

NX, NY, DUR = 100, 30, 300.0
T = synth.fibres(NX, NY, seed=5)
T.update(n=NX * NY, L=synth.L_UM, W=synth.W_UM)
S2_MASK = (T["ix"] < NX // 2) & (T["iy"] >= 7) & (T["iy"] < 15)
TIMES = np.arange(0.0, DUR + 1)
TP = np.arange(0.0, DUR + 0.05, 0.1)        # probes every 0.1 ms

# case: S2 time, class, CV along / across, probe periods 1 / 5 (ms; None: at rest),
# spiral (centre function, iso) or None (plane waves), strain extremes, DEM mass scale
CASE = {
    "M": dict(s2=150, cls="sustained_spiral", along=0.62, across=0.105, per=(25.0, 40.0), iso=-5.0,
              centre=lambda t: (803.0, 1537.0), fibre=(-2.8e-3, 1.1e-3), strain=(0.1551, 0.1580), mass=1),
    "E": dict(s2=160, cls="single_wave", along=0.58, across=0.101, per=(None, None), iso=-5.0, centre=None),
    "MR": dict(s2=110, cls="sustained_spiral", along=0.57, across=0.099, per=(20.0, 50.0), iso=-30.0,
               centre=lambda t: (600.0 + 2.0 * t, 1200.0 + 3.0 * t), fibre=(-1.2e-3, 4.0e-4),
               strain=(0.1570, 0.1584), mass=10000),
    "ER": dict(s2=120, cls="block", along=0.56, across=0.098, per=(16.0, 32.0), iso=-30.0,
               centre=lambda t: (900.0, 1700.0)),
}


def pipeline(case, c, nx=NX, ny=NY, across=False):
    ionic = "af3" if case in ("MR", "ER") else "control"
    em = case in ("M", "MR")
    mech = (f"{{module: dem, every_steps: 50, substeps: 11, mass_scale: {c['mass']}}}" if em and c["mass"] > 1
            else "{module: dem, every_steps: 10, substeps: 216}" if em else "{module: static_grid}")
    stim = ("  - {name: s1, t_ms: 1, duration_ms: 2, amplitude_nA: 2, region: {x_cells: [0, 8]}}\n" if across else
            f"  - {{name: s1, t_ms: 1, duration_ms: 2, amplitude_nA: 2, region: {{y_cells: [{ny - 3}, {ny}]}}}}\n"
            f"  - {{name: s2, t_ms: {c['s2']}, duration_ms: 2, amplitude_nA: 2, "
            f"region: {{x_cells: [0, {nx // 2}], y_cells: [7, 15]}}}}\n")
    analysis = ("{module: activation}" if across else
                f"[{{module: activation, t_start_ms: {c['s2']}}}, {{module: activation, population: all}}]")
    return (f"tissue: {{layout: fibres, cells_x: {nx}, cells_y: {ny}, seed: 1}}\n"
            f"time: {{duration_ms: {DUR:g}, dt_ms: 0.02}}\n"
            "populations:\n  all: {all: true}\n"
            "stages:\n  coupling: {module: gap_junction, D_nS: 55}\n"
            f"  ionic: {{module: colman2013, params: [ionic/colman2013/{ionic}.yaml]}}\n"
            + ("  sac: {module: sac}\n" if em else "")
            + f"  mechanics: {mech}\n  analysis: {analysis}\nstimuli:\n{stim}")


def train(period):
    if period is None:
        return np.full(TP.size, -80.0)
    return synth.ap_shape(2 * np.pi * TP / period)


def strain_field(lo, hi, seed):
    """Values inside (lo, hi) with the extremes at known snapshots and cells."""
    rng = np.random.default_rng(seed)
    v = rng.uniform(0.6 * lo + 0.4 * hi, 0.4 * lo + 0.6 * hi, (TIMES.size, NX * NY))
    v[100, 7], v[50, 9] = lo, hi
    return v


def make(case, c, directory=D):
    tf, tl, cnt = synth.s2_activation(T, S2_MASK, c["s2"], DUR, c["cls"])
    # s2_activation counts a pass every 180 ms; in these short runs a cell whose
    # last activation is >= 50 ms after its first has fired at least twice
    cnt = np.where(tl - tf >= 50, np.maximum(cnt, 2), cnt)
    if c["cls"] == "sustained_spiral":  # the rotor passes once per period (the probes' slower one, below)
        cnt = np.maximum(cnt, 1 + np.floor((tl - tf) / c["per"][1]))
    if c["centre"] is None:
        vm = synth.plane_wave_vm(T, TIMES, -90.0, 0.5, 200.0)
    else:
        # down 0.8: V stays above the isovalue for a wide band, as a real plateau does
        # (a narrow band above -5 mV has all four classes within r along the whole arm)
        vm = synth.spirals(T, TIMES, [(c["centre"], +1)], 50.0, 1200.0, v_core=c["iso"], down=0.8)
    fields = {}
    if "fibre" in c:
        fields = {"fibre_strain": (strain_field(*c["fibre"], 1), "1"), "strain": (strain_field(*c["strain"], 2), "1")}
    path = os.path.join(directory, f"{case}.h5")
    synth.write(path, T, tf, tl, cnt, vm=vm, times=TIMES, pipeline=pipeline(case, c), duration_ms=DUR,
                t_start=c["s2"], fields=fields)
    synth.add_activation(path, "activation@all", synth.plane_wave(T, c["along"], -90.0, t0=2.0))
    synth.add_probes(path, {lab: (cell, TP, {"Vm": train(p)})
                            for lab, cell, p in (("1", 2275, c["per"][0]), ("5", 775, c["per"][1]))})
    Tx = synth.fibres(50, 20, seed=6)
    synth.write(os.path.join(directory, f"{case}_across.h5"), Tx, synth.plane_wave(Tx, c["across"], 0.0, t0=2.0),
                pipeline=pipeline(case, c, 50, 20, across=True), duration_ms=130.0)


for case, c in CASE.items():
    make(case, c)

# 1. The table from known inputs: every number in its row and column.
out = P("tissue.md")
with open(out, "w") as fh:
    fh.write("# kept title\n\nhand-written text before\n\n" + fc.BEGIN + "\nold table\n" + fc.END + "\n\nand after\n")
ok("four_cases.py", "--read", D, "--out", out, "--json", P("four.json"), "--psd", PSD, "--fig-dir", P("figs"))
doc = open(out).read()
assert doc.startswith("# kept title\n\nhand-written text before\n\n" + fc.BEGIN) and doc.endswith(fc.END + "\n\nand after\n")
assert "old table" not in doc
rows = {ln.split("|")[1].strip().strip("*"): [x.strip() for x in ln.split("|")[2:-1]]
        for ln in doc[:doc.index("Cross-checks")].splitlines() if ln.startswith("| **")}
assert list(rows) == ["M", "E", "MR", "ER"], list(rows)
res = {r["case"]: r for r in json.load(open(P("four.json")))["cases"]}
for case, c in CASE.items():
    row, r = rows[case], res[case]
    assert row[0] == f"{c['s2']:g}", (case, row[0])
    assert row[1].startswith(c["cls"].replace("_", " ") + " ("), (case, row[1])
    # CV: the paper method is exact on a plane wave
    assert abs(r["cv_along"]["paper_m_s"] - c["along"]) < 1e-9 and row[2] == f"{c['along']:.4f}", (case, row[2])
    assert abs(r["cv_across"]["paper_m_s"] - c["across"]) < 1e-9 and row[3] == f"{c['across']:.4f}", (case, row[3])
    # DF over the middle half of the run (75-225 ms), probes 1 and 5 in their own columns
    assert r["window_ms"] == [75.0, 225.0], r["window_ms"]
    for k, (lab, per) in enumerate(zip(("1", "5"), c["per"])):
        got = r["psd"][lab]
        if per is None:
            assert row[4 + k] == "— (no beat in window)", (case, lab, row[4 + k])
            continue
        assert abs(got["DF_Hz"] - 1000.0 / per) < 0.02 * 1000.0 / per, (case, lab, got["DF_Hz"], per)
        assert abs(got["CL_Hz"] - 1000.0 / per) < 1e-3 * 1000.0 / per, (case, lab, got["CL_Hz"], per)
        assert row[4 + k] == f"{got['DF_Hz']:.2f}", (case, lab, row[4 + k])
    # tips: one long track per spiral (from S2 on), none for plane waves
    A = r["tips"]["A"]
    assert r["tips"]["iso_mV"] == c["iso"] and r["tips"]["t0_ms"] == c["s2"], r["tips"]
    if c["centre"] is None:
        assert A["tracks_long"] == 0 and row[6:10] == ["0", "—", "—", "—"], (case, A, row[6:10])
    else:
        lg = A["longest"]
        life = DUR - c["s2"]
        assert A["tracks_long"] == 1 and row[6] == "1" and abs(lg["lifetime_ms"] - life) <= 1, (case, A)
        (x0, y0), (x1, y1) = c["centre"](c["s2"]), c["centre"](DUR)
        assert abs(lg["drift_x_um"] - (x1 - x0)) < synth.L_UM and abs(lg["drift_y_um"] - (y1 - y0)) < synth.L_UM, lg
        assert row[8] == f"{lg['drift_x_um'] / 1000:+.2f}, {lg['drift_y_um'] / 1000:+.2f}", (case, row[8])
        assert row[7] == f"{A['mean_speed_m_s']:.3f}" and row[9] == f"{lg['meander_area_mm2']:.2f}", (case, row)
        v = np.hypot(x1 - x0, y1 - y0) / life / 1000.0      # m/s of the centre
        assert abs(A["mean_speed_m_s"] - v) < 0.02, (case, A["mean_speed_m_s"], v)
    # strain: the known extremes, the coarse DEM flagged
    if "fibre" in c:
        lo, hi = c["fibre"]
        s = r["strain"]["fibre_strain"]
        assert s["min"] == lo and s["max"] == hi and s["t_min_ms"] == 100 and s["t_max_ms"] == 50, s
        want = f"{lo:.2e} .. {hi:.2e}" + (" (coarse DEM²)" if c["mass"] > 1 else "")
        assert row[10] == want, (case, row[10], want)
        assert r["strain"]["strain"]["min"] == c["strain"][0], r["strain"]["strain"]
    else:
        assert row[10] == "— (no mechanics)", (case, row[10])
assert "mass x 10000, every 50 steps" in doc, "coarse-DEM note missing"
# real-mass M: its fibre strain map; coarse MR: the cell strain instead
for name in ("M_vm", "M_tips", "M_fibre_strain", "MR_strain", "ER_vm", "probes_psd"):
    png = P("figs", f"tissue_four_small_{name}.png")
    assert os.path.getsize(png) > 1000 and f"]({os.path.relpath(png, W)})" in doc, name
assert not os.path.exists(P("figs", "tissue_four_small_MR_fibre_strain.png"))

# 2. Another window; a subset of the cases; a new file gets the markers.
ok("four_cases.py", "--read", D, "--out", P("sub.md"), "--psd", PSD, "--no-figures", "--cases", "ER,M",
   "--window", "100,300", "--json", P("sub.json"))
sub_doc = open(P("sub.md")).read()
assert sub_doc.startswith("# Tissue: the four cases") and fc.BEGIN in sub_doc and "window 100-300 ms" in sub_doc
assert [r["case"] for r in json.load(open(P("sub.json")))["cases"]] == ["M", "ER"]

# 3. One-line errors, exit 2.
E2 = P("missing")
os.makedirs(E2)
for f in ("M.h5", "M_across.h5", "E.h5", "E_across.h5", "MR.h5", "MR_across.h5", "ER_across.h5"):
    shutil.copy(os.path.join(D, f), E2)
bad_sub("four_cases.py", "--read", E2, "--out", P("x.md"), "--psd", PSD, want=(os.path.join(E2, "ER.h5"), "no such file"))
os.remove(os.path.join(E2, "E_across.h5"))
bad_sub("four_cases.py", "--read", E2, "--cases", "E", "--out", P("x.md"), "--psd", PSD,
        want=("E_across.h5", "across the fibres"))
shutil.copy(os.path.join(D, "M.h5"), os.path.join(E2, "E.h5"))
shutil.copy(os.path.join(D, "E_across.h5"), E2)
bad_sub("four_cases.py", "--read", E2, "--cases", "E", "--out", P("x.md"), "--psd", PSD, "--no-figures",
        want=("E.h5", "case M", "not E"))
bad_sub("four_cases.py", "--read", D, "--cases", "M,X", "--out", P("x.md"), want=("--cases", "X"))
bad_sub("four_cases.py", "--read", D, "--window", "300,100", "--out", P("x.md"), want=("--window",))
bad_sub("four_cases.py", "--read", D, "--cases", "E", "--out", P("x.md"), "--psd", P("nope"), "--no-figures",
        want=("--psd", "no such executable"))
assert not os.path.exists(P("x.md"))

# 4. --dry-run: the study's commands without cardem.
p = sub("four_cases.py", "--size", "full", "--dry-run", "--dir", P("full"), "--s2", "ER=130")
assert p.returncode == 0, p.stderr
cmds = p.stdout.strip().splitlines()
assert len(cmds) == 8 and all(c.split()[1] == "run" for c in cmds), cmds
main = {c.split("--output ")[1].split()[0].rsplit("/", 1)[1]: c for c in cmds}
assert set(main) == {f"{k}{s}.h5" for k in CASE for s in ("", "_across")}, list(main)
small = {k: fc.small_s2(k) for k in CASE}
for k in CASE:
    m, x = main[f"{k}.h5"], main[f"{k}_across.h5"]
    assert f"pipelines/tissue/{k}.yaml" in m and "time.duration_ms=4000" in m, m
    # full: the pipeline's own S2 (E.yaml's 205 ms; ER's from --s2), its region not overridden
    full_pipe = os.path.join(ROOT, "pipelines", "tissue", f"{k}.yaml")
    own = fc.s2_time(fc.load_pipeline(full_pipe), full_pipe)
    assert f"stimuli.1.t_ms={130 if k == 'ER' else own:g}" in m and "stimuli.1.region" not in m, (k, m)
    assert "cell: 360300" in m and "cell: 120900" in m and "cell: 240600" in m, m     # probes 1, 5, 3
    assert ("mass_scale" in m) is False and ("mass_scale=10000" in x) is (k in ("M", "MR")), (k, x)
    assert "stimuli.1=~" in x and "tissue.cells_x=600" in x and "x_cells: [0, 8]" in x, x
p = sub("four_cases.py", "--size", "full", "--dry-run", "--coarse-dem", "--cases", "M")
assert p.returncode == 0 and "mass_scale=10000" in p.stdout.splitlines()[0], p.stdout
# the small pipelines' probes sit where probe_cells() puts them, S2 a number
for k in CASE:
    tree = fc.load_pipeline(os.path.join(ROOT, fc.SIZES["small"]["pipeline"].format(case=k)))
    have = {pr["label"]: pr["cell"] for pr in tree["probes"]}
    assert have == fc.probe_cells(tree["tissue"]["cells_x"], tree["tissue"]["cells_y"]), (k, have)
    assert fc.case_of(tree) == k and small[k] > 0, k
# the DF window of a re-entry that ended: clipped at the last activation, at least MIN_DF_WINDOW_MS when
# S2 leaves room, never before S2 + 100 ms; other classes and re-entries over before the window keep it
W0 = (1000.0, 3000.0)
for cls, last, s2, want in (("transient_reentry", 1986.9, 190.0, (1000.0, 1987.0)),
                            ("transient_reentry", 1200.0, 190.0, (800.0, 1200.0)),
                            ("transient_reentry", 1200.0, 950.0, (1000.0, 1200.0)),
                            ("transient_reentry", 1020.0, 190.0, W0), ("transient_reentry", 3999.0, 190.0, W0),
                            ("single_wave", 1500.0, 190.0, W0), ("sustained_spiral", 2500.0, 190.0, W0)):
    got = fc.df_window(W0, cls, {"last_activation_ms": last}, s2)
    assert got == want, (cls, last, s2, got, want)
print("four_cases.py: ok")
shutil.rmtree(W) if not os.environ.get("KEEP") else print(W)
