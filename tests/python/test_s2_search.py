#!/usr/bin/python3
"""cardem.s2_search without cardem: the classifier on synthetic activation of
each class (directly and through --classify on a file), the coarse scan +
bisection on a known threshold, and the whole command against a stand-in
cardem (tests/python/fake_cardem.py) that checks the override paths, the
by-name stimulus lookup and the checkpoint/restore plumbing."""
import json
import os
import shutil


from common import bad, bad_sub, call, ok, sub, workdir, HERE
import synth
from cardem import s2_search

W = workdir()
P = lambda name: os.path.join(W, name)  # noqa: E731
nx, ny = 40, 60
T = synth.fibres(nx, ny, seed=4)
T.update(n=nx * ny, L=synth.L_UM, W=synth.W_UM)
ix, iy = T["ix"], T["iy"]
s2 = (ix < 20) & (iy < 30)
T_S2, T_END = 300.0, 1300.0

# 1. classify() on each class.
want = {"block": "block", "block_local": "block", "single_wave": "single_wave",
        "transient_reentry": "transient_reentry", "sustained_spiral": "sustained_spiral",
        "unresolved": "unresolved"}
for kind, cls in want.items():
    tf, tl, cnt = synth.s2_activation(T, s2, T_S2, T_END, kind)
    got, facts = s2_search.classify(T, {"t_first_ms": tf, "t_last_ms": tl, "count": cnt}, s2, T_END)
    assert got == cls, (kind, got, facts)
# One re-entrant loop still running at the end (cells activated twice, none three times) is not yet a spiral;
# --spiral-turns 1 takes it for one.
tf, tl, cnt = synth.s2_activation(T, s2, T_S2, T_END, "transient_reentry")
late = cnt >= 2
tl[late] = T_END - 5.0
act = {"t_first_ms": tf, "t_last_ms": tl, "count": cnt}
got, facts = s2_search.classify(T, act, s2, T_END)
assert got == "unresolved" and facts["reactivated_cells"] > 5 and facts["cells_reentered_twice"] == 0, (got, facts)
assert s2_search.classify(T, act, s2, T_END, {"spiral_turns": 1})[0] == "sustained_spiral"

# 2. --classify on files whose /meta/pipeline_text names the S2 region.
pipe = f"""tissue: {{layout: fibres, cells_x: {nx}, cells_y: {ny}}}
time: {{duration_ms: {T_END}, dt_ms: 0.02}}
stimuli:
  - {{name: s1, t_ms: 1, duration_ms: 2, amplitude_nA: 2, region: {{y_cells: [55, 60]}}}}
  - {{name: s2, t_ms: 200, duration_ms: 2, amplitude_nA: 2, region: {{x_cells: [0, 20], y_cells: [0, 30]}}}}
"""
for kind, cls in want.items():
    tf, tl, cnt = synth.s2_activation(T, s2, T_S2, T_END, kind)
    synth.write(P(kind + ".h5"), T, tf, tl, cnt, pipeline=pipe, overrides=f"stimuli.1.t_ms={T_S2}\n",
                duration_ms=T_END, t_start=T_S2)
    r = json.loads(ok("s2_search", "--classify", P(kind + ".h5"), "--json"))
    assert r["class"] == cls and r["t_s2_ms"] == T_S2 and r["s2_cells"] == 600, (kind, r)
# A region in micrometres (x_um/y_um: cell centres in [from, to)) is read
# against the file's /tissue centres.
um = pipe.replace("region: {x_cells: [0, 20], y_cells: [0, 30]}", "region: {x_um: [0, 320], y_um: [0, 3000]}")
s2um = (T["x"] < 320) & (T["y"] < 3000)
tf, tl, cnt = synth.s2_activation(T, s2um, T_S2, T_END, "sustained_spiral")
synth.write(P("um.h5"), T, tf, tl, cnt, pipeline=um, overrides=f"stimuli.1.t_ms={T_S2}\n", duration_ms=T_END)
r = json.loads(ok("s2_search", "--classify", P("um.h5"), "--json"))
assert r["class"] == "sustained_spiral" and r["s2_cells"] == s2um.sum() != 600, r
bad("s2_search", "--classify", P("block.h5"), "--s2", "nope", want=("no stimulus named 'nope'", "s1, s2"))

# 3. search(): block below 283.4 ms, spiral to 400, single wave above.
calls = []


def trial(t):
    calls.append(t)
    return "block" if t < 283.4 else "sustained_spiral" if t < 400 else "single_wave"


r = s2_search.search(trial, 250, 450, 20, 1.0, 0.02)
assert r["found"] and r["bracket"][0] < 283.4 <= r["bracket"][1] and r["bracket"][1] - r["bracket"][0] <= 1.0, r
assert [c[0] for c in r["coarse"]] == [250, 270, 290], r     # stops at the first spiral
assert len(calls) == 3 + 5, calls                            # 20 ms bracket to 1 ms: 5 halvings
assert all(abs(t / 0.02 - round(t / 0.02)) < 1e-6 for t in calls), calls
r = s2_search.search(trial, 300, 450, 20, 1.0, 0.02)
assert r["t_s2_ms"] == 300 and "lower --t-min" in r["note"], r
r = s2_search.search(trial, 410, 450, 20, 1.0, 0.02)
assert not r["found"], r

# 4. The command with a stand-in cardem. S2 is listed first, S1 second,
# activation is the second analysis entry: the overrides must find them.
with open(P("p.yaml"), "w") as fh:
    fh.write(f"""tissue: {{layout: fibres, cells_x: {nx}, cells_y: {ny}}}
time: {{duration_ms: 2000, dt_ms: 0.02 ms}}
stages:
  ionic: {{module: colman2013}}
  analysis: [{{module: other}}, {{module: activation, threshold_mV: -20}}]
stimuli:
  - {{name: s2, t_ms: 9999, duration_ms: 2, amplitude_nA: 2, region: {{x_cells: [0, 20], y_cells: [0, 30]}}}}
  - {{name: s1, t_ms: 1, duration_ms: 2, amplitude_nA: 2, region: {{y_cells: [55, 60]}}}}
""")
os.mkdir(P("work"))
fake = os.path.join(HERE, "fake_cardem.py")
common = ["--observe", 500, "--cardem", fake, "--workdir", P("work")]
# Found: 250 b, 270 b, then 290 and 310 spiral (two at once); then two points at a time (multisection):
# 276.66 b, 283.34 b; 285.56 s, 287.78 s -> 285.56, bracket 2.22 ms (tol 5) after two rounds.
rc, out, err = call("s2_search", P("p.yaml"), "--t-min", 250, "--t-max", 450, "--step", 20, "--tol", 5,
                    "--keep", "--json", "--jobs", 2, "--threads", 1, *common)
assert rc == 0, err
r = json.loads(out)
assert r["found"] and r["t_s2_ms"] == 285.56 and r["bracket"] == [283.34, 285.56], r
assert r["bisection"] == [[276.66, "block"], [283.34, "block"], [285.56, "sustained_spiral"],
                          [287.78, "sustained_spiral"]], r["bisection"]
assert r["checkpoint_ms"] == 249 and len(r["trials"]) == 8, r
assert all(abs(t["t_end_ms"] - t["t_s2_ms"] - 500) < 1e-6 for t in r["trials"]), r["trials"]
kept = r["workdir"]
log = open(os.path.join(kept, "calls.log")).read().splitlines()
assert len(log) == 9 and "--checkpoint-every 249" in log[0] and all("--restore" in ln for ln in log[1:]), log
assert all("stimuli.0.t_ms=" in ln and "stages.analysis.1.t_start_ms=" in ln for ln in log), log
# The S1 run is alone: threads x jobs; the trials run two at once on their --threads.
assert log[0].endswith("--threads 2") and all(ln.endswith("--threads 1") for ln in log[1:]), log
shutil.rmtree(kept)
# Resumable --dir: the same search again reads its 6 trials and the S1
# checkpoint from their records (no cardem call), with the same result; a
# lost record reruns only its trial; other arguments are refused.
res = P("resume")
args = ["s2_search", P("p.yaml"), "--t-min", 250, "--t-max", 450, "--step", 20, "--tol", 5, "--json", "--jobs", 2,
        "--threads", 1, "--dir", res, *common]
rc, out, err = call(*args)
assert rc == 0, err
first = json.loads(out)
assert first["workdir"] == res and first["t_s2_ms"] == 285.56, first
n_calls = len(open(os.path.join(res, "calls.log")).read().splitlines())
assert n_calls == 9, n_calls
os.remove(os.path.join(res, "trial_290.json"))
rc, out, err = call(*args)
assert rc == 0, err
again = json.loads(out)
assert again["t_s2_ms"] == 285.56 and [t["class"] for t in again["trials"]] == [t["class"] for t in first["trials"]], again
log = open(os.path.join(res, "calls.log")).read().splitlines()
assert len(log) == n_calls + 1 and "stimuli.0.t_ms=290" in log[-1], log[n_calls:]
bad("s2_search", *args[1:args.index("--observe")], "--observe", 400, *common[2:], want=("recorded with other arguments",))
shutil.rmtree(res)
# As a command, text: nothing found -> exit 1, trial lines, the trial directory removed.
p = sub("s2_search", P("p.yaml"), "--t-min", 410, "--t-max", 430, *common)
lines = p.stdout.strip().splitlines()
assert p.returncode == 1, (p.returncode, p.stdout, p.stderr)
assert lines[0].startswith("S1 checkpoint at 409 ms"), lines
assert lines[1].startswith("S2 =       410 ms  single_wave"), lines
assert lines[-1].startswith("result: no sustained spiral between t-min and t-max; 2 trials"), lines
assert os.listdir(P("work")) == [], "the trial directory must be removed"
bad("s2_search", P("p.yaml"), "--t-min", 250, "--t-max", 300, "--s2", "S2", *common,
    want=(P("p.yaml"), "no stimulus named 'S2'"))
bad("s2_search", P("p.yaml"), "--t-min", 250, "--t-max", 300, "--cardem", P("nothing"), "--workdir", P("work"),
    want=("cannot run",))
bad_sub("s2_search", P("p.yaml"), "--t-max", 300, want=("--t-min",))
assert os.listdir(P("work")) == []
shutil.rmtree(W)
print("ok: s2 classifier on all classes, scan + bisection, the command with checkpoint/restore and overrides")
