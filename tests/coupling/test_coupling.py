#!/usr/bin/python3
"""gap_junction and static_grid on cases with known answers.

usage: test_coupling.py CASE CARDEM TEST_MODULE_DIR WORKDIR

cable_along, cable_across: a passive chain (test_passive: g_m = 10 nS,
  C_m = 100 pF) fed 100 pA at cell 0 reaches the discrete cable's steady
  state V_n = A cosh((N - 1/2 - n) mu), cosh mu = 1 + g/(2D), with A from
  D (V_1 - V_0) - g V_0 + I = 0 (sealed end: ghost V_N = V_{N-1}). Checks
  the sign and size of D, one D per pair, and the graph along and across.
conservation: sum of I_gap over the tissue is zero (pairs cancel).
d_zero: D = 0 couples nothing: V_0 = I/g, the rest at rest.
isolated: cells without neighbours (layout cells) run, I_gap = 0.
unstable: dt above C_m / (D k_max) is refused: exit 2, one line naming the bound.
threads: a CRN fibre tissue gives the same bits on 1 and 2 threads.
threads_simd: so does colman2013's vector step (a split inside a group of
  4); against simd: off within rounding; simd: fast is refused.
plane_wave: colman2013 tissue, plane waves along and across: CV range, anisotropy.
"""
import math
import os
import subprocess
import sys

import h5py
import numpy as np
from coupling_util import run_pipeline

case, cardem, modpath, work = sys.argv[1:5]
os.makedirs(work, exist_ok=True)


def run(text, *extra, expect=0):
    out, r, _ = run_pipeline(cardem, work, case, text, ["--module-path", modpath, *extra], expect)
    return out, r


def passive(tissue, D, n_steps_ms=300.0, dt=0.02, stim_cell=0, amp_nA=0.1):
    return f"""
tissue: {tissue}
time: {{duration_ms: {n_steps_ms}, dt_ms: {dt}}}
stages:
  coupling: {{module: gap_junction, D_nS: {D}}}
  ionic: {{module: test_passive, g_m_nS: 10, Cm_pF: 100, E_mV: 0}}
  mechanics: {{module: static_grid}}
stimuli:
  - {{name: inject, t_ms: 0, duration_ms: {n_steps_ms}, amplitude_nA: {amp_nA}, region: {{cells: [{stim_cell}]}}}}
output: {{file: unused.h5, snapshot_every_ms: {n_steps_ms}, snapshot_fields: [Vm, I_gap]}}
"""


def last(out, name):
    with h5py.File(out, "r") as f:
        return f["/fields/" + name][-1, :]


def cable(N, D, g=10.0, I=100.0):
    mu = math.acosh(1 + g / (2 * D))
    n = np.arange(N)
    shape = np.cosh((N - 0.5 - n) * mu)
    A = I / (g * shape[0] - D * (shape[1] - shape[0]))
    return A * shape


if case in ("cable_along", "cable_across"):
    N, D = 40, 600.0
    tissue = ("{layout: fibres, cells_x: 1, cells_y: 40, seed: 3}" if case == "cable_along"
              else "{layout: grid, cells_x: 40, cells_y: 1}")
    # the injected cell: the bottom of the fibre (cell 0) / the left end
    out, _ = run(passive(tissue, D, n_steps_ms=400.0))
    V = last(out, "Vm")
    want = cable(N, D)
    err = np.max(np.abs(V - want)) / np.max(np.abs(want))
    print(f"{case}: V_0 = {V[0]:.6f} mV (closed form {want[0]:.6f}), V_39 = {V[-1]:.6f} ({want[-1]:.6f}), "
          f"max relative error {err:.2e}")
    # the slowest mode decays as exp(-t g / C_m) at worst: after 400 ms, e^-40
    assert err < 1e-9, err
elif case == "conservation":
    out, _ = run(passive("{layout: fibres, cells_x: 12, cells_y: 10, seed: 9}", 600.0, n_steps_ms=5.0,
                         stim_cell=55))
    Ig = last(out, "I_gap")
    print(f"conservation: sum I_gap = {Ig.sum():.3e} pA, max |I_gap| = {np.abs(Ig).max():.3e} pA")
    assert abs(Ig.sum()) < 1e-12 * np.abs(Ig).max() * Ig.size, Ig.sum()
    assert np.abs(Ig).max() > 1.0
elif case == "d_zero":
    out, _ = run(passive("{layout: fibres, cells_x: 6, cells_y: 5, seed: 1}", 0.0, n_steps_ms=400.0))
    V = last(out, "Vm")
    print(f"d_zero: V_0 = {V[0]:.9f} mV (I/g = 10), others max |V| = {np.abs(V[1:]).max():.3e}")
    assert abs(V[0] - 10.0) < 1e-9 and np.abs(V[1:]).max() == 0.0
elif case == "isolated":
    text = """
tissue: {layout: cells, count: 3}
time: {duration_ms: 20, dt_ms: 0.02}
stages:
  coupling: {module: gap_junction}
  ionic: {module: courtemanche1998}
  mechanics: {module: static_grid}
  analysis: {module: activation}
stimuli:
  - {name: s1, t_ms: 1, duration_ms: 2, amplitude_nA: 2, region: {cells: [1]}}
output: {file: unused.h5, snapshot_every_ms: 20, snapshot_fields: [I_gap]}
"""
    out, _ = run(text)
    with h5py.File(out, "r") as f:
        cnt = f["/analysis/activation/count"][:]
        ig = f["/fields/I_gap"][:]
    print(f"isolated: activations per cell {cnt.tolist()}, max |I_gap| {np.abs(ig).max()}")
    assert cnt.tolist() == [0.0, 1.0, 0.0] and np.abs(ig).max() == 0.0
elif case == "unstable":
    # fibres: k_max = 6 -> bound 100 / (600 * 6) = 0.02778 ms
    out, r = run(passive("{layout: fibres, cells_x: 8, cells_y: 6, seed: 2}", 600.0, n_steps_ms=1.0, dt=0.04),
                 expect=2)
    msg = r.stderr.strip()
    print("unstable:", msg)
    assert len(msg.splitlines()) == 1, msg
    assert "coupling bound" in msg and "0.02778" in msg and "lower time.dt_ms or D_nS" in msg, msg
    assert not os.path.exists(out)
    # with stability: warn it runs (for convergence studies)
    run(passive("{layout: fibres, cells_x: 8, cells_y: 6, seed: 2}", 600.0, n_steps_ms=1.0, dt=0.04),
        "--set", "stages.coupling.stability=warn")
elif case == "threads":
    text = """
tissue: {layout: fibres, cells_x: 40, cells_y: 30, seed: 5}
time: {duration_ms: 20, dt_ms: 0.02}
stages:
  coupling: {module: gap_junction}
  ionic: {module: courtemanche1998}
  mechanics: {module: static_grid}
  analysis: {module: activation}
stimuli:
  - {name: s1, t_ms: 1, duration_ms: 2, amplitude_nA: 2, region: {y_cells: [24, 30]}}
output: {file: unused.h5, snapshot_every_ms: 5, snapshot_fields: [Vm, I_gap]}
"""
    res = []
    for th in ("1", "2"):
        out, _ = run(text, "--threads", th)
        with h5py.File(out, "r") as f:
            res.append((f["/fields/Vm"][:], f["/analysis/activation/t_first_ms"][:]))
        os.rename(out, out + th)
    same = np.array_equal(res[0][0], res[1][0]) and np.array_equal(res[0][1], res[1][1], equal_nan=True)
    print(f"threads: Vm snapshots and activation times bit-identical on 1 and 2 threads: {same}")
    assert same
    assert np.isfinite(res[0][1]).sum() > 0.5 * res[0][1].size  # the wave got somewhere
elif case == "threads_simd":
    # colman2013's vector steps (simd: avx2, 4 cells per vector; avx512, 8;
    # auto, the widest the CPU has): 1230 cells, so 2 threads split the
    # population at cell 615, inside a group of 4 and of 8; the cut group
    # goes through a lane buffer, and every cell must keep its bits. Against
    # simd: off the differences are rounding-sized (docs/performance.md,
    # "SIMD across cells"); an unknown value is refused, and so is a width
    # the CPU lacks.
    text = """
tissue: {layout: fibres, cells_x: 41, cells_y: 30, seed: 5}
time: {duration_ms: 20, dt_ms: 0.02}
stages:
  coupling: {module: gap_junction, D_nS: 600}
  ionic: {module: colman2013}
  mechanics: {module: static_grid}
  analysis: {module: activation}
stimuli:
  - {name: s1, t_ms: 1, duration_ms: 2, amplitude_nA: 2, region: {y_cells: [24, 30]}}
output: {file: unused.h5, snapshot_every_ms: 1, snapshot_fields: [Vm], snapshot_precision: double}
"""
    with open("/proc/cpuinfo") as f:
        flags = next((ln.split() for ln in f if ln.startswith("flags")), [])
    has = {"avx2": "avx2" in flags and "fma" in flags}
    has["avx512"] = has["avx2"] and "avx512f" in flags and "avx512dq" in flags
    widest = "avx512" if has["avx512"] else "avx2" if has["avx2"] else None
    res = {}
    for simd, th in (("off", "1"), ("auto", "1"), ("auto", "2"), ("avx2", "1"), ("avx2", "2"),
                     ("avx512", "1"), ("avx512", "2")):
        if simd in has and not has[simd]:
            _, r = run(text, "--set", "stages.ionic.simd=" + simd, expect=2)
            msg = r.stderr.strip()
            print(f"threads_simd: simd {simd} on a CPU without it, refused: {msg}")
            assert "simd: " + simd in msg and "lacks" in msg, msg
            continue
        out, _ = run(text, "--threads", th, "--set", "stages.ionic.simd=" + simd)
        with h5py.File(out, "r") as f:
            res[simd + th] = (f["/fields/Vm"][:], f["/analysis/activation/t_first_ms"][:])
    v0, a0 = res["off1"]
    assert np.isfinite(a0).sum() > 0.5 * a0.size  # the wave got somewhere
    for simd in ("auto", "avx2", "avx512"):
        if simd + "1" not in res:
            continue
        (v1, a1), (v2, a2) = res[simd + "1"], res[simd + "2"]
        same = np.array_equal(v1, v2) and np.array_equal(a1, a2, equal_nan=True)
        print(f"threads_simd: simd {simd}, Vm snapshots and activation times bit-identical on 1 and 2 threads: {same}")
        assert same
        dv, da = np.max(np.abs(v1 - v0)), np.nanmax(np.abs(a1 - a0))
        print(f"threads_simd: simd {simd} vs off, max |dVm| {dv:.2e} mV, max |d t_act| {da:.2e} ms")
        assert np.array_equal(np.isnan(a1), np.isnan(a0))
        assert dv < 1e-9 and da < 1e-9, (dv, da)  # measured 2.2e-13 mV, 8.9e-16 ms
        assert dv > 0.0, f"simd {simd} gave the scalar bits: the vector step did not run"
    if widest:
        same = all(np.array_equal(x, y, equal_nan=True) for x, y in zip(res["auto1"], res[widest + "1"]))
        print(f"threads_simd: simd auto is {widest}: {same}")
        assert same
    _, r = run(text, "--set", "stages.ionic.simd=fast", expect=2)
    msg = r.stderr.strip()
    print("threads_simd: refused:", msg)
    assert all(w in msg for w in ("simd", "off", "auto", "avx2", "avx512")), msg
elif case == "plane_wave":
    # The small E pipeline (colman2013 control, D = 600 nS, study layout),
    # from the model's own initial state so no paced file is needed: a
    # plane wave along (60 x 60 cells, S1 to the top 8 rows) and across
    # (120 x 12, S1 to the left 8 fibres). Every cell activates once; CV is
    # in the physiological range and the anisotropy near the cell aspect
    # ratio (Brocklehurst et al.: about 6:1; measured 5.6 at full size).
    src = os.path.join(os.path.dirname(os.path.abspath(__file__)), "..", "..")
    pipe = os.path.join(src, "pipelines", "tissue", "E_small.yaml")
    cvs = {}
    for d, sets in (("along", ["tissue.cells_x=60", "tissue.cells_y=60", "stimuli.0.region.y_cells=[52,60]",
                               "time.duration_ms=30"]),
                    ("across", ["tissue.cells_x=120", "tissue.cells_y=12", "stimuli.0.region=~",
                                "stimuli.0.region.x_cells=[0,8]", "time.duration_ms=40"])):
        out = os.path.join(work, f"plane_{d}.h5")
        args = [cardem, "run", pipe, "--quiet", "--output", out, "--set", "stages.ionic.initial_state=~",
                "--set", "output.snapshot_fields=~", "--set", "output.snapshot_every_ms=~"]
        for x in sets:
            args += ["--set", x]
        r = subprocess.run(args, capture_output=True, text=True)
        assert r.returncode == 0, r.stderr
        with h5py.File(out, "r") as f:
            cnt = f["/analysis/activation/count"][:]
        assert np.all(cnt == 1), f"{d}: activation counts {np.unique(cnt)}"
        cv = subprocess.run(["/usr/bin/python3", "-m", "cardem.cv", out, "--direction", d, "--json"],
                            capture_output=True, text=True)
        assert cv.returncode == 0, cv.stderr
        import json
        fit = json.loads(cv.stdout)["fit"]
        cvs[d] = 1e-3 / abs(fit["b_ms_per_um"] if d == "along" else fit["a_ms_per_um"])
    ratio = cvs["along"] / cvs["across"]
    print(f"plane_wave: CV along {cvs['along']:.4f} m/s, across {cvs['across']:.4f} m/s, anisotropy {ratio:.2f}")
    assert 0.4 < cvs["along"] < 0.8 and 0.06 < cvs["across"] < 0.15 and 4.5 < ratio < 7.0, cvs
else:
    sys.exit("unknown case " + case)
