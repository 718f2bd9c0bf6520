#!/usr/bin/python3
"""cardem.modelgen's parser and checker (docs/model-format.md): the shipped
MacCannell fibroblast checks, with the schemes and steady initial values
computed independently here; every kind of model error is one line naming
FILE:LINE (and the column where there is one) with both units for a unit
error, exit status 2 from the command.

usage: test_modelgen_check.py"""
import json
import math
import os
import subprocess
import tempfile

from common import ROOT
from cardem.modelgen import analysis, model
from cardem.modelgen.syntax import ModelError
from cardem.modelgen.units import parse_unit, UnitError

FB = os.path.join(ROOT, "modules", "ionic", "cdm", "fibroblast_maccannell2007.cdm")
PY = "/usr/bin/python3"
ENV = dict(os.environ, PYTHONDONTWRITEBYTECODE="1")

# ---- units
assert parse_unit("nS/pF").same(parse_unit("mS/uF"))
assert (parse_unit("nS") * parse_unit("mV")).same(parse_unit("pA"))
assert parse_unit("pA/pF").same(parse_unit("mV/ms"))
assert parse_unit("J/mol/K").same(parse_unit("J mol^-1 K^-1"))
assert parse_unit("mM").same(parse_unit("mmol/L")) and not parse_unit("mM").same(parse_unit("uM"))
assert parse_unit("mM").compatible(parse_unit("uM")) and abs(parse_unit("uM").scale - 1e-3) < 1e-18
assert parse_unit("um^3").same(parse_unit("fL"))
assert parse_unit("1/ms").same(parse_unit("kHz")) and parse_unit("1").dimensionless
for badu in ("mV//ms", "furlong", "mV^", "/", ""):
    try:
        parse_unit(badu)
    except UnitError:
        continue
    raise AssertionError(f"unit {badu!r} parsed")

# ---- the fibroblast: the report, against what the equations give by hand
m = model.load(FB)
assert m.name == "fibroblast_maccannell2007" and list(m.states) == ["V", "r", "s"] and m.membrane.name == "V"
sch = analysis.schemes(m)
assert [sch[x].kind for x in ("V", "r", "s")] == ["fe", "rl", "rl"], {x: sch[x].kind for x in sch}
init = analysis.initial_values(m, sch)
V0 = -49.6
assert init["V"] == V0
assert abs(init["r"] - 1 / (1 + math.exp(-(V0 + 20) / 11))) < 1e-15, init
assert abs(init["s"] - 1 / (1 + math.exp((V0 + 23) / 7))) < 1e-15, init
assert model.show(m.units["I_ion"]).startswith("mV/ms") and model.show(m.units["RTF"]) == "mV"
assert not m.warnings, m.warnings
p = subprocess.run([PY, "-m", "cardem.modelgen", "check", FB, "--json"], capture_output=True, text=True, env=ENV)
assert p.returncode == 0, p.stderr
d = json.loads(p.stdout)
assert [s["scheme"] for s in d["states"]] == ["fe", "rl", "rl"] and d["outputs"][0]["name"] == "Vm", d
assert {i["name"]: i["optional"] for i in d["inputs"]} == {"I_stim": False, "I_gap": True}, d["inputs"]

# ---- errors: (model text, strings the one-line message must contain)
HEAD = 'model tm\nsummary "s"\nreference "r"\n'
GATE = 'state V = -80 [mV]\nmembrane V\nstate h = 0.5 [1] in [0, 1]\n'
CASES = [
    ("", [":", "empty"]),
    ('summary "s"\n', [":1:", "starts with 'model NAME'"]),
    (HEAD + "state V = -80 [mV]\ndot(V) = (V + 1 [ms]) / 2 [ms]\n", [":5:", "mV and ms"]),
    (HEAD + "state V = -80 [mV]\ndot(V) = exp(V) * 1 [mV/ms]\n", [":5:", "exp() of mV", "dimensionless"]),
    (HEAD + "state V = -80 [mV]\ndot(V) = V\n", [":5:", "dot(V) is in mV", "mV/ms"]),
    (HEAD + "state V = -80 [mV]\ndot(V) = Q\n", [":5:", "'Q' is not defined"]),
    (HEAD + "state V = -80 [mV]\n", [":4:", "state V has no rate", "dot(V)"]),
    (HEAD + "state V = -80 [mV]\ndot(V) = 0 [mV/ms]\ndot(W) = 0 [mV/ms]\n", [":6:", "dot(W)", "not declared"]),
    (HEAD + "state V = -80 [mV]\na = b + 1 [mV]\nb = a\ndot(V) = a / 1 [ms]\n", ["cycle", "a (line 5)",
                                                                                   "b (line 6)"]),
    (HEAD + "state V = -80 [mV]\nx = 2 * V\ndot(V) = x / 1 [ms]\n", [":5:", "unit of x cannot be worked out",
                                                                      "[UNIT]"]),
    (HEAD + "state V = -80 [mV]\nx = V [ms]\ndot(V) = x / 1 [ms]\n", [":5:", "declared [ms]", "gives mV"]),
    (HEAD + "param g = 5 [nS] in [0, 1]\nstate V = -80 [mV]\ndot(V) = g * 1 [mV/ms/nS]\n",
     [":4:", "outside its range [0, 1]"]),
    (HEAD + "state V = -80 [mV]\nstate V = 1 [mV]\ndot(V) = 0 [mV/ms]\n", [":5:", "defined twice", "line 4"]),
    (HEAD + "state V = -80 [mV/]\ndot(V) = 0 [mV/ms]\n", [":4:", "ends with an operator"]),
    (HEAD + "state V = -80 [volt]\ndot(V) = 0 [mV/ms]\n", [":4:", "unknown unit 'volt'"]),
    (HEAD + "state V = -80\n", [":4:", "a unit in brackets"]),
    (HEAD + "state V = -80 [mV]\ndot(V) = (V + 1 [mV] / 1 [ms]\n", [":5:10:", "'(' is not closed"]),
    (HEAD + "state V = -80 [mV]\ndot(V) = V $ 2\n", [":5:", "unexpected character '$'"]),
    (HEAD + "state V = -80 [mV]\ndot(V) = if(V, 1, 2) [mV/ms]\n", [":5:", "first argument must be a comparison"]),
    (HEAD + "state V = -80 [mV]\ndot(V) = V^V / 1 [ms]\n", [":5:", "exponent must be dimensionless"]),
    (HEAD + GATE + "dot(V) = 0 [mV/ms]\ndot(h) = h * h / 1 [ms]\nstate k = steady [1]\ndot(k) = k * k / 1 [ms]\n",
     [":9:", "k = steady", "not linear"]),
    (HEAD + "state V = -80 [mV]\nmembrane V\noutput Vm [mV] = V\ndot(V) = 0 [mV/ms]\n",
     [":6:", "written to Vm already"]),
    (HEAD + "state c = 1 [mM]\nmembrane c\ndot(c) = 0 [mM/ms]\n", [":5:", "membrane c is in mM"]),
    (HEAD + "state V = -80 [mV]\ndot(V) = 1 [mV/ms] + 2 [uA/uF] + 3 [pA]\n", [":5:", "mV/ms", "pA"]),
    (HEAD + "state V = -80 [mV]\nc = 1 [mM] + 1 [uM]\ndot(V) = 0 [mV/ms]\n", [":5:", "mM and uM",
                                                                             "differ by a factor"]),
    (HEAD + "state exp = 1 [mV]\n", [":4:", "'exp' is reserved"]),
    ('model tm\nsummary "s"\nstate V = -80 [mV]\ndot(V) = 0 [mV/ms]\n', ["no reference"]),
]
W = tempfile.mkdtemp(prefix="cardem_modelgen_")
for k, (text, want) in enumerate(CASES):
    path = os.path.join(W, f"case{k}.cdm")
    with open(path, "w") as fh:
        fh.write(text)
    try:
        analysis.initial_values(model.load(path))    # what the command's check does
    except ModelError as e:
        msg = str(e)
        assert "\n" not in msg and msg.startswith(path), (k, msg)
        for w in want:
            assert w in msg, (k, w, msg)
    else:
        raise AssertionError(f"case {k} checked without an error: {text!r}")
# the command: exit 2, one line, no traceback
path = os.path.join(W, "case2.cdm")
p = subprocess.run([PY, "-m", "cardem.modelgen", "check", path], capture_output=True, text=True, env=ENV)
assert p.returncode == 2 and len(p.stderr.strip().splitlines()) == 1 and "Traceback" not in p.stderr, p
assert p.stderr.startswith("cardem-modelgen: " + path + ":5:"), p.stderr
p = subprocess.run([PY, "-m", "cardem.modelgen", "check", os.path.join(W, "missing.cdm")], capture_output=True,
                   text=True, env=ENV)
assert p.returncode == 2 and "cannot read the model" in p.stderr, p
print("modelgen check: ok")
