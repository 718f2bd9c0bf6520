#!/usr/bin/python3
"""A model with singular rates through cardem-modelgen: a gate whose alpha is
0.1 (V + 10) / (1 - exp(-(V + 10) / 10)) (0/0 at -10 mV, limit 1/ms) and a
quotient 1 / (V + 20) (a pole at -20 mV). The generator must report both (the
removable point with its limit, window and measured error; the pole left as
written); the module it writes, compiled with the project's warning flags
(-Wall -Wextra -Werror) and run by cardem from V = -10 mV exactly, must step
the gate with the limit: m after one step equal to the Rush-Larsen value with
alpha = 1/ms within 1e-13 (the plain formula is 0/0 there: NaN at once).

usage: test_modelgen_singular.py CARDEM INCLUDE_DIR"""
import math
import os
import shutil
import subprocess
import sys
import tempfile

import h5py

from cardem.modelgen import codegen, model, singular

cardem, include = sys.argv[1], sys.argv[2]
W = tempfile.mkdtemp(prefix="cardem_singular_")
MODEL = """model singular_test
summary "a gate with a 0/0 rate at -10 mV and a pole at -20 mV (ctest modelgen_singular)"
reference "the test tests/ionic/test_modelgen_singular.py"
state V = -10 [mV]
state m = 0.5 [1] in [0, 1]
membrane V
input I_stim [pA]
alpha = 0.1 * (V + 10) / (1 - exp(-(V + 10) / 10)) [1/ms]
beta = 0.2 * exp(-V / 20) [1/ms]
near_pole = 1 / (V + 20) [1/mV]
dot(m) = alpha * (1 - m) - beta * m
dot(V) = 1e-9 [mV/ms] * near_pole * 1 [mV] + I_stim / 100 [pF]
"""
path = os.path.join(W, "singular_test.cdm")
with open(path, "w") as fh:
    fh.write(MODEL)
m = model.load(path)
pts, notes = singular.find(m)
rem = [p for p in pts if p.removable]
poles = [p for p in pts if not p.removable]
assert len(rem) == 1 and rem[0].eq == "alpha" and abs(rem[0].v0 + 10) < 1e-12, [p.describe() for p in pts]
# 0.1 x / (1 - exp(-x / 10)) = 1 + x / 20 + x^2 / 1200 + O(x^4)
assert [abs(a - b) < 1e-15 for a, b in zip(rem[0].coeffs, (1.0, 0.05, 1 / 1200))] == [True] * 3, rem[0].coeffs
assert rem[0].max_rel_error < 1e-12 and 0 < rem[0].window < 1.0, rem[0].describe()
assert len(poles) == 1 and poles[0].eq == "near_pole" and abs(poles[0].v0 + 20) < 1e-12, poles[0].describe()
src, rep = codegen.generate(m)
assert "0/0 at V = -10 mV, limit 1" in src and "pole at V = -20 mV" in src, "the header reports the points"
c = os.path.join(W, "singular_test.c")
with open(c, "w") as fh:
    fh.write(src)
so = os.path.join(W, "singular_test.so")
subprocess.run(["gcc", "-std=c11", "-O2", "-Wall", "-Wextra", "-Werror", "-fPIC", "-shared", "-fvisibility=hidden",
                f"-I{include}", c, "-o", so, "-lm", "-Wl,--no-undefined"], check=True)
pipe = os.path.join(W, "p.yaml")
with open(pipe, "w") as fh:
    fh.write(f"""description: singular_test from V = -10 mV exactly
tissue: {{layout: cells, count: 1}}
time: {{duration_ms: 0.1, dt_ms: 0.02}}
stages:
  ionic: {{module: singular_test}}
probes:
  - {{label: cell, cell: 0, fields: [Vm], states: all}}
output: {{file: {W}/out.h5}}
""")
subprocess.run([cardem, "run", pipe, "--module-path", W, "--quiet", "--check-every-step"], check=True)
with h5py.File(os.path.join(W, "out.h5"), "r") as f:
    mt = f["probes/cell/ionic/m"][:]
    t = f["probes/cell/time_ms"][:]
dt = t[1] - t[0]
alpha, beta = 1.0, 0.2 * math.exp(10 / 20)          # at V = -10 mV: alpha's limit
m_inf, tau = alpha / (alpha + beta), 1 / (alpha + beta)
want = m_inf + (0.5 - m_inf) * math.exp(-dt / tau)
assert abs(mt[1] - want) < 1e-13, (mt[1], want)
print(f"singular rates: ok ({rem[0].describe()}; {poles[0].describe()}; m after one step {mt[1]:.15g})")
shutil.rmtree(W)
