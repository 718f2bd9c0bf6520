#!/usr/bin/python3
"""The calibrated colman2013 control (pipelines/params/ionic/colman2013/
calibrated.yaml, docs/models/calibration.md) in its single-cell protocol:

1. biomarkers of beat 101 (100 beats at 1 Hz, M and M0 after the 2 s
   stretch to SL 2.2 um) within the bounds below; the fit meets none of
   its targets, so they are the measured values +- a margin (a regression
   test: a change of the model that moves them fails here);
2. stability at 4 Hz: calibrated control and AF3 (E), 100 beats at 1 Hz
   then 40 at 4 Hz: every sample finite, V in [-100, 80] mV, Cai in
   (0, 10 uM), and AF3 (APD90 under 100 ms) captures each of the last 10
   beats (V above 0 mV);
3. the shortest capturing S1-S2 (bisection to 1 ms) and the S2 at it:
   finite and bounded, for control and AF3, and AF3's shorter.
Real cardem runs, about 2 min on one core. Usage: test_calibrated.py ROOT
"""
import math
import os
import runpy
import sys
import tempfile
from types import SimpleNamespace

import h5py
import numpy as np

ROOT = sys.argv[1] if len(sys.argv) > 1 else os.path.dirname(os.path.dirname(os.path.dirname(
    os.path.abspath(__file__))))
from cardem.biomarkers import probe_beat as biomarkers  # noqa: E402
cal = SimpleNamespace(**runpy.run_path(os.path.join(ROOT, "studies", "calibrate_colman2013.py")))

# (case, biomarker, low, high): see docs/models/calibration.md, "Result".
BOUNDS = [
    # The fit meets none of its targets (docs/models/calibration.md), so these are the committed
    # set's measured values +- a margin: a change that moves them is a change of the cell.
    ("M0", "V_rest", -87.7, -85.7),    # measured -86.66 mV (target T1: -75)
    ("M", "V_rest", -82.4, -80.4),     # -81.38 (T2: -68)
    ("M", "short", 5.1, 6.1),          # 5.59 % (T3: 7-10)
    ("M0", "APD90", 135.0, 155.0),     # 144.8 ms (T4: 176-413)
    ("M/M0", "APD90", 1.31, 1.51),     # 1.41 (T5: 0.85-1.15)
    ("E", "V_rest", -87.6, -85.6),     # -86.57
    ("E", "APD90", 136.0, 156.0),      # 145.7
    ("M", "Ca_peak", 0.9, 1.1),        # 1.000 uM
]


def bounded(path, fails, what):
    with h5py.File(path) as f:
        g = f["probes/cell"]
        V, Ca = g["Vm"][()], g["Cai"][()]
    if not (np.all(np.isfinite(V)) and np.all(np.isfinite(Ca))):
        fails.append("%s: non-finite samples" % what)
    elif not (V.min() >= -100 and V.max() <= 80 and Ca.min() > 0 and Ca.max() < 0.01):
        fails.append("%s: V %.1f..%.1f mV, Cai %.3g..%.3g mM out of bounds" % (what, V.min(), V.max(), Ca.min(),
                                                                              Ca.max()))
    return V


def main():
    fails = []
    with tempfile.TemporaryDirectory() as tmp:
        b = {c: biomarkers(cal.beat101(c, {}, tmp, base="calibrated")) for c in ("M", "M0", "E")}
        for case, m, lo, hi in BOUNDS:
            x = cal.marker_value(b, case, m)
            ok = lo <= x <= hi
            print("%-5s %-7s %9.3f in [%g, %g]%s" % (case, m, x, lo, hi, "" if ok else "  FAIL"))
            if not ok:
                fails.append("%s %s = %g outside [%g, %g]" % (case, m, x, lo, hi))
        for af in ("control", "af3"):
            # 4 Hz after the paced 1 Hz state: 40 beats of 250 ms, every sample probed.
            state = cal.beat101("E", {}, tmp, af=af, base="calibrated").replace("_beat.h5", "_state.h5")
            out = os.path.join(tmp, "%s_4hz.h5" % af)
            cal.run(["pipelines/single_cell/E.yaml",
                     "--set", "stages.ionic.params=[ionic/colman2013/calibrated.yaml, ionic/colman2013/%s.yaml]" % af,
                     "--set", "stages.ionic.initial_state=%s" % state, "--set", "stimuli.0.count=40",
                     "--set", "stimuli.0.period_ms=250", "--set", "time.duration_ms=10000",
                     "--set", "probes.0.every_ms=0.1", "--set", "output.file=%s" % out])
            V = bounded(out, fails, "%s 4 Hz" % af)
            caps = sum(V[int(k * 2500):int((k + 1) * 2500)].max() > 0 for k in range(30, 40))
            print("%s 4 Hz: %d of the last 10 beats captured" % (af, caps))
            if af == "af3" and caps != 10:
                fails.append("AF3 captured %d of the last 10 beats at 4 Hz" % caps)
        s2 = {}
        for af in ("control", "af3"):
            s2[af] = cal.shortest_s2("calibrated", af, tmp)
            f = cal.s2_run("calibrated", af, s2[af], tmp) if math.isfinite(s2[af]) else None
            print("%s: shortest capturing S1-S2 %g ms" % (af, s2[af]))
            if not math.isfinite(s2[af]):
                fails.append("%s: no S2 up to 600 ms captures" % af)
            else:
                bounded(f, fails, "%s S2 at %g ms" % (af, s2[af]))
        if not s2["af3"] < s2["control"]:
            fails.append("AF3's shortest S1-S2 %g not below control's %g" % (s2["af3"], s2["control"]))
    for f in fails:
        print("FAIL:", f)
    return 1 if fails else 0


if __name__ == "__main__":
    sys.exit(main())
