#!/usr/bin/python3
"""cardem.biomarkers against the C analysis module apd on the same trace:
a colman2013 cell paced 3 beats at 1 Hz by pipelines/single_cell/E.yaml
(no initial state, so the beats differ), the probe recording Vm at every
step, and the apd module in the run. Every state the module writes
(count, t_act_ms, APD_ms, APD_mean_ms, n_APD, dVdt_max, t_dVdt_max_ms,
V_peak_mV, V_min_mV, CL_ms, CL_mean_ms) must equal apd_states() of the
probe trace to 1e-9 relative, for the default parameters (APD90 from the
-20 mV crossing) and for APD50 from dV/dt max with a 0 mV threshold and
t_start_ms 1500; and beats() must list the three beats with the module's
last one. Usage: test_biomarkers.py CARDEM WORKDIR SOURCE_DIR"""
import math
import os
import subprocess
import sys

import h5py
import numpy as np

from cardem import biomarkers as bm

cardem, work, src = sys.argv[1:4]
os.makedirs(work, exist_ok=True)
E = os.path.join(src, "pipelines", "single_cell", "E.yaml")
BEATS = 3


def run(tag, apd):
    out = os.path.join(work, tag + ".h5")
    if os.path.exists(out):
        os.unlink(out)
    r = subprocess.run([cardem, "run", E, "--quiet", "--threads", "1", "--output", out,
                        "--set", "stages.ionic.initial_state=~", "--set", f"stimuli.0.count={BEATS}",
                        "--set", f"time.duration_ms={BEATS * 1000}", "--set", f"stages.analysis=[{apd}]"],
                       capture_output=True, text=True)
    assert r.returncode == 0, r.stderr
    with h5py.File(out, "r") as f:
        c = {k: float(np.asarray(v[()]).reshape(-1)[0]) for k, v in f["analysis/apd"].items()
             if hasattr(v, "shape")}
        t, v = f["probes/cell/time_ms"][()], f["probes/cell/Vm"][()]
    return c, t, v


def same(a, b):
    return (math.isnan(a) and math.isnan(b)) or abs(a - b) <= 1e-9 * max(1.0, abs(b))


cases = [("default", "{module: apd}", {}),
         ("apd50", "{module: apd, threshold_mV: 0, repol_fraction: 0.5, apd_from: dvdt_max, t_start_ms: 1500}",
          dict(threshold_mV=0.0, repol_fraction=0.5, apd_from="dvdt_max", t_start_ms=1500.0))]
for tag, apd, kw in cases:
    c, t, v = run(tag, apd)
    assert t[0] == 0.0 and np.allclose(np.diff(t), 0.02, rtol=0, atol=1e-9), "the probe must record every step"
    p = bm.apd_states(t, v, **kw)
    keys = ("count", "t_act_ms", "APD_ms", "APD_mean_ms", "n_APD", "dVdt_max", "t_dVdt_max_ms", "V_peak_mV",
            "V_min_mV", "CL_ms", "CL_mean_ms")
    diff = [(k, c[k], p[k]) for k in keys if not same(p[k], c[k])]
    assert not diff, f"{tag}: package differs from the apd module: {diff}"
    b = bm.beats(t, v, **kw)
    assert len(b) == BEATS and same(b[-1]["APD_ms"], c["APD_ms"]) and same(b[-1]["t_act_ms"], c["t_act_ms"]), b
    assert all(abs(x["CL_ms"] - 1000.0) < 1.0 for x in b[1:]), b
    print(f"{tag}: {len(keys)} states equal (count {c['count']:g}, APD {c['APD_ms']:.3f} ms, "
          f"dV/dt max {c['dVdt_max']:.2f} mV/ms, CL mean {c['CL_mean_ms']:.4f} ms)")
acts = bm.activation_times(t, v)
assert acts.size == BEATS and np.allclose(acts, [b_["t_act_ms"] for b_ in bm.beats(t, v)], rtol=0, atol=0)
print("ok: cardem.biomarkers equals the apd module on the probe trace of a paced cell (two parameter sets)")
