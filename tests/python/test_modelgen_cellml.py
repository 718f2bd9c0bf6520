#!/usr/bin/python3
"""cardem-modelgen import-cellml on a small CellML 1.0 model written for the
tests (data/two_gate.cellml: a leak and a gated current whose component works
in volts and seconds). The import must convert V across the connection
(V__in_volt = V * 0.001), divide the rates by 1000 (time in s), replace the
pacing stimulus by cardem's I_stim and drop the protocol, and check; the module
generated from it, compiled with -Werror and run by cardem with a 1 nA, 1 ms
stimulus, must follow scipy's solve_ivp (LSODA, rtol 1e-10) on the same ODEs
written here by hand within 0.05 mV. Bad inputs: CellML 2.0, malformed XML, an
untranslated MathML element, no membrane annotation, a stimulus of the wrong
sign: one line each naming the file (and the line), exit 2.

usage: test_modelgen_cellml.py CARDEM INCLUDE_DIR"""
import math
import os
import shutil
import subprocess
import sys
import tempfile

import h5py
import numpy as np
from scipy.integrate import solve_ivp

from common import ROOT

cardem, include = sys.argv[1], sys.argv[2]
SRC = os.path.join(ROOT, "tests", "python", "data", "two_gate.cellml")
W = tempfile.mkdtemp(prefix="cardem_cellml_")
ENV = dict(os.environ, PYTHONDONTWRITEBYTECODE="1")


def modelgen(*args):
    return subprocess.run(["/usr/bin/python3", "-m", "cardem.modelgen", *args], capture_output=True, text=True,
                          env=ENV)


cdm = os.path.join(W, "two_gate_test.cdm")
p = modelgen("import-cellml", SRC, "-o", cdm)
assert p.returncode == 0, p.stderr
text = open(cdm).read()
assert "V__in_volt = (V * 0.001) [V]" in text, text
assert "/ 1000 [ms/s]" in text and "time environment.time is in s" in p.stdout, p.stdout
assert "i_stim = (-(I_stim + I_gap) / Cm_pF * 1.0) [uA uF^-1]" in text, text
assert "0.011" not in text and "time" not in text.split("membrane V")[1].split("i_stim")[0], "the protocol is gone"
assert "Rush-Larsen (2): V, x" in p.stdout, p.stdout
# generate, compile, run: 1 nA for 1 ms from t = 5 ms, 40 ms at dt 0.001 ms
c = os.path.join(W, "two_gate_test.c")
p = modelgen("generate", cdm, "-o", c)
assert p.returncode == 0, p.stderr
so = os.path.join(W, "two_gate_test.so")
subprocess.run(["gcc", "-std=c11", "-O2", "-Wall", "-Wextra", "-Werror", "-fPIC", "-shared", "-fvisibility=hidden",
                f"-I{include}", c, "-o", so, "-lm"], check=True)
pipe = os.path.join(W, "p.yaml")
with open(pipe, "w") as fh:
    fh.write(f"""description: two_gate_test from CellML
tissue: {{layout: cells, count: 1}}
time: {{duration_ms: 40, dt_ms: 0.001}}
stages:
  ionic: {{module: two_gate_test, simd: off}}
stimuli:
  - {{name: s, t_ms: 5, duration_ms: 1, amplitude_nA: 1}}
probes:
  - {{label: cell, cell: 0, fields: [Vm], states: all}}
output: {{file: {W}/out.h5}}
""")
subprocess.run([cardem, "run", pipe, "--module-path", W, "--quiet"], check=True)
with h5py.File(os.path.join(W, "out.h5"), "r") as f:
    t, v = f["probes/cell/time_ms"][:], f["probes/cell/Vm"][:]


def rhs(tt, y):
    """The model by hand, in ms and mV: dV/dt = -(i_g + i_stim + g_L (V - E_L)), i in uA/uF (= mV/ms)."""
    V, x = y
    Vv = V * 1e-3
    alpha = 500.0 if Vv > -0.04 else 50.0 * math.exp(Vv / 0.02)          # 1/s
    i_stim = -1000.0 / 100.0 if 5.0 <= tt < 6.0 else 0.0                  # -(1 nA) / (100 pF) in pA/pF
    i_g = 0.2 * x * (1000.0 * (Vv - 0.05))
    return [-(i_g + i_stim + 0.05 * (V + 80.0)), (alpha * (1 - x) - 100.0 * x) / 1000.0]


ref = solve_ivp(rhs, (0.0, 40.0), [-80.0, 0.1], method="LSODA", rtol=1e-10, atol=1e-12, t_eval=t, max_step=0.01)
err = float(np.max(np.abs(ref.y[0] - v)))
assert v.max() > -60.0, v.max()                          # the stimulus did depolarise
assert err < 0.05, f"generated from CellML against solve_ivp: {err:.3g} mV"
# bad inputs: one line, the file named, exit 2
src = open(SRC).read()
cases = [
    (src.replace("http://www.cellml.org/cellml/1.0#", "http://www.cellml.org/cellml/2.0#"),
     ["not a CellML 1.0 or 1.1"]),
    (src.replace("</model>", ""), ["not well-formed XML"]),
    (src.replace("<exp/>", "<arcsin/>"), ["MathML operator <arcsin> is not translated", ":51:"]),
    (src.replace('cmeta:id="membrane_voltage"', ""), ["membrane_voltage", "--membrane"]),
    (src.replace('<cn cellml:units="dimensionless">-1000</cn>', '<cn cellml:units="dimensionless">1000</cn>'),
     ["lowers dV/dt", "does not enter as an ionic current"]),
]
for k, (bad, want) in enumerate(cases):
    path = os.path.join(W, f"bad{k}.cellml")
    with open(path, "w") as fh:
        fh.write(bad)
    p = modelgen("import-cellml", path, "-o", os.path.join(W, f"bad{k}.cdm"))
    lines = p.stderr.strip().splitlines()
    assert p.returncode == 2 and len(lines) == 1 and path in lines[0], (k, p.returncode, p.stderr)
    for w in want:
        assert w in lines[0], (k, w, lines[0])
    assert not os.path.exists(os.path.join(W, f"bad{k}.cdm")), k
print(f"CellML import: ok (the imported model's generated module against solve_ivp: {err:.2e} mV)")
shutil.rmtree(W)
