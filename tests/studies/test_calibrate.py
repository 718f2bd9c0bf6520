#!/usr/bin/python3
"""studies/calibrate_colman2013.py fit recovers known parameters from
synthetic targets (issue 17 item 7): one cell E paced 2 beats with
g_K1 = 0.08 and g_CaL = 0.15 nS/pF (reconstruction 0.1 and 0.12375) gives
the targets V_rest and APD90 of its beat 3; the fit of g_K1 and g_CaL from
the reconstruction, without the prior, must land within 1 % of the truth,
and the parameter file it writes must hold those values. Real cardem runs
(about 1 min). Usage: test_calibrate.py ROOT
"""
import json
import os
import runpy
import subprocess
import sys
import tempfile
from types import SimpleNamespace

ROOT = sys.argv[1] if len(sys.argv) > 1 else os.path.dirname(os.path.dirname(os.path.dirname(
    os.path.abspath(__file__))))
cal = SimpleNamespace(**runpy.run_path(os.path.join(ROOT, "studies", "calibrate_colman2013.py")))

TRUTH = {"g_K1": 0.08, "g_CaL": 0.15}


def main():
    with tempfile.TemporaryDirectory() as tmp:
        b = cal.evaluate(TRUTH, os.path.join(tmp, "truth"), cases=("E",), beats=2)["E"]
        targets = {"values": {"E": {"V_rest": b["V_rest"], "APD90": b["APD90"]}},
                   "tol": {"V_rest": 0.05, "APD90": 0.5}}
        print("synthetic targets: V_rest %.3f mV, APD90 %.2f ms" % (b["V_rest"], b["APD90"]))
        tj = os.path.join(tmp, "targets.json")
        json.dump(targets, open(tj, "w"))
        out = os.path.join(tmp, "params.yaml")
        r = subprocess.run(["/usr/bin/python3", os.path.join(ROOT, "studies", "calibrate_colman2013.py"), "fit",
                            "--fit", "g_K1,g_CaL", "--targets", tj, "--cases", "E", "--beats", "2",
                            "--prior-weight", "0", "--max-evals", "120", "--out", os.path.join(tmp, "fit"),
                            "--params-out", out], capture_output=True, text=True)
        print(r.stdout.splitlines()[-1] if r.stdout else "", r.stderr[-2000:])
        got = cal.read_params(out) if os.path.exists(out) else {}
    fails = []
    if r.returncode != 0:
        fails.append("fit exit status %d" % r.returncode)
    for n, v in TRUTH.items():
        if n not in got or not abs(got[n] / v - 1.0) < 0.01:
            fails.append("%s: recovered %s, truth %g" % (n, got.get(n), v))
        else:
            print("%s: recovered %.5g, truth %g (%.2f %%)" % (n, got[n], v, 100 * (got[n] / v - 1)))
    for f in fails:
        print("FAIL:", f)
    return 1 if fails else 0


if __name__ == "__main__":
    sys.exit(main())
