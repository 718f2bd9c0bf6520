#!/usr/bin/python3
"""cardem.io on the output metadata of format 2.0, in a file written here
with h5py in that layout (no pipeline text, so nothing can come from a
re-evaluated pipeline): /meta format_version "2.0", /meta/populations/NAME
(n_cells, cell_ranges), /meta/stimuli/NAME (amplitude_nA, n_cells,
cell_ranges, pulse_start_ms, pulse_duration_ms), /meta/modules/STAGE:MODULE
(dt_ms, population, cell_ranges). Checked: the cells of every group as
index arrays, the pulses as run, the stimulated cells that cv excludes,
s2_search's S2 cells and time, a n_cells that disagrees with the ranges
refused in one line; a file before 2.0 read through its pipeline; and, given
CARDEM, a real run with populations and a stimulus with population and
region: its ranges and pulses equal the re-evaluation of its own pipeline."""
import json
import os
import sys

import h5py
import numpy as np

import synth
from common import ok, workdir
from cardem import UserError, io, s2_search

W = workdir()
nx, ny = 30, 20
T = synth.fibres(nx, ny, seed=5)
T.update(n=nx * ny, L=synth.L_UM, W=synth.W_UM)
n = nx * ny


def ranges(cells):
    """Sorted, merged half-open rows of an index set."""
    c = np.unique(cells)
    br = np.nonzero(np.diff(c) != 1)[0]
    starts = np.concatenate([[c[0]], c[br + 1]])
    ends = np.concatenate([c[br] + 1, [c[-1] + 1]])
    return np.column_stack([starts, ends]).astype(np.int64)


def group(g, cells, **attrs):
    g.create_dataset("cell_ranges", data=ranges(cells))
    g.attrs["n_cells"] = len(np.unique(cells))
    for k, v in attrs.items():
        g.attrs[k] = v


# S1: the bottom rows of fibres (cells 0..2 nx-1), two pulses; S2: a block of fibres 10-14 in rows 8-11
s1 = np.arange(2 * nx)
s2 = np.array([iy * nx + ix for iy in range(8, 12) for ix in range(10, 15)])
fib = np.array([5, 6, 7, 40, 41, 300])
myo = np.setdiff1d(np.arange(n), fib)
t_first = synth.plane_wave(T, 0.5, 90.0, t0=3.0)   # up the fibres from y = 0


def write_v2(path, fib_n=None):
    synth.write(path, T, t_first, duration_ms=400.0)
    with h5py.File(path, "a") as f:
        m = f["meta"]
        m.attrs["format_version"] = "2.0"
        group(m.create_group("populations/myo"), myo)
        group(m.create_group("populations/fib"), fib)
        if fib_n is not None:
            m["populations/fib"].attrs["n_cells"] = fib_n
        for name, cells, starts, amp in (("s1", s1, [0.0, 250.0], 2.0), ("s2", s2, [310.5], 4.0)):
            g = m.create_group("stimuli/" + name)
            group(g, cells, amplitude_nA=amp)
            g.create_dataset("pulse_start_ms", data=np.array(starts))
            g.create_dataset("pulse_duration_ms", data=np.full(len(starts), 2.0))
        group(m.create_group("modules/ionic:colman2013"), myo, dt_ms=0.02, population="myo")
        group(m.create_group("modules/ionic:fibroblast_maccannell2007"), fib, dt_ms=0.02, population="fib")


write_v2(W + "/v2.h5")
with io.open_run(W + "/v2.h5") as run:
    f = run.h5
    assert io.format_version(f) == (2, 0)
    pops = run.populations()
    assert sorted(pops) == ["fib", "myo"] and np.array_equal(pops["fib"], fib) and np.array_equal(pops["myo"], myo)
    st = run.stimuli()
    assert np.array_equal(st["s1"]["cells"], s1) and np.array_equal(np.sort(st["s2"]["cells"]), np.sort(s2)), st
    assert list(st["s1"]["pulse_start_ms"]) == [0.0, 250.0] and list(st["s2"]["pulse_duration_ms"]) == [2.0]
    assert st["s2"]["amplitude_nA"] == 4.0
    mods = run.modules()
    assert mods["ionic:fibroblast_maccannell2007"]["population"] == "fib"
    assert mods["ionic:colman2013"]["dt_ms"] == 0.02 and np.array_equal(mods["ionic:colman2013"]["cells"], myo)
    # S1's cells are stimulated before they activate (the wave starts at 3 ms on y = 0; S1 at 0 ms); S2's
    # pulse at 310.5 ms comes after every activation of the plane wave, so its cells are not
    stim = io.stimulated_before_activation(f, t_first)
    assert np.array_equal(np.nonzero(stim)[0], s1), np.nonzero(stim)[0]
    mask, t_s2 = s2_search.s2_of_output(f, W + "/v2.h5", n)
    assert t_s2 == 310.5 and np.array_equal(np.nonzero(mask)[0], np.sort(s2))
assert np.array_equal(io.cells_of_ranges([[0, 3], [7, 9]]), [0, 1, 2, 7, 8])
assert io.cells_of_ranges(np.zeros((0, 2))).size == 0

# cv excludes the S1 cells (and a margin around them) from the 2.0 ranges alone
r = json.loads(ok("cv", W + "/v2.h5", "--json"))
assert r["stim_exclusion"] == "on" and r["stimulated_cells"] == s1.size, r
assert abs(r["fit"]["axis_cv_m_s"] - 0.5) < 1e-6, r["fit"]

# a file whose n_cells disagrees with its ranges: one line naming the file and the group
write_v2(W + "/bad.h5", fib_n=7)
with io.open_run(W + "/bad.h5") as run:
    try:
        run.populations()
        raise AssertionError("n_cells 7 for 6 cells accepted")
    except UserError as e:
        assert "bad.h5" in str(e) and "meta/populations/fib" in str(e) and "n_cells 7" in str(e), e

# before 2.0: the same S1 cells from the run's pipeline (x_cells/y_cells selector), first pulse at its start_ms
pipe = f"""tissue: {{layout: fibres, cells_x: {nx}, cells_y: {ny}}}
stimuli:
  - {{name: s1, region: {{x_cells: [0, {nx}], y_cells: [0, 2]}}, start_ms: 0, period_ms: 250, count: 2}}
"""
synth.write(W + "/v1.h5", T, t_first, pipeline=pipe, duration_ms=400.0)
with io.open_run(W + "/v1.h5") as run:
    assert io.format_version(run.h5) == (1, 0)
    st = run.stimuli()
    assert np.array_equal(st["s1"]["cells"], s1) and list(st["s1"]["pulse_start_ms"]) == [0.0, 250.0], st
    assert np.array_equal(np.nonzero(io.stimulated_before_activation(run.h5, t_first))[0], s1)
print("ok: format 2.0 populations, stimuli (cells, pulses), modules read from their ranges; stimulated cells, "
      "S2 cells and time from them; a wrong n_cells refused in one line; a file before 2.0 through its pipeline")

# a real format 2.0 file of the built cardem (when given): its ranges and the legacy re-evaluation of its own
# pipeline agree on every population and stimulus
if len(sys.argv) > 1:
    import subprocess
    from cardem import _legacy_meta
    src = os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(__file__))))
    out = W + "/real.h5"
    r = subprocess.run([sys.argv[1], "run", os.path.join(src, "pipelines", "tissue", "E_small.yaml"), "--quiet",
                        "--threads", "1", "--output", out, "--set", "stages.ionic.initial_state=~",
                        "--set", "tissue.cells_x=10", "--set", "tissue.cells_y=40", "--set", "time.duration_ms=12",
                        "--set", "populations={left: {x_cells: [0, 4]}, rest: {all_except: [left]}}",
                        "--set", "stimuli=[{name: s1, start_ms: 1, period_ms: 5, count: 2, duration_ms: 2, "
                        "amplitude_nA: 2, region: {y_cells: [32, 40]}}, {name: s2, t_ms: 6, duration_ms: 1, "
                        "amplitude_nA: 3, population: left, region: {y_cells: [0, 10]}}]"],
                       capture_output=True, text=True)
    assert r.returncode == 0, r.stderr
    with io.open_run(out) as run:
        f = run.h5
        assert io.format_version(f) >= (2, 0), io.format_version(f)
        new, old = run.stimuli(), _legacy_meta.stimuli(f, io.centres(f))
        assert sorted(new) == sorted(old) == ["s1", "s2"], (new, old)
        for k in new:
            assert np.array_equal(new[k]["cells"], old[k]["cells"]), k
            assert np.array_equal(new[k]["pulse_start_ms"], old[k]["pulse_start_ms"]), k
        assert list(new["s1"]["pulse_start_ms"]) == [1.0, 6.0] and new["s2"]["amplitude_nA"] == 3.0
        assert new["s2"]["cells"].size == 40, new["s2"]["cells"]   # fibres 0-3 of rows 0-9
        pn, po = run.populations(), _legacy_meta.populations(f, io.centres(f))
        assert sorted(pn) == sorted(po) and all(np.array_equal(pn[k], po[k]) for k in pn), (pn, po)
    print("ok: a real format 2.0 file of cardem: its ranges and pulses equal the re-evaluated pipeline's")
