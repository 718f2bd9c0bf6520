#!/usr/bin/python3
"""A stand-in for `cardem run` in the s2_search test: applies the --set
overrides to the pipeline, checks the checkpoint/restore plumbing, and
writes /analysis/activation of the class that the S2 time (found by the
stimulus name s2, wherever it sits in the list) gives:
    t < 283.4 ms block, t < 400 ms sustained_spiral, else single_wave.
Refuses, like cardem, a --restore of a missing file or a checkpoint later
than the trial's start."""
import os
import sys

import h5py

import synth
from cardem._legacy_meta import stimulus_cells
from cardem.pipeline import apply_set, find_stimulus, load_pipeline, number

HERE = os.path.dirname(os.path.abspath(__file__))


def die(msg):
    print(f"cardem: error: {msg}", file=sys.stderr)
    sys.exit(2)


args = sys.argv[1:]
if not args or args[0] != "run":
    die("fake cardem only runs")
pipeline, opts, sets = args[1], {}, []
i = 2
while i < len(args):
    k = args[i]
    if k == "--quiet":
        i += 1
        continue
    if k == "--set":
        sets.append(args[i + 1])
    else:
        opts[k] = args[i + 1]
    i += 2
tree = load_pipeline(pipeline)
for s in sets:
    apply_set(tree, s)
dur = number(tree["time"]["duration_ms"])
_, s2 = find_stimulus(tree, "s2", pipeline)
t_s2 = number(s2["t_ms"])
t_start = number(tree["stages"]["analysis"][1]["t_start_ms"])
if "--restore" in opts:
    with h5py.File(opts["--restore"], "r") as f:   # fails on a missing file
        t_ck = float(f.attrs["t_ms"])
    if t_ck >= t_s2:
        die(f"checkpoint at {t_ck} ms is not before S2 at {t_s2} ms")
if "--checkpoint-every" in opts:
    with h5py.File(opts["--checkpoint"], "w") as f:
        f.attrs["t_ms"] = dur
nx, ny = tree["tissue"]["cells_x"], tree["tissue"]["cells_y"]
T = synth.fibres(nx, ny)
mask = stimulus_cells(tree, s2, HERE)
cls = "block" if t_s2 < 283.4 else "sustained_spiral" if t_s2 < 400 else "single_wave"
tf, tl, cnt = synth.s2_activation(T, mask, t_s2, dur, cls)
synth.write(opts["--output"], T, tf, tl, cnt, duration_ms=dur, t_start=t_start)
with open(os.path.join(os.path.dirname(opts["--output"]), "calls.log"), "a") as fh:
    fh.write(" ".join(args) + "\n")
