#!/usr/bin/python3
"""cardem.tips and cardem.tips on analytic fields with known answers, sampled
on a fibres layout (16 x 100 um cells, random offset per fibre), V every
1 ms: rigidly rotating Archimedean spirals (synth.spirals) with a fixed,
a linearly drifting and a circling centre, a counter-rotating pair, plane
waves and constant fields; the linker, hull, smoothing and rotation on
hand-made input; bad input exits 2 with one line.

Tolerances. Both detectors place a tip on the cells, and along a fibre
the field is sampled only every L = 100 um: method A's cluster is the set
of cells within r = L of all four classes; method B's loops are L tall,
and near the centre a loop edge subtends a wide angle over which the AP's
phase (which changes mostly within a small part of the cycle) can jump by
more than pi, so the winding may land in a loop a few fibres away (chains
of +- loops, merged within 1.5 L). Both resolve the centre to about one
cell length (observed up to 0.81 L for A and 0.99 L for B in x or y):
per snapshot |dx|, |dy| <= 1.2 L; the errors change sign as the spiral
turns, so the mean over a track is within L/4 (observed <= 0.07 L).
Period: from the arm angle at 1 mm, a tip off by L turns that angle by at
most atan(0.1) = 5.7 deg at each end of a two-turn (720 deg) fit: 2 %.
A circling centre: the tip of a source moving at u lies within u/omega
(here 100 um) of it and jitters by about L/2 at the rotation frequency;
measured errors 4-11 % (speed) and 5-8 % (area), bounds 20 % and 15 %.
"""
import csv
import json
import math
import os
import shutil

import numpy as np

from common import bad, bad_sub, module, ok, sub, workdir
import synth

W = workdir()
P = lambda name: os.path.join(W, name)  # noqa: E731
L = synth.L_UM
tl = module("tips")


def tips_json(path, *args):
    return json.loads(ok("tips", path, "--iso", "-30", "--json", *args))


def longs(r, m):
    return [t for t in r["methods"][m]["tracks"] if t["long"]]


def pts(track):
    return np.array(track["points_t_x_y"])


def close(a, b, rel, what):
    assert abs(a - b) <= rel * abs(b), f"{what}: {a} vs {b} (rel {abs(a - b) / abs(b):.3g} > {rel})"


# 1. One spiral turning counterclockwise about a fixed centre (off the
# cells), period 40 ms, resting tissue creeping down by 0.5 mV per cycle
# (0.0125 mV/ms, as a real run's resting cells do).
T = synth.fibres(100, 30, seed=5)
times = np.arange(0.0, 81.0)
X0, Y0, PER = 803.0, 1537.0, 40.0
synth.write(P("spiral.h5"), T, vm=synth.spirals(T, times, [(X0, Y0, +1)], PER, 1200.0, creep=0.5),
            times=times)
r = tips_json(P("spiral.h5"), "--csv", P("spiral.csv"), "--png", P("spiral.png"))
for m in "AB":
    s = r["methods"][m]["summary"]
    # every snapshot but the first (the backward dV/dt needs t - 1 ms) has exactly one tip
    assert s["snapshots"] == 80 and s["t_first_ms"] == 1 and s["t_last_ms"] == 80, (m, s)
    assert s["tips_per_snapshot_max"] == 1 and s["snapshots_with_one_tip"] == 80, (m, s)
    assert s["tracks"] == 1 and s["tracks_long"] == 1, (m, s)
    t = r["methods"][m]["tracks"][0]
    assert t["lifetime_ms"] == 79 and t["points"] == 80, (m, t["lifetime_ms"], t["points"])
    p = pts(t)
    dx, dy = p[:, 1] - X0, p[:, 2] - Y0
    assert np.abs(dx).max() <= 1.2 * L and np.abs(dy).max() <= 1.2 * L, (m, np.abs(dx).max(), np.abs(dy).max())
    assert abs(dx.mean()) <= L / 4 and abs(dy.mean()) <= L / 4, (m, dx.mean(), dy.mean())
    close(t["period_ms"], PER, 0.02, f"{m} period")
    assert t["rotation"] == "ccw", (m, t["rotation"])
assert r["methods"]["B"]["tracks"][0]["charge"] == -1, r["methods"]["B"]["tracks"][0]
assert r["agreement"]["snapshots_same_count"] == 80 and r["agreement"]["max_distance_um"] < 2 * L, r["agreement"]
with open(P("spiral.csv")) as fh:
    rows = list(csv.DictReader(fh))
assert len(rows) == 160 and {q["method"] for q in rows} == {"A", "B"}, len(rows)
assert abs(np.mean([float(q["x_um"]) for q in rows]) - X0) <= L / 4, "CSV points"
with open(P("spiral.png"), "rb") as fh:
    assert fh.read(8) == b"\x89PNG\r\n\x1a\n", "not a PNG"
text = ok("tips", P("spiral.h5"), "--iso", "-30")
assert "1 track(s), 1 lasting over 10 ms" in text and "ccw" in text, text
# The time-delay phase (tau 5 ms, well under the 10 ms spent above I) finds the same tip.
r = tips_json(P("spiral.h5"), "--method", "B", "--phase", "delay")
s = r["methods"]["B"]["summary"]
assert s["t_first_ms"] == 5 and s["tracks"] == 1 and s["snapshots_with_one_tip"] == 76, s
p = pts(r["methods"]["B"]["tracks"][0])
assert np.abs(p[:, 1] - X0).max() <= 1.2 * L and np.abs(p[:, 2] - Y0).max() <= 1.2 * L, "delay phase tip"
# --t0/--t1 and --every: the search window and the lifetime follow them.
r = tips_json(P("spiral.h5"), "--method", "A", "--t0", "20", "--t1", "60", "--every", "2")
t = r["methods"]["A"]["tracks"]
assert len(t) == 1 and t[0]["lifetime_ms"] == 40 and t[0]["points"] == 21, t

# 2. The same spiral with its centre drifting at (4, -6) um/ms: the drift
# is the displacement over the lifetime, within a cell length.
VD = np.array([4.0, -6.0])
c0 = np.array([600.0, 1800.0])
synth.write(P("drift.h5"), T, vm=synth.spirals(T, times, [(lambda t: c0 + VD * t, -1)], PER, 1200.0,
                                                 creep=0.5), times=times)
r = tips_json(P("drift.h5"))
for m in "AB":
    t = longs(r, m)
    assert len(t) == 1, (m, [(q["t_start_ms"], q["lifetime_ms"]) for q in r["methods"][m]["tracks"]])
    t = t[0]
    want = VD * t["lifetime_ms"]
    assert abs(t["drift_x_um"] - want[0]) <= L and abs(t["drift_y_um"] - want[1]) <= L, (m, t, want)
    assert t["rotation"] == "cw" and abs(t["period_ms"] - PER) <= 0.03 * PER, (m, t["period_ms"], t["rotation"])

# 3. A centre circling at radius R = 600 um once per 120 ms, the spiral
# turning every 20 ms: speed 2 pi R / 120 ms = 0.0314 m/s, hull pi R^2.
T3 = synth.fibres(150, 30, seed=5)
t3 = np.arange(0.0, 121.0)
R, PC = 600.0, 120.0
circ = lambda t: (1205.0 + R * np.cos(2 * np.pi * t / PC), 1530.0 + R * np.sin(2 * np.pi * t / PC))  # noqa: E731
synth.write(P("circle.h5"), T3, vm=synth.spirals(T3, t3, [(circ, +1)], 20.0, 1200.0, down=0.6, creep=0.5),
            times=t3)
r = tips_json(P("circle.h5"))
for m in "AB":
    t = longs(r, m)
    assert len(t) == 1, (m, [(q["t_start_ms"], q["lifetime_ms"]) for q in r["methods"][m]["tracks"]])
    t = t[0]
    assert t["lifetime_ms"] == 119, (m, t["lifetime_ms"])
    close(t["mean_speed_m_s"], 2 * np.pi * R / PC / 1000.0, 0.20, f"{m} circling speed")
    close(t["meander_area_mm2"], np.pi * R * R / 1e6, 0.15, f"{m} circling meander area")
    close(t["period_ms"], 20.0, 0.02, f"{m} circling period")

# 4. A counter-rotating pair (figure-of-eight re-entry): two tracks, one
# near each centre, turning opposite ways (B: charges -1 and +1).
C1, C2 = (450.0, 1540.0), (1150.0, 1540.0)
synth.write(P("pair.h5"), T, vm=synth.spirals(T, times, [(*C1, +1), (*C2, -1)], PER, 1200.0, creep=0.5),
            times=times)
r = tips_json(P("pair.h5"))
for m in "AB":
    s = r["methods"][m]["summary"]
    assert s["tracks"] == 2 and s["tracks_long"] == 2 and s["tips_per_snapshot_max"] == 2, (m, s)
    a, b = sorted(r["methods"][m]["tracks"], key=lambda q: q["x_mean_um"])
    for t, c, sense in ((a, C1, "ccw"), (b, C2, "cw")):
        assert t["lifetime_ms"] == 79, (m, t["lifetime_ms"])
        assert abs(t["x_mean_um"] - c[0]) <= L / 2 and abs(t["y_mean_um"] - c[1]) <= L / 2, (m, t, c)
        assert t["rotation"] == sense, (m, t["rotation"], sense)
    if m == "B":
        assert (a["charge"], b["charge"]) == (-1, 1), (a["charge"], b["charge"])

# 5. No spiral, no tip: constant fields and plane wave trains (down the
# fibres at 0.6 m/s, across at 0.1, oblique at 0.2 and 0.05 m/s) with a
# sharp upstroke (2 % of the cycle) and the resting creep.
synth.write(P("rest.h5"), T, vm=np.full((20, T["x"].size), -80.0), times=np.arange(20.0))
synth.write(P("at_iso.h5"), T, vm=np.full((20, T["x"].size), -30.0), times=np.arange(20.0))
t5 = np.arange(0.0, 61.0)
for d, v in ((-90, 0.6), (0, 0.1), (-60, 0.2), (30, 0.05)):
    synth.write(P(f"plane{d}.h5"), T, vm=synth.plane_wave_vm(T, t5, d, v, 40.0, up=0.02, creep=0.5), times=t5)
for name in ("rest", "at_iso", "plane-90", "plane0", "plane-60", "plane30"):
    for extra in ((), ("--phase", "delay")):
        r = tips_json(P(name + ".h5"), *extra)
        got = [r["methods"][m]["summary"]["tips"] for m in "AB"]
        assert got == [0, 0], (name, extra, got)
text = ok("tips", P("rest.h5"))
assert "0 tips" in text and "0 track(s)" in text, text
# The paper's bare sign (--dvdt-eps 0) puts the creeping resting cells in
# the falling class, and a front crossing the fibres then meets all four
# classes within r: tips all along it. This is why the default is 0.1 mV/ms.
r = tips_json(P("plane0.h5"), "--method", "A", "--dvdt-eps", "0")
assert r["methods"]["A"]["summary"]["tips"] > 0, r["methods"]["A"]["summary"]

# 6. --iso auto: the paper's isovalues from the run's own pipeline.
pipe = "stages:\n  ionic: {module: colman2013, params: [ionic/colman2013/%s.yaml]}\n"
for params, iso in (("af3", -30.0), ("bosch1999", -30.0), ("control", -5.0)):
    synth.write(P("auto.h5"), T, vm=np.full((3, T["x"].size), -80.0), times=np.arange(3.0), pipeline=pipe % params)
    r = json.loads(ok("tips", P("auto.h5"), "--json"))
    assert r["iso_mV"] == iso and params in r["iso_why"], (params, r["iso_mV"], r["iso_why"])
r = json.loads(ok("tips", P("rest.h5"), "--json"))
assert r["iso_mV"] == -5.0 and "no pipeline" in r["iso_why"], r["iso_why"]

# 7. The library on hand-made input.
def track_pts(trs, tips):
    return [[tuple(tips[n][j][:2]) for n, j in tr] for tr in trs]


tips = [np.array([[0.0, 0.0], [1000.0, 0.0]]), np.array([[50.0, 0.0], [1000.0, 60.0]]),
        np.array([[1000.0, 100.0]]), np.zeros((0, 2)), np.array([[1000.0, 150.0]]), np.array([[80.0, 0.0]])]
tr = tl.link(np.arange(6.0), tips, max_speed_um_ms=70.0)
assert track_pts(tr, tips) == [[(0, 0), (50, 0)], [(1000, 0), (1000, 60), (1000, 100)], [(1000, 150)], [(80, 0)]], tr
tr = tl.link(np.arange(6.0), tips, max_speed_um_ms=70.0, gap_ms=1.0)      # bridges the empty snapshot
assert track_pts(tr, tips)[1] == [(1000, 0), (1000, 60), (1000, 100), (1000, 150)], tr
tr = tl.link(np.arange(6.0), tips, max_speed_um_ms=40.0)                   # 50 um in 1 ms is too fast
assert len(tr) == 6, tr
# the assignment that keeps both tracks (least total distance), not the
# greedy nearest pair first (which would take 10 -> 6 and end the track at 0)
two = [np.array([[0.0, 0.0], [10.0, 0.0]]), np.array([[6.0, 0.0], [20.0, 0.0]])]
tr = tl.link([0.0, 1.0], two, 15.0)
assert track_pts(tr, two) == [[(0, 0), (6, 0)], [(10, 0), (20, 0)]], tr
assert abs(tl.hull_area([[0, 0], [2, 0], [2, 3], [0, 3], [1, 1]]) - 6.0) < 1e-12
assert tl.hull_area([[0, 0], [1, 1], [2, 2]]) == 0.0 and tl.hull_area([[0, 0]]) == 0.0
tt = np.arange(20.0)
line = np.column_stack([3 * tt, -2 * tt])
assert np.allclose(tl.smooth(tt, line, 5.0), line), "smoothing bends a straight motion"
per, sense = tl.rotation(tt, tl.wrap(-2 * np.pi * tt / 12.5 + 1.0))
assert abs(per - 12.5) < 1e-9 and sense == "cw", (per, sense)
assert math.isnan(tl.rotation(tt[:8], np.zeros(8))[0])
q = tl.PhaseTips(np.array([0.0, 16, 0, 16]), np.array([0.0, 0, 100, 100]), np.array([[0, 1], [2, 3]]), 100.0)
assert list(q.charges(np.array([0.0, 1.5, -1.5, 3.0]))) == [1], "counterclockwise winding is +1"
assert list(q.charges(np.array([0.0, -1.5, 1.5, -3.0]))) == [-1]
assert list(q.charges(np.array([0.0, 1.0, -1.0, 2.0]))) == [0]

# chain(): a track ending at 10 ms continues in the longest-lived track
# starting within a snapshot (1 ms) of its end and 2 mm of its last point
# with its charge; a one-point partner of the jump, another charge, a later
# start, a farther start stay apart.
def trk(t0, t1, x0, x1, q=None):
    d = {"t_start_ms": t0, "t_end_ms": t1, "lifetime_ms": t1 - t0, "x_start_um": x0, "y_start_um": 0.0,
         "x_end_um": x1, "y_end_um": 0.0}
    if q is not None:
        d["charge"] = q
    return d


ch = [trk(0, 10, 0, 0, 1), trk(10, 30, 900, 900, 1), trk(10, 10, 300, 300, -1), trk(10, 10, 600, 600, 1),
      trk(32, 50, 900, 900, 1), trk(30, 40, 3000, 3000, 1), trk(29, 45, 1100, 1100, -1)]
# (the rotors in order of start, then x)
assert tl.chain(ch, 1.0) == [[0, 1], [2], [3], [6], [5], [4]], tl.chain(ch, 1.0)
assert tl.chain(ch, 1.0, gap_ms=1.0) == [[0, 1, 4], [2], [3], [6], [5]], tl.chain(ch, 1.0, gap_ms=1.0)
alone = [[0], [2], [3], [1], [6], [5], [4]]
assert tl.chain(ch, 1.0, jump_um=0) == alone and tl.chain(ch, 1.0, jump_um=500) == alone, tl.chain(ch, 1.0, 0, 500)
# a pair created 3 ms before the old tip annihilates: joined only when early_ms allows it
ov = [trk(0, 10, 0, 0, 1), trk(7, 10, 500, 0, -1), trk(7, 40, 500, 900, 1)]
assert tl.chain(ov, 1.0) == [[0], [1], [2]] and tl.chain(ov, 1.0, early_ms=5) == [[0, 2], [1]], tl.chain(ov, 1.0, 0, 2000, 5)
assert tl.chain(ov, 1.0, early_ms=2) == [[0], [1], [2]]
ch[6].pop("charge")        # no charge (method A): joined by time and distance alone
assert tl.chain(ch, 1.0) == [[0, 1, 6], [2], [3], [5], [4]], tl.chain(ch, 1.0)

# The same spiral as in 1 with its centre jumping by 1.3 mm along the
# fibres at 40 ms: beyond the linker's 1 mm per ms, so two tracks; one
# rotor with one jump of about 1.3 mm, living the whole run.
jump = lambda t: (X0, 900.0 if t < 40 else 2200.0)  # noqa: E731
synth.write(P("jump.h5"), T, vm=synth.spirals(T, times, [(jump, +1)], PER, 1200.0, creep=0.5), times=times)
r = tips_json(P("jump.h5"))
for m in "AB":
    s = r["methods"][m]["summary"]
    assert s["tracks_long"] == 2 and s["rotors_long"] == 1 and s["jumps_long"] == 1, (m, s)
    q = r["methods"][m]["rotors"][0]
    # (the field jumps in time too: at 40 ms dV/dt is V(40) - V(39) of two spirals, and the
    # second track may start at one of that snapshot's stray tips, up to 0.6 mm off)
    assert q["lifetime_ms"] == 79 and 1300 - 1.2 * L <= q["max_jump_um"] <= 2000, (m, q["lifetime_ms"], q)
    for k, (cx, cy) in (("start", (X0, 900.0)), ("end", (X0, 2200.0))):
        assert abs(q[f"x_{k}_um"] - cx) <= 1.2 * L and abs(q[f"y_{k}_um"] - cy) <= 1.2 * L, (m, k, q)
    close(q["period_ms"], PER, 0.02, f"{m} rotor period")
    assert q["rotation"] == "ccw" and q["mean_speed_m_s"] < 0.05, (m, q["rotation"], q["mean_speed_m_s"])
r = tips_json(P("jump.h5"), "--jump-um", "1000")
assert [r["methods"][m]["summary"]["rotors_long"] for m in "AB"] == [2, 2], r["methods"]["A"]["summary"]
text = ok("tips", P("jump.h5"), "--iso", "-30")
assert "2 lasting over 10 ms, 1 jump(s) in those" not in text and "1 lasting over 10 ms, 1 jump(s)" in text, text

# 8. Bad input: one line, exit 2.
bad("tips", P("missing.h5"), want=("no such file",))
synth.write(P("novm.h5"), T, t_first=np.zeros(T["x"].size))
bad_sub("tips", P("novm.h5"), want=(P("novm.h5"), "no /fields/Vm", "snapshot_fields"))
synth.write(P("one.h5"), T, vm=np.full((1, T["x"].size), -80.0), times=[0.0])
bad("tips", P("one.h5"), want=("1 snapshot(s)", "at least 2"))
bad("tips", P("spiral.h5"), "--t0", "500", want=("no snapshot to search",))
bad("tips", P("spiral.h5"), "--r-um", "0", want=("--r-um must be > 0",))
bad("tips", P("spiral.h5"), "--jump-um", "-1", want=("--jump-um must be >= 0",))
bad("tips", P("spiral.h5"), "--jump-early-ms", "-1", want=("--jump-early-ms must be >= 0",))
bad("tips", P("spiral.h5"), "--iso", "minus5", want=("--iso 'minus5'",))
bad_sub("tips", P("spiral.h5"), "--bogus", want=("unrecognized arguments",))
p = sub("tips", P("spiral.h5"), "--iso", "-30", "--method", "A")
assert p.returncode == 0 and "1 lasting over 10 ms" in p.stdout, (p.returncode, p.stdout, p.stderr)
shutil.rmtree(W)
print("ok: cardem.tips spiral centre/period/one track (A, B, delay phase), drift, circling speed and area, "
      "pair, no tips on constant fields and plane waves, iso auto, linker/hull/smooth/rotation/charge, "
      "rotors across a jump, bad input")
