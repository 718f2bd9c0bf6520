"""cardem.tips — spiral tips and their trajectories from a cardem output file: the command and its functions.

    python3 -m cardem.tips OUT.h5 [--iso MV|auto] [--method A|B|both] [--r-um R] [--t0 MS] [--t1 MS]
                    [--every N] [--max-speed M/S] [--gap-ms G] [--min-life-ms 10] [--smooth-ms 5]
                    [--json] [--csv FILE] [--png FILE [--zoom]]

From /fields/Vm snapshots (1 ms or finer) and /tissue: tips by method A
(the paper's four classes of (dV/dt, V - I) within r) and B (phase
singularities), linked into tracks, joined into rotors; per track lifetime,
speed, drift, meander area, rotation period. --iso auto: -30 mV for an
AF-remodelling ionic set of the run's pipeline, else -5 mV. The algorithms
are in cardem._tipfind (re-exported here); docs/analysis.md, "Spiral tips".
"""
import json
import math
import os
import time

import numpy as np
from scipy.spatial import cKDTree

from . import _tipfind as tl
# the algorithms live in _tipfind; cardem.tips is their public name
from ._tipfind import (ClassTips, PhaseTips, arm_angle, cell_classes, chain, clusters,  # noqa: F401
                       delay_phase, dvdt_phase, hull_area, link, rotation, smooth, track_stats, wrap)
from .cli import Parser, UserError, cli, fmt, json_clean
from .io import open_h5, read_tissue, snapshot_field, snapshot_times
from .pipeline import pipeline_of_output

AFER_SETS = ("af", "bosch")     # ionic parameter files of AF remodelling: af3.yaml, bosch1999.yaml
ISO_AFER, ISO_NORMAL = -30.0, -5.0


def auto_iso(f):
    """(I in mV, why) by the paper's rule from the run's pipeline."""
    tree, _ = pipeline_of_output(f)
    if tree is None:
        return ISO_NORMAL, "no pipeline in the file: the normal-tissue value"
    ionic = ((tree.get("stages") or {}).get("ionic") or {})
    params = ionic.get("params") or []
    params = [params] if isinstance(params, str) else params
    names = [os.path.basename(str(p)) for p in params]
    af = [n for n in names if n.lower().startswith(AFER_SETS)]
    if af:
        return ISO_AFER, f"AF-remodelling ionic set {af[0]}"
    return ISO_NORMAL, f"ionic set {names[0] if names else 'default'}: no AF remodelling"


class Rows:
    """Snapshots of /fields/Vm read on demand as float64, the last few kept."""

    def __init__(self, d, keep):
        self.d, self.keep, self.cache, self.seconds = d, keep, {}, 0.0

    def __call__(self, n):
        if n not in self.cache:
            t0 = time.perf_counter()
            self.cache[n] = np.asarray(self.d[n], float)
            self.seconds += time.perf_counter() - t0
            if len(self.cache) > self.keep:
                del self.cache[min(self.cache)]
        return self.cache[n]


def parse(argv):
    """The tips command's options (argparse namespace) from argv."""
    ap = Parser(description=__doc__.split("\n\n")[0], formatter_class=Parser.raw, epilog=__doc__)
    ap.add_argument("file", help="cardem output (.h5) with /fields/Vm and /fields/time_ms")
    ap.add_argument("--iso", default="auto", help="isovalue I in mV, or auto (default; see below)")
    ap.add_argument("--method", choices=["A", "B", "both"], default="both",
                    help="A: the paper's classes, B: phase singularities, both (default)")
    ap.add_argument("--r-um", type=float, default=100.0,
                    help="A: threshold distance in um (default 100 = 1 cell length = 6.25 widths)")
    ap.add_argument("--deriv", choices=["backward", "central"], default="backward",
                    help="dV/dt from V(t_n) - V(t_n-1) (default) or V(t_n+1) - V(t_n-1)")
    ap.add_argument("--dvdt-eps", type=float, default=0.1,
                    help="A: falling means dV/dt < -EPS mV/ms (default 0.1; 0: the bare sign)")
    ap.add_argument("--phase", choices=["dvdt", "delay"], default="dvdt",
                    help="B: phase from (V - V*, dV/dt) (default) or from (V(t), V(t - tau))")
    ap.add_argument("--tau-ms", type=float, default=5.0, help="B, --phase delay: tau in ms (default 5)")
    ap.add_argument("--vstar", type=float, default=None, help="B: phase centre V* in mV (default I)")
    ap.add_argument("--merge-um", type=float, default=150.0,
                    help="B: non-zero loops this close (um) are one tip of their net charge (default 150 = "
                         "1.5 cell lengths, so diagonal neighbour loops merge)")
    ap.add_argument("--t0", type=float, default=None, help="first snapshot time to search (ms)")
    ap.add_argument("--t1", type=float, default=None, help="last snapshot time to search (ms)")
    ap.add_argument("--every", type=int, default=1, help="search every Nth snapshot (default 1)")
    ap.add_argument("--max-speed", type=float, default=1.0,
                    help="linker: largest tip speed in m/s (1 m/s = 1 mm/ms; default 1)")
    ap.add_argument("--gap-ms", type=float, default=0.0,
                    help="linker: a track may miss tips for this long (ms, default 0)")
    ap.add_argument("--jump-um", type=float, default=2000.0,
                    help="rotors: join a track to one starting near its end (--jump-early-ms before to a "
                         "snapshot + --gap-ms after) and this close (um, same charge; default 2000; 0: no joining)")
    ap.add_argument("--jump-early-ms", type=float, default=5.0,
                    help="rotors: the continuing track may start up to this long before the old one ends "
                         "(ms, default 5: the pair is created before the old tip annihilates)")
    ap.add_argument("--min-life-ms", type=float, default=10.0,
                    help="tracks lasting longer than this are counted (default 10 ms)")
    ap.add_argument("--smooth-ms", type=float, default=5.0,
                    help="moving-average window for speed and meander area (default 5 ms; 0: raw)")
    ap.add_argument("--arm-radius-um", type=float, default=1000.0,
                    help="disk for the arm angle and rotation period (default 1000 um)")
    ap.add_argument("--all-tracks", action="store_true", help="list every track, not only the long ones")
    ap.add_argument("--json", action="store_true", help="print JSON instead of text")
    ap.add_argument("--csv", help="write the points of every track to this CSV file")
    ap.add_argument("--png", help="plot the long tracks in x-y coloured by time (mm)")
    ap.add_argument("--zoom", action="store_true", help="PNG: zoom to the tracks instead of the tissue")
    a = ap.parse_args(argv)
    for name in ("r_um", "tau_ms", "max_speed", "arm_radius_um", "merge_um"):
        if not getattr(a, name) > 0:
            raise UserError(f"--{name.replace('_', '-')} must be > 0")
    for name in ("gap_ms", "min_life_ms", "smooth_ms", "dvdt_eps", "jump_um", "jump_early_ms"):
        if getattr(a, name) < 0:
            raise UserError(f"--{name.replace('_', '-')} must be >= 0")
    if a.every < 1:
        raise UserError("--every must be >= 1")
    if a.iso != "auto":
        try:
            a.iso = float(a.iso)
        except ValueError:
            raise UserError(f"--iso '{a.iso}': give a value in mV or auto")
    return a


def searched(times, lo, hi, every, back, ahead):
    """Indices of the snapshots to search: within [lo, hi] (ms), with the
    `back` earlier and `ahead` later snapshots they need."""
    n = np.arange(times.size)
    ok = (n >= back) & (n < times.size - ahead)
    if lo is not None:
        ok &= times >= lo - 1e-9
    if hi is not None:
        ok &= times <= hi + 1e-9
    idx = n[ok]
    return idx[::every]


def tracks_of(times, tips, idx, a, angles, charge_col=None):
    """Linked tracks with their measures and points."""
    t = times[idx]
    links = tl.link(t, tips, a.max_speed * 1000.0, a.gap_ms)
    out = []
    for tr in links:
        tt = np.array([t[n] for n, _ in tr])
        xy = np.array([tips[n][j][:2] for n, j in tr])
        ang = [angles[n][j] for n, j in tr]
        q = [tips[n][j][charge_col] for n, j in tr] if charge_col is not None else None
        s = tl.track_stats(tt, xy, a.smooth_ms, ang, q)
        s["long"] = s["lifetime_ms"] > a.min_life_ms
        s["points_t_x_y"] = np.column_stack([tt, xy]).tolist()
        s["_angles"] = ang
        out.append(s)
    order = sorted(range(len(out)), key=lambda i: (out[i]["t_start_ms"], out[i]["x_start_um"]))
    out = [out[i] for i in order]
    for k, s in enumerate(out):
        s["track"] = k
    return out


def rotors_of(tracks, times, idx, a):
    """Tracks joined across tip jumps (tips_lib.chain), each rotor with the
    measures of a track over its joined points (at a time two members
    share, the later member's point), except the speed: the path within
    the members over their lifetimes (a jump is no motion)."""
    t = times[idx]
    step = float(np.median(np.diff(t))) if t.size > 1 else 1.0
    out = []
    for c in tl.chain(tracks, step, a.gap_ms, a.jump_um, a.jump_early_ms):
        pts, ang = [], []
        for k in c:
            p = tracks[k]["points_t_x_y"]
            while pts and pts[-1][0] >= p[0][0] - 1e-9:   # shared times: the later member's point
                pts.pop()
                ang.pop()
            pts += p
            ang += list(tracks[k]["_angles"])
        P = np.array(pts)
        q = [tracks[k]["charge"] for k in c if "charge" in tracks[k]]
        s = tl.track_stats(P[:, 0], P[:, 1:], a.smooth_ms, ang, q or None)
        life = sum(tracks[k]["lifetime_ms"] for k in c)
        path = sum(tracks[k]["path_um"] for k in c)
        s["mean_speed_m_s"] = path / life / 1000.0 if life > 0 else float("nan")
        s["path_um"] = path
        jumps = [math.hypot(tracks[j]["x_start_um"] - tracks[i]["x_end_um"],
                            tracks[j]["y_start_um"] - tracks[i]["y_end_um"]) for i, j in zip(c, c[1:])]
        s["tracks"] = [tracks[k]["track"] for k in c]
        s["jumps"] = len(jumps)
        s["max_jump_um"] = max(jumps) if jumps else 0.0
        s["long"] = s["lifetime_ms"] > a.min_life_ms
        out.append(s)
    for k, s in enumerate(out):
        s["rotor"] = k
    return out


def summary(tracks, tips, idx, times):
    """Counts and means of a method's tracks: all, the long ones (over --min-life-ms), lifetime-weighted speed (m/s), the longest."""
    longs = [s for s in tracks if s["long"]]
    counts = np.array([len(p) for p in tips])
    w = np.array([s["lifetime_ms"] for s in longs])
    def wmean(key):
        v = np.array([s[key] for s in longs], float)
        m = np.isfinite(v)
        return float(np.sum(v[m] * w[m]) / np.sum(w[m])) if m.any() and np.sum(w[m]) > 0 else float("nan")
    out = {"snapshots": int(len(idx)),
           "t_first_ms": float(times[idx[0]]), "t_last_ms": float(times[idx[-1]]),
           "tips": int(counts.sum()), "tips_per_snapshot_mean": float(counts.mean()),
           "tips_per_snapshot_max": int(counts.max()),
           "snapshots_with_one_tip": int((counts == 1).sum()),
           "tracks": len(tracks), "tracks_long": len(longs),
           "mean_speed_m_s": wmean("mean_speed_m_s"),
           "mean_meander_area_mm2": wmean("meander_area_mm2")}
    if longs:
        lg = max(longs, key=lambda s: s["lifetime_ms"])
        out["longest"] = {k: lg[k] for k in ("track", "lifetime_ms", "mean_speed_m_s", "drift_x_um",
                                              "drift_y_um", "meander_area_mm2", "period_ms", "rotation")}
    return out


def agreement(times_a, tips_a, times_b, tips_b):
    """Distances from each A tip to the nearest B tip at the same time."""
    tb = {round(t, 6): p for t, p in zip(times_b, tips_b)}
    d, same = [], 0
    both = 0
    for t, p in zip(times_a, tips_a):
        q = tb.get(round(t, 6))
        if q is None:
            continue
        both += 1
        same += len(p) == len(q)
        if len(p) and len(q):
            dd = np.hypot(p[:, None, 0] - q[None, :, 0], p[:, None, 1] - q[None, :, 1])
            d.extend(dd.min(axis=1).tolist())
    d = np.array(d)
    return {"snapshots_both": both, "snapshots_same_count": same, "pairs": int(d.size),
            "median_distance_um": float(np.median(d)) if d.size else float("nan"),
            "p90_distance_um": float(np.percentile(d, 90)) if d.size else float("nan"),
            "max_distance_um": float(d.max()) if d.size else float("nan")}


def analyse(argv):
    """(result, tissue) of the tips command on argv, e.g. [path, "--iso",
    "-30", "--t0", "120"] (options as `python3 -m cardem.tips --help`),
    without printing: result["methods"][m]["summary"] and ["tracks"] per
    method "A"/"B"; positions in um, times in ms, speeds in m/s."""
    return _analyse(parse(argv))


def _analyse(a):
    """(result dict, tissue) of the options a: tips per searched snapshot, tracks and rotors per method."""
    t_start = time.perf_counter()
    with open_h5(a.file) as f:
        T = read_tissue(f, a.file)
        times = snapshot_times(f, a.file)
        d, unit = snapshot_field(f, a.file, "Vm", T["n"], times.size)
        if a.iso == "auto":
            iso, why = auto_iso(f)
        else:
            iso, why = a.iso, "given"
        if times.size < 2:
            raise UserError(f"{a.file}: {times.size} snapshot(s) of Vm; tips need at least 2")
        step = float(np.median(np.diff(times)))
        if not step > 0:
            raise UserError(f"{a.file}: /fields/time_ms is not increasing")
        lag = max(1, int(round(a.tau_ms / step)))
        methods = ["A", "B"] if a.method == "both" else [a.method]
        if "B" in methods and (T["nx"] < 2 or T["ny"] < 2):
            raise UserError(f"{a.file}: method B needs at least 2 fibres of 2 cells ({T['nx']} x {T['ny']})")
        back_a, ahead = 1, (1 if a.deriv == "central" else 0)
        back_b = lag if a.phase == "delay" else back_a
        rows = Rows(d, keep=max(back_a, back_b) + ahead + 2)
        x, y = T["x"], T["y"]
        pts = np.column_stack([x, y])
        t0 = time.perf_counter()
        tree = cKDTree(pts)
        setup = {"tree_s": time.perf_counter() - t0}

        def dv(n):   # dV/dt in mV/ms from consecutive snapshots
            return (rows(n + ahead) - rows(n - 1)) / (times[n + ahead] - times[n - 1])

        res = {"file": a.file, "layout": T["layout"], "cells_x": T["nx"], "cells_y": T["ny"], "cells": T["n"],
               "snapshots_in_file": int(times.size), "snapshot_step_ms": step,
               "iso_mV": iso, "iso_why": why, "unit": unit,
               "parameters": {"r_um": a.r_um, "deriv": a.deriv, "dvdt_eps_mV_ms": a.dvdt_eps, "phase": a.phase,
                              "tau_ms": lag * step,
                              "vstar_mV": iso if a.vstar is None else a.vstar,
                              "merge_um": a.merge_um,
                              "max_speed_m_s": a.max_speed, "gap_ms": a.gap_ms, "jump_um": a.jump_um,
                              "jump_early_ms": a.jump_early_ms, "min_life_ms": a.min_life_ms,
                              "smooth_ms": a.smooth_ms, "arm_radius_um": a.arm_radius_um, "every": a.every},
               "methods": {}}
        plan = {}
        for m in methods:
            back = back_a if m == "A" else back_b
            idx = searched(times, a.t0, a.t1, a.every, back, ahead if (m == "A" or a.phase == "dvdt") else 0)
            if idx.size == 0:
                raise UserError(f"{a.file}: no snapshot to search for method {m} in the chosen times "
                                f"(file {times[0]:g}..{times[-1]:g} ms; {back} earlier snapshot(s) needed)")
            if m == "A":
                t0 = time.perf_counter()
                A = tl.ClassTips(x, y, a.r_um, a.dvdt_eps, tree)
                setup["A_setup_s"] = time.perf_counter() - t0
                finder = lambda n: A.find(rows(n), dv(n), iso)   # noqa: E731
            else:
                t0 = time.perf_counter()
                B = tl.PhaseTips(x, y, T["grid"], res["parameters"]["merge_um"])
                setup["B_setup_s"] = time.perf_counter() - t0
                vs = res["parameters"]["vstar_mV"]
                if a.phase == "delay":
                    finder = lambda n: B.find(tl.delay_phase(rows(n), rows(n - lag), vs))   # noqa: E731
                else:
                    finder = lambda n: B.find(tl.dvdt_phase(rows(n), dv(n), vs))   # noqa: E731
            plan[m] = {"idx": idx, "want": set(idx.tolist()), "finder": finder, "tips": [], "angles": [],
                       "seconds": 0.0}
        # one pass over the file: every snapshot is read once for both methods
        for n in sorted(set().union(*(q["want"] for q in plan.values()))):
            for m, q in plan.items():
                if n not in q["want"]:
                    continue
                t0 = time.perf_counter()
                r0 = rows.seconds
                p = q["finder"](n)
                q["angles"].append([tl.arm_angle(tree, pts, rows(n), iso, c[:2], a.arm_radius_um) for c in p])
                q["seconds"] += time.perf_counter() - t0 - (rows.seconds - r0)
                q["tips"].append(p)
        found = {}
        for m, q in plan.items():
            idx, tips = q["idx"], q["tips"]
            tracks = tracks_of(times, tips, idx, a, q["angles"], None if m == "A" else 2)
            rotors = rotors_of(tracks, times, idx, a)
            for t in tracks:
                t.pop("_angles")
            found[m] = (times[idx], tips)
            sm = summary(tracks, tips, idx, times)
            lr = [r for r in rotors if r["long"]]
            sm["rotors"], sm["rotors_long"] = len(rotors), len(lr)
            sm["jumps_long"] = sum(r["jumps"] for r in lr)
            res["methods"][m] = {"summary": sm, "tracks": tracks, "rotors": rotors,
                                 "seconds": q["seconds"], "ms_per_snapshot": 1000.0 * q["seconds"] / idx.size}
    if len(methods) == 2:
        res["agreement"] = agreement(*found["A"], *found["B"])
    res["timing_s"] = {**setup, "read_s": rows.seconds, "total_s": time.perf_counter() - t_start}
    return res, T


def print_text(res, a):
    """The text report of analyse()'s result to stdout (the command's output)."""
    p = res["parameters"]
    print(f"{res['file']}: {res['layout']} tissue {res['cells_x']} x {res['cells_y']} cells, "
          f"{res['snapshots_in_file']} snapshots every {fmt(res['snapshot_step_ms'])} ms; "
          f"isovalue I = {fmt(res['iso_mV'])} mV ({res['iso_why']})")
    head = (f"{'track':>5} {'t0_ms':>7} {'t1_ms':>7} {'life_ms':>7} {'pts':>4} {'x0_mm':>7} {'y0_mm':>7} "
            f"{'dx_mm':>7} {'dy_mm':>7} {'speed_m/s':>9} {'area_mm2':>9} {'period_ms':>9} {'rot':>4}")
    for m, r in res["methods"].items():
        s = r["summary"]
        if m == "A":
            how = f"A (paper classes, r {fmt(p['r_um'])} um, dV/dt {p['deriv']} difference)"
        else:
            ph = (f"delay tau {fmt(p['tau_ms'])} ms" if p["phase"] == "delay" else "(V, dV/dt)")
            how = f"B (phase singularities, phase {ph}, V* {fmt(p['vstar_mV'])} mV, merge {fmt(p['merge_um'])} um)"
        print(f"{how}: {s['snapshots']} snapshots {fmt(s['t_first_ms'])}..{fmt(s['t_last_ms'])} ms, "
              f"{s['tips']} tips (per snapshot mean {s['tips_per_snapshot_mean']:.3g}, max "
              f"{s['tips_per_snapshot_max']}), {s['tracks']} track(s), {s['tracks_long']} lasting over "
              f"{fmt(p['min_life_ms'])} ms; mean speed {fmt(s['mean_speed_m_s'])} m/s; "
              f"{fmt(r['ms_per_snapshot'])} ms per snapshot")
        shown = [t for t in r["tracks"] if t["long"] or a.all_tracks]
        if shown:
            print(head)
        for t in shown:
            print(f"{t['track']:>5} {t['t_start_ms']:>7.6g} {t['t_end_ms']:>7.6g} {t['lifetime_ms']:>7.4g} "
                  f"{t['points']:>4} {t['x_start_um'] / 1000:>7.4g} {t['y_start_um'] / 1000:>7.4g} "
                  f"{t['drift_x_um'] / 1000:>7.3g} {t['drift_y_um'] / 1000:>7.3g} {fmt(t['mean_speed_m_s']):>9} "
                  f"{fmt(t['meander_area_mm2']):>9} {fmt(t['period_ms']):>9} {t['rotation'] or '-':>4}")
        hidden = len(r["tracks"]) - len(shown)
        if hidden:
            print(f"      ({hidden} tracks of {fmt(p['min_life_ms'])} ms or less not listed; --all-tracks)")
        if p["jump_um"] > 0:
            lr = [q for q in r["rotors"] if q["long"]]
            print(f"{m} rotors (tracks joined across tip jumps within {fmt(p['jump_um'])} um, starting up to "
                  f"{fmt(p['jump_early_ms'])} ms before to a snapshot + {fmt(p['gap_ms'])} ms after the end): "
                  f"{s['rotors']}, {s['rotors_long']} lasting over {fmt(p['min_life_ms'])} ms, "
                  f"{s['jumps_long']} jump(s) in those")
            if lr:
                print(f"{'rotor':>5} {'t0_ms':>7} {'t1_ms':>7} {'life_ms':>7} {'jumps':>5} {'maxjump_mm':>10} "
                      f"{'x_mean_mm':>9} {'y_mean_mm':>9} {'speed_m/s':>9} {'area_mm2':>9} {'period_ms':>9} "
                      f"{'rot':>4}  tracks")
            for q in lr:
                print(f"{q['rotor']:>5} {q['t_start_ms']:>7.6g} {q['t_end_ms']:>7.6g} {q['lifetime_ms']:>7.4g} "
                      f"{q['jumps']:>5} {q['max_jump_um'] / 1000:>10.3g} {q['x_mean_um'] / 1000:>9.4g} "
                      f"{q['y_mean_um'] / 1000:>9.4g} {fmt(q['mean_speed_m_s']):>9} "
                      f"{fmt(q['meander_area_mm2']):>9} {fmt(q['period_ms']):>9} {q['rotation'] or '-':>4}  "
                      + ",".join(str(k) for k in q["tracks"]))
    if "agreement" in res:
        g = res["agreement"]
        print(f"A vs B: same number of tips in {g['snapshots_same_count']} of {g['snapshots_both']} common "
              f"snapshots; A tip to nearest B tip: median {fmt(g['median_distance_um'])} um, 90 % "
              f"{fmt(g['p90_distance_um'])} um, max {fmt(g['max_distance_um'])} um")
    ts = res["timing_s"]
    setup = ", ".join(f"{k[0]} setup {ts[k]:.3g} s" for k in ("A_setup_s", "B_setup_s") if k in ts)
    print(f"time: {ts['total_s']:.3g} s in all (reading {ts['read_s']:.3g} s, KD-tree {ts['tree_s']:.3g} s, {setup})")


def write_csv(res, path):
    """One CSV row per tracked tip (method, track, t_ms, x_um, y_um, long) to path."""
    try:
        with open(path, "w") as fh:
            fh.write("method,track,t_ms,x_um,y_um,long\n")
            for m, r in res["methods"].items():
                for t in r["tracks"]:
                    for tt, xx, yy in t["points_t_x_y"]:
                        fh.write(f"{m},{t['track']},{tt:.6g},{xx:.3f},{yy:.3f},{int(t['long'])}\n")
    except OSError as e:
        raise UserError(f"{path}: {e.strerror}")


def write_png(res, T, path, zoom=False):
    """The trajectory figure of analyse()'s (res, T) to path (PNG)."""
    """The figure of the tracks over the tissue (optionally zoomed on them) to path."""
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    ms = list(res["methods"])
    x0, x1 = (T["x"].min() - T["W"] / 2) / 1000, (T["x"].max() + T["W"] / 2) / 1000
    y0, y1 = (T["y"].min() - T["L"] / 2) / 1000, (T["y"].max() + T["L"] / 2) / 1000
    longs = {m: [t for t in res["methods"][m]["tracks"] if t["long"]] for m in ms}
    allp = np.array([p for m in ms for t in longs[m] for p in t["points_t_x_y"]]).reshape(-1, 3)
    if zoom and len(allp):
        pad = max(0.2, 0.1 * max(np.ptp(allp[:, 1]), np.ptp(allp[:, 2])) / 1000)
        x0, x1 = allp[:, 1].min() / 1000 - pad, allp[:, 1].max() / 1000 + pad
        y0, y1 = allp[:, 2].min() / 1000 - pad, allp[:, 2].max() / 1000 + pad
    h = min(7.0, max(3.0, 4.0 * (y1 - y0) / max(x1 - x0, 1e-9)))
    fig, axes = plt.subplots(1, len(ms), figsize=(4.2 * len(ms) + 1.2, h + 1.0), squeeze=False,
                             constrained_layout=True)
    if len(allp):    # colours over the plotted tracks' times
        tmin, tmax = allp[:, 0].min(), allp[:, 0].max()
    else:
        tmin = min(res["methods"][m]["summary"]["t_first_ms"] for m in ms)
        tmax = max(res["methods"][m]["summary"]["t_last_ms"] for m in ms)
    sc = None
    for ax, m in zip(axes[0], ms):
        ax.add_patch(plt.Rectangle(((T["x"].min() - T["W"] / 2) / 1000, (T["y"].min() - T["L"] / 2) / 1000),
                                   (T["x"].max() - T["x"].min() + T["W"]) / 1000,
                                   (T["y"].max() - T["y"].min() + T["L"]) / 1000,
                                   fill=False, ec="0.6", lw=0.8))
        for t in longs[m]:
            p = np.array(t["points_t_x_y"])
            ax.plot(p[:, 1] / 1000, p[:, 2] / 1000, "-", color="0.7", lw=0.6, zorder=1)
            sc = ax.scatter(p[:, 1] / 1000, p[:, 2] / 1000, c=p[:, 0], s=6, cmap="viridis",
                            vmin=tmin, vmax=max(tmax, tmin + 1e-9), zorder=2)
        s = res["methods"][m]["summary"]
        name = "A: paper classes" if m == "A" else "B: phase singularities"
        ax.set_title(f"{name}\n{s['tracks_long']} of {s['tracks']} tracks last over "
                     f"{fmt(res['parameters']['min_life_ms'])} ms", fontsize=9)
        ax.set_xlim(x0, x1)
        ax.set_ylim(y0, y1)
        ax.set_aspect("equal")
        ax.set_xlabel("x (mm, across fibres)")
        ax.set_ylabel("y (mm, along fibres)")
    if sc is not None:
        fig.colorbar(sc, ax=axes[0].tolist(), label="t (ms)", shrink=0.8)
    fig.suptitle(f"{os.path.basename(res['file'])}: tip trajectories, I = {fmt(res['iso_mV'])} mV", fontsize=10)
    try:
        fig.savefig(path, dpi=130)
    except OSError as e:
        raise UserError(f"{path}: {e.strerror}")
    finally:
        plt.close(fig)


def main(argv):
    """The command python3 -m cardem.tips: exit status."""
    a = parse(argv)
    res, T = _analyse(a)
    if a.csv:
        write_csv(res, a.csv)
    if a.png:
        write_png(res, T, a.png, a.zoom)
    if a.json:
        for r in res["methods"].values():
            for t in r["tracks"]:
                if not t["long"]:
                    t.pop("points_t_x_y")
            r["rotors"] = [q for q in r["rotors"] if q["long"]]
        print(json.dumps(json_clean(res), indent=1, allow_nan=False))
    else:
        print_text(res, a)
    return 0


if __name__ == "__main__":
    cli(main, "cardem.tips")
