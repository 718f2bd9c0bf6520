#!/usr/bin/python3
"""study.py — the study at full size in one resumable command: M, E, MR, ER and ER_bosch
on 1200 x 400 cells for 4 s, each with its S2 searched, run in checkpointed segments and analysed.

    studies/study.py [--dir out/study/full] [--cases E,ER,M,MR,ER_bosch]  # do what is left; run again to go on
    studies/study.py --status [--dir DIR]                             # what is done, what is left, how long
    studies/study.py --quick                                          # the code path on 60 x 30 cells (~2 min)

What it does, case after case, in DIR/CASE/ (each step recorded when it is done, so
that a stopped machine loses at most the step that was running, and for the
long runs at most one segment):
  s2        cardem.s2_search on the case's pipeline at the study's size (resumable:
            --dir DIR/CASE/s2_rK), over the S2 time window of SEARCH and the regions of
            REGIONS (fractions of the tissue), the first region with a sustained spiral
            winning; M and MR search with the mechanics on their own 1 ms step
            (SEARCH_MECH_EVERY: a longer one does not converge at full size).
            Result: s2.json.
  run       the case's pipeline (four_cases.plan: probes 1-5 with V (and SL) every step,
            activation from t = 0 and from S2, snapshots of V (M, MR: and x, y, strain,
            fibre_strain) every SNAPSHOT_MS) with the S2 found, in segments of --segment-ms
            (DIR/CASE/seg_TTTT.h5), each restored from the checkpoint DIR/CASE/run.ckpt.h5
            (written every 50 ms of tissue); wall per segment in segments.json.
  across    the plane wave across the fibres for the CV across (four_cases.plan): DIR/CASE_across.h5.
  join      cardem.join --virtual of the segments: DIR/CASE.h5 (snapshots read in place).
  analyse   four_cases.analyse_case (CV, DF over 1000-3000 ms, tips, strain) and the DF at all
            five probes: DIR/CASE.json and the figures.
Then the report: --out (default docs/results/study.md, between the markers
<!-- study:begin --> and <!-- study:end -->) and --csv (docs/results/study.csv), one row
per case, units in the column names; figures in --fig-dir (default docs/results/study/).

How long on 2 cores (priors from docs/performance.md, replaced by the rates this run
measures): about 0.72 s of wall per ms of tissue for E, ER, ER_bosch, 2.5 s for M and MR;
an S2 search 6-8 trials of S2 + 400 ms. --status prints the plan with the rates it uses.
"""
import glob
import json
import math
import os
import shlex
import subprocess
import tempfile
import time
from types import SimpleNamespace

import numpy as np

import four_cases as fc
from cardem import psd as cardem_psd
from cardem.cli import Parser, UserError, cli, read_json, write_json
from cardem.io import open_h5
from cardem.pipeline import load_pipeline, number

ROOT = fc.ROOT
PY = "/usr/bin/python3"
CASES = ("M", "E", "MR", "ER", "ER_bosch")
BEGIN, END = "<!-- study:begin -->", "<!-- study:end -->"
SNAPSHOT_MS = 2.0       # one snapshot interval for every case, so their tip statistics compare
CHECKPOINT_MS = 50.0
# M, MR searches, across strips and dt/2 runs: the mechanics every 50 steps (1 ms, the pipelines' own step;
# the electrics do not depend on it with strain_source cell). At full size the implicit DEM's Newton does not
# converge with 1000 (20 ms): the S1 run of M's search stopped at 100-120 ms (2026-12-24).
SEARCH_MECH_EVERY = 50

# The sizes: full is the study's; quick the same pipelines on a small tissue for a short time.
SIZES = {
    "full": {"pipeline": "pipelines/tissue/{case}.yaml", "derived": True, "cells": (1200, 400), "D_nS": 600.0,
             "s1_rows": 15, "duration_ms": 4000.0, "window_ms": (1000.0, 3000.0), "observe_ms": 400.0,
             "segment_ms": 500.0, "conv_ms": 2000.0, "conv_mech_ms": 500.0},
    "quick": {"pipeline": "pipelines/tissue/{case}.yaml", "derived": True, "cells": (60, 30), "D_nS": 55.0,
              "s1_rows": 4, "duration_ms": 300.0, "window_ms": (100.0, 300.0), "observe_ms": 40.0,
              "segment_ms": 120.0, "conv_ms": 300.0, "conv_mech_ms": 150.0},
}
# S2 time windows of the search (t_min, t_max, step, tol; ms). Full: around what the searches
# of docs/results/tissue_s2.md found with the calibrated cell (E 194, ER 112); M, MR, ER_bosch
# not searched before, hence wider.
SEARCH = {
    "full": {"E": (182, 206, 8, 3), "ER": (100, 120, 6, 3), "ER_bosch": (100, 140, 10, 3),
             "M": (180, 228, 12, 3), "MR": (100, 130, 10, 3)},
    "quick": {"E": (200, 240, 40, 20), "M": (200, 240, 40, 20), "ER": (60, 100, 40, 20), "MR": (60, 100, 40, 20),
              "ER_bosch": (60, 100, 40, 20)},
}
# S2 regions tried in turn, as fractions (x0, x1, y0, y1) of the tissue's fibres and rows; the
# band at rows 200-299 of 400 keeps the rotors off the bottom border (tissue_s2.md). E first
# tries the wider band its earlier searches needed.
BAND_HALF = (0.0, 0.5, 0.5, 0.75)
BAND_WIDE = (0.0, 0.75, 0.5, 0.75)
REGIONS = {"E": (BAND_WIDE, BAND_HALF), "M": (BAND_WIDE, BAND_HALF)}
DEFAULT_REGIONS = (BAND_HALF, BAND_WIDE)
# Wall seconds per ms of tissue on 2 threads before this run measured its own (docs/performance.md:
# E 4 s in 48.5 min; M 2.74 h per 4 s); a search trial pair on 1 thread each runs at about this rate too.
PRIOR_S_PER_MS = {"E": 0.72, "ER": 0.72, "ER_bosch": 0.72, "M": 2.5, "MR": 2.5}
PRIOR_SEARCH_S_PER_MS = {"E": 0.72, "ER": 0.72, "ER_bosch": 0.72, "M": 1.1, "MR": 1.1}


# ---- bookkeeping -----------------------------------------------------------------

def case_dir(a, case):
    return os.path.join(a.dir, case)


def rec_path(a, case, name):
    return os.path.join(case_dir(a, case), name + ".json")


def read_rec(a, case, name):
    return read_json(rec_path(a, case, name))


def write_rec(a, case, name, rec):
    p = rec_path(a, case, name)
    os.makedirs(os.path.dirname(p), exist_ok=True)
    write_json(p, rec)


def seg_prefix(name):
    """File prefix of a run's segments and records: none for the main run, "name_" for a variant."""
    return "" if name == "run" else name + "_"


def ckpt_path(a, case, name="run"):
    return os.path.join(case_dir(a, case), name + ".ckpt.h5")


def checkpoint_time(path):
    """t_ms of a checkpoint, or 0 when there is none."""
    if not os.path.exists(path):
        return 0.0
    with open_h5(path) as f:
        return float(f.attrs["t_ms"])


def log(msg):
    print(f"study.py {time.strftime('%H:%M:%S')}: {msg}", flush=True)


def run(cmd, what, ok=(0,)):
    """Run a command from the source tree; UserError naming what with its last error line unless its exit
    status is in ok."""
    env = dict(os.environ)
    env.setdefault("OMP_WAIT_POLICY", "passive")
    env["PYTHONPATH"] = os.pathsep.join(p for p in (os.path.join(ROOT, "build", "python"), env.get("PYTHONPATH"))
                                        if p)
    # os.wait4 instead of subprocess.run: the child's own peak memory (ru_maxrss) comes with its status
    with tempfile.TemporaryFile("w+") as fo, tempfile.TemporaryFile("w+") as fe:
        try:
            child = subprocess.Popen(cmd, stdout=fo, stderr=fe, text=True, cwd=ROOT, env=env)
        except OSError as e:
            raise UserError(f"{cmd[0]}: cannot run ({e.strerror})")
        _, status, usage = os.wait4(child.pid, 0)
        child.returncode = os.waitstatus_to_exitcode(status)
        fo.seek(0)
        fe.seek(0)
        p = SimpleNamespace(returncode=child.returncode, stdout=fo.read(), stderr=fe.read(),
                            max_rss_mb=usage.ru_maxrss / 1024.0)
    if p.returncode not in ok:
        lines = [ln for ln in p.stderr.splitlines() if "error" in ln] or p.stderr.splitlines() or ["?"]
        raise UserError(f"{what} failed (exit {p.returncode}): {lines[-1]}")
    return p


# ---- the plan of a case ----------------------------------------------------------

def region_of(frac, nx, ny):
    x0, x1, y0, y1 = frac
    return {"x_cells": [int(round(x0 * nx)), int(round(x1 * nx))], "y_cells": [int(round(y0 * ny)),
                                                                               int(round(y1 * ny))]}


fc.SIZES.update({"study_" + name: cfg for name, cfg in SIZES.items()})   # four_cases.plan reads them there


def fc_args(a, case, t_s2):
    """The namespace four_cases.plan reads, for this size and S2 time."""
    return SimpleNamespace(size="study_" + a.size, s2={case: t_s2}, duration=None, coarse_dem=False)


def case_plan(a, case, t_s2, region):
    """(pipeline, main sets, across sets) of a case with S2 at t_s2 on region."""
    pipe, main, across = fc.plan(fc_args(a, case, t_s2), case)
    if case in fc.EM:   # the implicit DEM's step for the runs that only need the electrics (SEARCH_MECH_EVERY)
        across = [s for s in across if s not in fc.COARSE_DEM] + [f"stages.mechanics.every_steps={SEARCH_MECH_EVERY}"]
    main = [s for s in main if not s.startswith("output.snapshot_every_ms=")]
    main += [f"stimuli.1.region={fc.flow(region)}", f"output.snapshot_every_ms={SNAPSHOT_MS:g}",
             "output.flush_every_ms=100"]
    if case in fc.EM:   # the cell strain is in the probes (SL); four fields keep a case near 10 GB
        main.append(f"output.snapshot_fields={fc.flow(['Vm', 'x', 'y', 'fibre_strain'])}")
    return pipe, main, across


def cardem_cmd(a, pipe, out, sets, *extra):
    cmd = [a.cardem, "run", pipe, "--output", out, "--quiet", "--threads", str(a.threads)]
    for s in sets:
        cmd += ["--set", s]
    return cmd + list(extra)


# ---- the steps -------------------------------------------------------------------

def step_s2(a, case):
    """Search the S2 time (and region) at the study's size; s2.json."""
    done = read_rec(a, case, "s2")
    if done:
        return done
    cfg = SIZES[a.size]
    nx, ny = cfg["cells"]
    t_min, t_max, step, tol = SEARCH[a.size][case]
    pipe, main, _ = case_plan(a, case, t_max, region_of(BAND_HALF, nx, ny))
    base = [s for s in main if not s.startswith(("stimuli.1.", "stages.analysis=", "probes=", "output.snapshot",
                                                  "time.duration_ms="))]
    # one activation instance, which the search moves to S2 (its classifier counts from there)
    base += ["stages.analysis={module: activation}", "probes=~", "output.snapshot_every_ms=0",
             "output.snapshot_fields=~"]
    if case in fc.EM:
        base.append(f"stages.mechanics.every_steps={SEARCH_MECH_EVERY}")
    tried = []
    w0 = time.monotonic()
    for k, frac in enumerate(REGIONS.get(case, DEFAULT_REGIONS)):
        region = region_of(frac, nx, ny)
        cmd = [PY, "-m", "cardem.s2_search", pipe, "--t-min", f"{t_min:g}", "--t-max", f"{t_max:g}",
               "--step", f"{step:g}", "--tol", f"{tol:g}", "--observe", f"{cfg['observe_ms']:g}", "--json",
               "--jobs", str(a.jobs), "--threads", str(max(1, a.threads // a.jobs)),
               "--dir", os.path.join(case_dir(a, case), f"s2_r{k}"), "--cardem", a.cardem,
               "--set", f"stimuli.1.region={fc.flow(region)}"]
        for s in base:
            cmd += ["--set", s]
        log(f"{case}: S2 search on fibres {region['x_cells']}, rows {region['y_cells']}, "
            f"{t_min:g}-{t_max:g} ms")
        p = run(cmd, f"{case}: the S2 search", ok=(0, 1))   # 1: searched, no spiral found
        r = json.loads(p.stdout)
        tried.append({"region": region, "found": r["found"], "t_s2_ms": r.get("t_s2_ms"), "bracket": r.get("bracket"),
                      "note": r.get("note"), "trials": [{k2: t[k2] for k2 in ("t_s2_ms", "class", "wall_s")}
                                                        for t in r["trials"]], "dir": r.get("workdir")})
        log(f"{case}: " + ", ".join(f"{t['t_s2_ms']:g} ms {t['class']}" for t in r["trials"]))
        if r["found"]:
            break
    best = next((t for t in tried if t["found"]), None)
    rec = {"found": best is not None, "t_s2_ms": best["t_s2_ms"] if best else t_max,
           "region": (best or tried[0])["region"], "searches": tried, "wall_s": time.monotonic() - w0,
           "mechanics_every_steps_in_search": SEARCH_MECH_EVERY if case in fc.EM else None}
    if not best:
        rec["note"] = "no sustained spiral in the window on any region: the run uses t-max on the first region"
    write_rec(a, case, "s2", rec)
    return rec


def segments(a, case, name="run"):
    """The segment files of a case's run `name` in time order."""
    prefix = seg_prefix(name)
    files = glob.glob(os.path.join(case_dir(a, case), prefix + "seg_*.h5"))
    return sorted(files, key=lambda p: float(os.path.basename(p)[len(prefix) + 4:-3]))


def run_segments(a, case, name, pipe, sets, end, seg_ms):
    """Run `name` of a case to end (ms) in checkpointed segments: name.ckpt.h5, [name_]seg_TTTT.h5 and
    the wall per segment in the record [name_]segments (the main run: run.ckpt.h5, seg_*, segments)."""
    prefix = seg_prefix(name)
    ck = ckpt_path(a, case, name)
    rec = prefix + "segments"
    walls = read_rec(a, case, rec) or {"segments": []}
    while True:
        t = checkpoint_time(ck)
        if t >= end - 1e-9:
            return walls
        nxt = min(end, (math.floor(t / seg_ms + 1e-9) + 1) * seg_ms)
        out = os.path.join(case_dir(a, case), f"{prefix}seg_{int(round(t)):04d}.h5")
        extra = ["--set", f"time.duration_ms={nxt:g}", "--checkpoint", ck, "--checkpoint-every",
                 f"{CHECKPOINT_MS:g}"] + (["--restore", ck] if t > 0 else [])
        log(f"{case}: {name} {t:g} -> {nxt:g} ms ({left_text(a)})")
        w0 = time.monotonic()
        p = run(cardem_cmd(a, pipe, out, sets, *extra), f"{case}: {name} {t:g}-{nxt:g} ms")
        walls["segments"].append({"from_ms": t, "to_ms": nxt, "wall_s": time.monotonic() - w0, "file": out,
                                  "threads": a.threads, "max_rss_mb": p.max_rss_mb})
        write_rec(a, case, rec, walls)


def step_run(a, case, s2):
    """The case to the end, in checkpointed segments."""
    cfg = SIZES[a.size]
    pipe, main, _ = case_plan(a, case, s2["t_s2_ms"], s2["region"])
    return run_segments(a, case, "run", pipe, main, cfg["duration_ms"], a.segment_ms or cfg["segment_ms"])


# ---- convergence: the same case at dt / 2, and (M, MR) at half the mechanics step ----

def conv_variants(a, case, s2):
    """({name: (pipeline, sets, end ms)} of the convergence runs of a case, its across sets, its dt)."""
    cfg = SIZES[a.size]
    pipe, main, across = case_plan(a, case, s2["t_s2_ms"], s2["region"])
    dt = number(load_pipeline(os.path.join(ROOT, pipe))["time"]["dt_ms"], "time.dt_ms")
    quiet = ["output.snapshot_every_ms=0", "output.snapshot_fields=~"]
    # dt / 2 for the ionic, SAC, myofilament and coupling steps; the mechanics on its own step (its
    # step leaves the electrics bit for bit the same: strain_source cell), cheap
    mech = [f"stages.mechanics.every_steps={2 * SEARCH_MECH_EVERY}"] if case in fc.EM else []
    v = {"conv_dt2": (pipe, main + [f"time.dt_ms={dt / 2:g}"] + quiet + mech, cfg["conv_ms"])}
    if case in fc.EM:   # the mechanics step halved: 1 ms -> 0.5 ms, over the S1 contraction
        v["conv_mech2"] = (pipe, main + ["stages.mechanics.every_steps=25"], cfg["conv_mech_ms"])
    return v, across, dt


def step_convergence(a, case, s2):
    """The convergence runs of a case (resumable), and the plane wave across at dt / 2."""
    cfg = SIZES[a.size]
    variants, across, dt = conv_variants(a, case, s2)
    for name, (pipe, sets, end) in variants.items():
        run_segments(a, case, name, pipe, sets, end, a.segment_ms or cfg["segment_ms"])
    run_once(a, case, "conv_dt2_across", variants["conv_dt2"][0], os.path.join(a.dir, f"{case}_conv_dt2_across.h5"),
             across + [f"time.dt_ms={dt / 2:g}"], "the plane wave across the fibres at dt / 2")


def run_once(a, case, rec, pipe, out, sets, what):
    """One short cardem run of a case, recorded as rec when done (skipped when it is)."""
    if read_rec(a, case, rec):
        return
    log(f"{case}: {what}")
    w0 = time.monotonic()
    run(cardem_cmd(a, pipe, out, sets), f"{case}: {what}")
    write_rec(a, case, rec, {"file": out, "wall_s": time.monotonic() - w0})


def joined(a, case, name="run"):
    """A run's segments joined (virtual snapshots) into DIR/CASE.h5 (the main run, record "join") or
    DIR/CASE_name.h5 (a variant, record "join_name"); joined again only when its segments change."""
    out = os.path.join(a.dir, f"{case}.h5" if name == "run" else f"{case}_{name}.h5")
    rec = "join" if name == "run" else f"join_{name}"
    segs = segments(a, case, name)
    if read_rec(a, case, rec) != {"segments": segs} or not os.path.exists(out):
        run([PY, "-m", "cardem.join", *segs, "-o", out, "--virtual", "--force"], f"{case}: joining {name}")
        write_rec(a, case, rec, {"segments": segs})
    return out


def analyse_convergence(a, case):
    """CV along and across, DF at the five probes (dt vs dt / 2), fibre strain range (mechanics step vs half)."""
    cfg = SIZES[a.size]
    main = os.path.join(a.dir, f"{case}.h5")
    dt2 = joined(a, case, "conv_dt2")
    cl = [fc.s2_search.classify_file(p) for p in (main, dt2)]
    last = [f["last_activation_ms"] for _, f in cl]
    k = int(np.argmin(last))   # the same window for both: the earlier end of the re-entry
    w = fc.df_window((cfg["window_ms"][0], cfg["conv_ms"]), *cl[k], read_rec(a, case, "s2")["t_s2_ms"])
    out = {"case": case, "window_ms": list(w), "rows": []}

    def row(quantity, unit, ref, half, what):
        d = None if ref is None or half is None else half - ref
        out["rows"].append({"quantity": quantity, "unit": unit, "at_step": ref, "at_half_step": half,
                            "difference": d, "relative": d / ref if d is not None and ref else None, "step": what})

    row("CV along", "cm/s", 100 * fc.cv_along(main)["paper_m_s"], 100 * fc.cv_along(dt2)["paper_m_s"], "dt")
    across = [os.path.join(a.dir, f"{case}_across.h5"), os.path.join(a.dir, f"{case}_conv_dt2_across.h5")]
    row("CV across", "cm/s", *(100 * fc.cv_measures(p, "across")["paper_m_s"] for p in across), "dt")
    # when the re-entry ends: the main run is longer than conv_ms, so only an end before conv_ms compares
    ends = [t if t < cfg["conv_ms"] - 50.0 else None for t in last]
    row(f"last activation (before {cfg['conv_ms']:g} ms)", "ms", *ends, "dt")
    d_ref, d_half = probe_dfs(a, main, w), probe_dfs(a, dt2, w)
    for lab in fc.PROBE_AT:
        row(f"DF cell {lab}", "Hz", d_ref[lab]["DF_Hz"], d_half[lab]["DF_Hz"], "dt")
        row(f"1/CL cell {lab}", "Hz", d_ref[lab]["CL_Hz"], d_half[lab]["CL_Hz"], "dt")
    if case in fc.EM:
        mech = joined(a, case, "conv_mech2")
        t1 = cfg["conv_mech_ms"]
        r_ref = fc.cardem_strain.field_range(main, "fibre_strain", 0.0, t1)[2]
        r_half = fc.cardem_strain.field_range(mech, "fibre_strain", 0.0, t1)[2]
        row(f"fibre strain min (0-{t1:g} ms)", "1", r_ref["min"], r_half["min"], "mechanics")
        row(f"fibre strain max (0-{t1:g} ms)", "1", r_ref["max"], r_half["max"], "mechanics")
        with open_h5(main) as f, open_h5(mech) as g:   # the electrics do not see the mechanics step
            n = g["probes/3/Vm"].shape[0]
            out["electrics_identical"] = bool(np.array_equal(f["probes/3/Vm"][:n], g["probes/3/Vm"][:]))
    write_rec(a, case, "convergence", out)
    return out


def step_across(a, case, s2):
    pipe, _, across = case_plan(a, case, s2["t_s2_ms"], s2["region"])
    run_once(a, case, "across", pipe, os.path.join(a.dir, f"{case}_across.h5"), across,
             "the plane wave across the fibres")


def probe_dfs(a, path, window):
    """DF (Hz) and 1/CL at all five probes over the window: the spread across probes."""
    t0, t1 = window
    fmin = max(0.5, math.ceil(1e6 / (t1 - t0)) / 1000.0)
    r = cardem_psd.spectra(path, probes=tuple(fc.PROBE_AT), from_ms=t0, to_ms=t1, fmin_hz=fmin, exe=a.psd,
                           option="--psd")
    out = {}
    for s in r["doc"]["series"]:
        lab = s["name"].split()[1].split("/")[0]
        ok = bool(s.get("peak") and s.get("cycles"))
        out[lab] = {"DF_Hz": s.get("DF_Hz") if ok else None, "CL_Hz": s.get("CL_Hz") if ok else None}
    return out


def step_analyse(a, case):
    """four_cases' measures of the case, the DF at all probes, the figures: CASE.json."""
    ns = analysis_ns(a)
    res = fc.analyse_case(ns, case, SIZES[a.size]["window_ms"])
    res["df_probes"] = probe_dfs(a, res["file"], res["window_ms"])
    res.pop("spectra", None)
    res["shortening"] = shortening(res["file"]) if case in fc.EM else None
    res["extract"] = write_extract(a, case, res)
    for m in ("A", "B"):   # the tracks live in the extract, not in the record
        res["tips"][m].pop("long_tracks", None)
    write_rec(a, case, "analysis", res)
    return res


def write_extract(a, case, res):
    """The small HDF5 extract a doc needs when the runs are gone: the probes' traces every 0.25 ms
    (float32), the activation maps (first activation from t = 0 and from S2), the long tip tracks."""
    import h5py
    d = os.path.join(a.fig_dir, "data")
    os.makedirs(d, exist_ok=True)
    out = os.path.join(d, f"study_{a.size}_{case}.h5")
    z = {"compression": "gzip", "compression_opts": 6, "shuffle": True}
    with open_h5(res["file"]) as f, h5py.File(out + ".tmp", "w") as g:
        g.attrs["source"] = os.path.abspath(res["file"])
        g.attrs["made_by"] = "studies/study.py (write_extract)"
        for lab in f["probes"]:
            src = f["probes"][lab]
            t = src["time_ms"][:]
            k = max(1, int(round(0.25 / (t[1] - t[0])))) if t.size > 1 else 1
            for name in src:
                v = src[name][::k]
                g.create_dataset(f"probes/{lab}/{name}", data=v.astype("f8" if name == "time_ms" else "f4"), **z)
        for grp in ("activation", "activation@all"):
            if f"analysis/{grp}/t_first_ms" in f:
                g.create_dataset(f"activation/{grp}/t_first_ms", data=f[f"analysis/{grp}/t_first_ms"][:]
                                 .astype("f4"), **z)
        for m in ("A", "B"):
            for i, tr in enumerate(res["tips"][m].get("long_tracks", [])):
                g.create_dataset(f"tips/{m}/track_{i:04d}", data=np.asarray(tr, "f4"), **z)
            g.attrs[f"tips_{m}_iso_mV"] = res["tips"]["iso_mV"]
    os.replace(out + ".tmp", out)
    return out


def shortening(path):
    """Cell-length shortening (%) at the probes from their SL traces: (max - min) / max over the run."""
    out = {}
    with open_h5(path) as f:
        for lab in fc.PROBE_AT:
            g = f"probes/{lab}"
            if f"{g}/SL" not in f:
                continue
            sl = f[f"{g}/SL"][:]
            out[lab] = float((np.nanmax(sl) - np.nanmin(sl)) / np.nanmax(sl) * 100.0)
    return out


def analysis_ns(a):
    return SimpleNamespace(dir=a.dir, figures=a.figures, fig_dir=a.fig_dir, fig_prefix="study", size=a.size,
                           dpi=a.dpi, psd=a.psd)


# ---- sensitivity: one-at-a-time on the small tissue -------------------------------

# (name, --set path, baseline value, factors, cases, why). D sets the CV (the calibration of the
# coupling to the study's CV is the least certain of the tissue's parameters); the DEM's stiffness
# sets the strain the tissue shows (not the cells' own, which the SAC reads: strain_source cell);
# the SAC conductance sets how strongly that strain feeds back (the study's G, eq. 1, from one fit).
SENSITIVITY = [
    ("D_nS", "stages.coupling.D_nS", 55.0, (0.8, 1.25), ("E", "M"), "gap-junction conductance"),
    ("E_kPa", "stages.mechanics.E_kPa", 20.0, (0.5, 2.0), ("M",), "DEM Young's modulus along the fibre"),
    ("G_sac", "stages.sac.G", 0.0061, (0.5, 2.0), ("M",), "SAC conductance (nS/pF)"),
]
# the small tissue's M with the real-mass implicit DEM (the small pipelines' coarse DEM has no real strain)
SENS_MECH = ["stages.mechanics.scheme=implicit", "stages.mechanics.every_steps=50", "stages.mechanics.substeps=1",
             "stages.mechanics.mass_scale=1", "stages.mechanics.rho_inf=0.5"]


def sens_runs(a):
    """[(name, case, --set list)] of the sensitivity runs, the baselines first."""
    runs = [(f"{case}_base", case, []) for case in ("E", "M")]
    # another draw of the fibres' random offsets (tissue.seed; the layout's own uncertainty)
    runs += [(f"{case}_seed2", case, ["tissue.seed=2"]) for case in ("E", "M")]
    for key, path, base, factors, cases, _ in SENSITIVITY:
        for case in cases:
            for f in factors:
                runs.append((f"{case}_{key}_x{f:g}", case, [f"{path}={base * f:.6g}"]))
    return runs


def sens_size(a):
    return "quick" if a.size == "quick" else "small"


def step_sensitivity(a):
    """Run every sensitivity case (each recorded when done) and measure it; with --reanalyse the
    finished runs are measured again without running them."""
    d = os.path.join(a.dir, "sensitivity")
    os.makedirs(d, exist_ok=True)
    size = sens_size(a)
    ns = SimpleNamespace(size=size, s2={}, duration=None, coarse_dem=False)
    out = []
    for name, case, sets in sens_runs(a):
        rec = os.path.join(d, name + ".json")
        path = os.path.join(d, name + ".h5")
        old = read_json(rec)
        if old and not a.reanalyse:
            out.append(old)
            continue
        pipe, main, _ = fc.plan(ns, case)
        if old and os.path.exists(path):
            wall = old["wall_s"]
        else:
            main = main + (SENS_MECH if case in fc.EM else []) + sets
            log(f"sensitivity: {name}")
            w0 = time.monotonic()
            run(cardem_cmd(a, pipe, path, main), f"sensitivity run {name}")
            wall = time.monotonic() - w0
        with open_h5(path) as f:
            dur = float(f["meta"].attrs["duration_ms"])
        t_s2 = fc.s2_time(fc.load_pipeline(os.path.join(ROOT, pipe)), pipe) if size == "small" else \
            fc.SIZES["quick"]["s2_ms"]
        # the rate of the re-entry: from 100 ms after S2 to the end (a short window: 1/CL is the measure,
        # the DF's resolution is 1 / window)
        cls, facts = fc.s2_search.classify_file(path)
        window = fc.df_window((min(t_s2 + 100.0, 0.5 * (t_s2 + dur)), dur), cls, facts, t_s2)
        dfs = probe_dfs(a, path, window)
        tp = fc.tip_measures(path, case, t_s2)
        r = {"name": name, "case": case, "sets": sets, "wall_s": wall, "window_ms": list(window),
             "outcome": cls, "last_activation_ms": facts["last_activation_ms"],
             "cv_along_cm_s": 100 * fc.cv_along(path)["paper_m_s"],
             "df_cell1_hz": dfs["1"]["DF_Hz"], "df_cell5_hz": dfs["5"]["DF_Hz"],
             "cl_rate_cell1_hz": dfs["1"]["CL_Hz"], "cl_rate_cell5_hz": dfs["5"]["CL_Hz"],
             "tips_10ms": tp["A"]["tracks_long"], "tip_speed_cm_s": 100 * tp["A"]["mean_speed_m_s"]
             if tp["A"]["mean_speed_m_s"] is not None else None}
        if case in fc.EM:
            fs = fc.cardem_strain.field_range(path, "fibre_strain")[2]
            r.update({"strain_min": fs["min"], "strain_max": fs["max"]})
        write_json(rec, r)
        out.append(r)
    return out


def sensitivity_lines(sens):
    keys = [("cv_along_cm_s", "CV along (cm/s)", 2), ("df_cell1_hz", "DF cell 1 (Hz)", 2),
            ("df_cell5_hz", "DF cell 5 (Hz)", 2), ("cl_rate_cell1_hz", "1/CL cell 1 (Hz)", 2),
            ("cl_rate_cell5_hz", "1/CL cell 5 (Hz)", 2), ("tips_10ms", "tips > 10 ms", 0),
            ("tip_speed_cm_s", "tip speed (cm/s)", 1), ("strain_min", "fibre strain min", 4),
            ("strain_max", "fibre strain max", 4)]
    lines = ["", "**Sensitivity** (one at a time on the small tissue, 300 x 100 cells, D 55 nS, the small "
             "pipelines' S2, 600 ms; M with the real-mass implicit DEM; `seed2`: another draw of the fibre offsets; "
             "DF and 1/CL from 100 ms after S2 to the end; tips from S2 on; `study_sensitivity.csv`):", "",
             "| run | after S2 | " + " | ".join(k[1] for k in keys) + " |", "|---|---|" + "---:|" * len(keys)]
    for r in sens:
        cells = []
        for k, _, nd in keys:
            v = r.get(k)
            cells.append("" if v is None else f"{v:.{nd}f}" if isinstance(v, float) else str(v))
        out = (r.get("outcome") or "").replace("_", " ")
        if r.get("last_activation_ms") is not None and out != "sustained spiral":
            out += f" (last activation {r['last_activation_ms']:.0f} ms)"
        lines.append(f"| {r['name']} | {out} | " + " | ".join(cells) + " |")
    return lines


# ---- status and prediction -------------------------------------------------------

def rate(a, case):
    """Wall s per ms of tissue: measured on this run's segments when there are any, else the prior."""
    segs = (read_rec(a, case, "segments") or {}).get("segments", [])
    ms = sum(s["to_ms"] - s["from_ms"] for s in segs)
    if ms > 0:
        return sum(s["wall_s"] for s in segs) / ms, "measured"
    k = SIZES[a.size]["cells"][0] * SIZES[a.size]["cells"][1] / 480000.0
    return PRIOR_S_PER_MS[case] * k, "prior"


def left(a):
    """[(case, step, wall s left, how)] for every step not yet done."""
    cfg = SIZES[a.size]
    k = cfg["cells"][0] * cfg["cells"][1] / 480000.0
    rows = []
    for case in a.cases:
        s2 = read_rec(a, case, "s2")
        if not s2:
            t_min, t_max, step, tol = SEARCH[a.size][case]
            n = len(np.arange(t_min, t_max + 1e-9, step)) + max(0, math.ceil(math.log2(step / tol)))
            # the S1 run to t_min once, then each trial from its checkpoint: S2 - t_min + observe
            trial = (0.5 * (t_max - t_min) + cfg["observe_ms"]) * PRIOR_SEARCH_S_PER_MS[case] * k
            s1 = t_min * PRIOR_S_PER_MS[case] * k
            rows.append((case, "s2", s1 + n * trial / max(1, a.jobs), f"about {n} trials"))
        r, how = rate(a, case)
        t = checkpoint_time(ckpt_path(a, case))
        if t < cfg["duration_ms"]:
            rows.append((case, "run", (cfg["duration_ms"] - t) * r, f"{t:g} of {cfg['duration_ms']:g} ms, "
                                                                     f"{r:.3g} s/ms ({how})"))
        if not read_rec(a, case, "analysis"):
            rows.append((case, "analyse", 600.0 * k if a.size == "full" else 10.0, "tips, PSD, CV, figures"))
        if case in a.conv_cases:
            conv = [("conv_dt2", cfg["conv_ms"], 2.0 if case not in fc.EM else 2.0 * PRIOR_SEARCH_S_PER_MS[case] / r)]
            if case in fc.EM:
                conv.append(("conv_mech2", cfg["conv_mech_ms"], 1.5))
            for name, end, factor in conv:
                t = checkpoint_time(ckpt_path(a, case, name))
                if t < end:
                    rows.append((case, name, (end - t) * r * factor, f"{t:g} of {end:g} ms"))
    return rows


def left_text(a):
    rows = left(a)
    return f"left: {len(rows)} steps, about {sum(r[2] for r in rows) / 3600:.2f} h"


def status(a):
    print(f"study at size {a.size} in {a.dir}, cases {', '.join(a.cases)}, {a.threads} threads")
    for case in a.cases:
        s2 = read_rec(a, case, "s2")
        segs = (read_rec(a, case, "segments") or {}).get("segments", [])
        ck = checkpoint_time(ckpt_path(a, case))
        an = read_rec(a, case, "analysis")
        where = (f"{s2['t_s2_ms']:g} ms on fibres {s2['region']['x_cells'][0]}-{s2['region']['x_cells'][1]}, rows "
                 f"{s2['region']['y_cells'][0]}-{s2['region']['y_cells'][1]}" + ("" if s2["found"] else " (no spiral)")
                 if s2 else "not searched")
        print(f"  {case:9s} S2 {where:44s} "
              f"run at {ck:g} ms ({len(segs)} segments, {sum(s['wall_s'] for s in segs) / 3600:.2f} h)  "
              f"{'analysed' if an else 'not analysed'}")
        if not s2:   # a search under way: its recorded trials
            done = []
            for rec in sorted(glob.glob(os.path.join(case_dir(a, case), "s2_r*", "trial_*.json"))):
                try:
                    t = read_json(rec)
                    done.append(f"{os.path.basename(os.path.dirname(rec))} {t['t_s2_ms']:g} ms {t['class']}")
                except (UserError, KeyError, TypeError):
                    done.append(f"{rec}: unreadable")
            if done:
                print(f"            search so far: {'; '.join(done)}")
    rows = left(a)
    for case, step, s, how in rows:
        print(f"  left: {case:9s} {step:8s} {s / 3600:6.2f} h  ({how})")
    print(f"  predicted wall time left: {sum(r[2] for r in rows) / 3600:.2f} h on {a.threads} threads")


# ---- the report ------------------------------------------------------------------

def fmt(v, nd=3):
    return "" if v is None or (isinstance(v, float) and not math.isfinite(v)) else f"{v:.{nd}f}"


def row_of(a, r, s2):
    """One CSV row of a case: the study's measures, units in the names."""
    A, B = r["tips"]["A"], r["tips"]["B"]
    lg = A.get("longest") or {}
    dfs = [p["DF_Hz"] for p in r["df_probes"].values() if p["DF_Hz"]]
    cls = [p["CL_Hz"] for p in r["df_probes"].values() if p["CL_Hz"]]
    fs = (r.get("strain") or {}).get("fibre_strain") or {}
    sh = list((r.get("shortening") or {}).values())
    segs = (read_rec(a, r["case"], "segments") or {}).get("segments", [])
    wall = sum(s["wall_s"] for s in segs)
    rss = [s["max_rss_mb"] for s in segs if s.get("max_rss_mb")]
    cells = r["cells_x"] * r["cells_y"]
    steps = sum(s["to_ms"] - s["from_ms"] for s in segs) / r["dt_ms"]
    return {
        "case": r["case"], "t_s2_ms": r["t_s2_ms"], "s2_found": int(bool(s2["found"])), "outcome": r["class"],
        "last_activation_ms": r["classify"]["last_activation_ms"],
        "df_from_ms": r["window_ms"][0], "df_to_ms": r["window_ms"][1],
        "cv_along_cm_s": 100 * r["cv_along"]["paper_m_s"], "cv_along_fit_cm_s": 100 * r["cv_along"]["fit_axis_m_s"],
        "cv_across_cm_s": 100 * r["cv_across"]["paper_m_s"],
        "cv_across_fit_cm_s": 100 * r["cv_across"]["fit_axis_m_s"],
        "df_cell1_hz": r["df_probes"].get("1", {}).get("DF_Hz"),
        "df_cell5_hz": r["df_probes"].get("5", {}).get("DF_Hz"),
        "df_probe_spread_hz": (max(dfs) - min(dfs)) if dfs else None,
        "cl_rate_cell1_hz": r["df_probes"].get("1", {}).get("CL_Hz"),
        "cl_rate_cell5_hz": r["df_probes"].get("5", {}).get("CL_Hz"),
        "cl_rate_spread_hz": (max(cls) - min(cls)) if cls else None,
        "tips_10ms": A["tracks_long"], "rotors": B["rotors_long"],
        "tip_speed_cm_s": 100 * A["mean_speed_m_s"] if A["mean_speed_m_s"] is not None else None,
        "drift_x_mm": lg.get("drift_x_um", float("nan")) / 1000 if lg else None,
        "drift_y_mm": lg.get("drift_y_um", float("nan")) / 1000 if lg else None,
        "meander_area_mm2": lg.get("meander_area_mm2") if lg else None,
        "strain_min": fs.get("min"), "strain_max": fs.get("max"),
        "shortening_pct": float(np.mean(sh)) if sh else None,
        "shortening_spread_pct": (max(sh) - min(sh)) if sh else None,
        "wall_h": wall / 3600, "cell_steps_per_s": cells * steps / wall if wall else None,
        "max_rss_gb": max(rss) / 1024.0 if rss else None,
        "cardem_revision": "+".join(run_revisions(segs)),
    }


def run_revisions(segs):
    """The git revisions of cardem that wrote a run's segments (/meta git_revision), in order of first use."""
    out = []
    for s in segs:
        if os.path.exists(s["file"]):
            with open_h5(s["file"]) as f:
                v = str(f["meta"].attrs.get("git_revision", "unknown"))
            if v not in out:
                out.append(v)
    return out


def own_revision():
    """This checkout's git revision (short), '-dirty' with uncommitted changes to anything but the results
    (docs/results/, which the report itself rewrites); 'unknown' outside git."""
    try:
        rev = subprocess.run(["git", "-C", ROOT, "rev-parse", "--short", "HEAD"], capture_output=True, text=True,
                             check=True).stdout.strip()
        dirty = subprocess.run(["git", "-C", ROOT, "status", "--porcelain", "--untracked-files=no"],
                               capture_output=True, text=True, check=True).stdout.splitlines()
    except (OSError, subprocess.CalledProcessError):
        return "unknown"
    dirty = [ln for ln in dirty if not ln[3:].startswith("docs/results/")]
    return rev + ("-dirty" if dirty else "")


def write_csv(path, rows):
    keys = list(rows[0])
    with open(path + ".tmp", "w") as fh:
        fh.write(",".join(keys) + "\n")
        for r in rows:
            fh.write(",".join(fmt(v, 6) if isinstance(v, float) else "" if v is None else str(v)
                              for v in (r[k] for k in keys)) + "\n")
    os.replace(path + ".tmp", path)


# The study's qualitative findings as comparisons of two cases: (finding, measure, case, relation,
# other case). "<" and ">": the first must differ from the second by more than the uncertainty;
# "~": they must agree within it.
FINDINGS = [
    ("MEF slows conduction in normal tissue", "cv_along_cm_s", "M", "<", "E"),
    ("MEF barely changes conduction with AF remodelling", "cv_along_cm_s", "MR", "~", "ER"),
    ("AF remodelling with AF3 does not reduce the CV", "cv_along_cm_s", "ER", "~", "E"),
    ("AF remodelling after Bosch reduces the CV", "cv_along_cm_s", "ER_bosch", "<", "E"),
    ("MEF lowers the dominant frequency (control)", "df_cell1_hz", "M", "<", "E"),
    ("MEF lowers the dominant frequency (AF3)", "df_cell1_hz", "MR", "<", "ER"),
    ("MEF raises the tip speed (control)", "tip_speed_cm_s", "M", ">", "E"),
    ("MEF raises the tip speed (AF3)", "tip_speed_cm_s", "MR", ">", "ER"),
    ("MEF raises the meander area (control)", "meander_area_mm2", "M", ">", "E"),
    ("MEF raises the meander area (AF3)", "meander_area_mm2", "MR", ">", "ER"),
    ("MEF destabilises the spiral: more tips (control)", "tips_10ms", "M", ">", "E"),
    ("MEF destabilises the spiral: more tips (AF3)", "tips_10ms", "MR", ">", "ER"),
    ("AF remodelling stabilises the spiral: fewer tips", "tips_10ms", "ER", "<", "E"),
    ("AF remodelling reduces contraction", "shortening_pct", "MR", "<", "M"),
    ("AF remodelling reduces the strain drastically", "strain_range", "MR", "<", "M"),
]


# the measures of a re-entry: a comparison needs one in both cases (cardem.s2_search's classes)
SPIRAL_MEASURES = ("df_cell1_hz", "tip_speed_cm_s", "meander_area_mm2", "tips_10ms")
REENTRY = ("sustained_spiral", "transient_reentry")


def uncertainty(measure, x, y, rows_by, conv):
    """The uncertainty a comparison of two values of a measure is judged against, and its source.
    CV: the largest relative change at dt/2 (convergence), at least 1 %; DF: the larger spread across
    the five probes of the two cases or the largest change at dt/2, at least 0.1 Hz; counts: 1; the
    rest (tip speed, meander, strain, shortening): 10 % of the larger value, a judgement (no estimate)."""
    if measure == "cv_along_cm_s":
        cv = [abs(r["relative"]) for c in conv for r in c["rows"]
              if r["quantity"].startswith("CV") and r["relative"] is not None]
        f = max(cv + [0.01])
        src = f"{100 * f:.2g} % (largest CV change at dt/2 {100 * max(cv):.2g} %, at least 1 %)" if cv else "1 %"
        return f * max(abs(x), abs(y)), src
    if measure == "df_cell1_hz":
        spread = [rows_by[c]["df_probe_spread_hz"] or 0.0 for c in rows_by]
        dd = [abs(r["difference"]) for c in conv for r in c["rows"]
              if r["quantity"].startswith("DF") and r["difference"] is not None]
        u = max(spread + dd + [0.1])
        return u, f"{u:.2g} Hz (probe spread, dt/2)"
    if measure == "tips_10ms":
        return 1.0, "1 tip"
    return 0.1 * max(abs(x), abs(y)), "10 % (judgement)"


def findings_lines(rows, conv):
    """Each of the study's findings: reproduced, not reproduced, or not decidable, with the numbers."""
    by = {r["case"]: dict(r, strain_range=(r["strain_max"] - r["strain_min"])
                          if r.get("strain_min") is not None and r.get("strain_max") is not None else None)
          for r in rows}
    lines = ["", "**The study's findings** (each a comparison of two cases; reproduced when the difference "
             "exceeds the uncertainty in the stated direction, or agrees within it for ~):", "",
             "| finding | measure | cases | values | uncertainty | here |", "|---|---|---|---|---|---|"]
    for text, m, c1, rel, c2 in FINDINGS:
        if c1 not in by or c2 not in by or by[c1].get(m) is None or by[c2].get(m) is None:
            lines.append(f"| {text} | {m} | {c1} {rel} {c2} | — | — | not decidable (a case or value missing) |")
            continue
        if m in SPIRAL_MEASURES and not all(by[c]["outcome"] in REENTRY for c in (c1, c2)):
            what = ", ".join(f"{c} {by[c]['outcome'].replace('_', ' ')}" for c in (c1, c2))
            lines.append(f"| {text} | {m} | {c1} {rel} {c2} | — | — | not decidable (no re-entry to compare: "
                         f"{what}) |")
            continue
        x, y = float(by[c1][m]), float(by[c2][m])
        if not (math.isfinite(x) and math.isfinite(y)):
            lines.append(f"| {text} | {m} | {c1} {rel} {c2} | {x:.4g}, {y:.4g} | — | not decidable |")
            continue
        u, src = uncertainty(m, x, y, by, conv)
        ok = {"<": x < y - u, ">": x > y + u, "~": abs(x - y) <= u}[rel]
        lines.append(f"| {text} | {m} | {c1} {rel} {c2} | {x:.4g} vs {y:.4g} | {src} | "
                     f"{'reproduced' if ok else '**not reproduced**'} |")
    return lines


def convergence_lines(a, conv):
    """The convergence table: each measure at the study's step and at half of it."""
    lines = ["", "**Numerical uncertainty** (the same case at half the step; `study_convergence.csv`): "
             "dt is the ionic, SAC, myofilament and coupling step (0.02 -> 0.01 ms), the mechanics step "
             "the implicit DEM's (1 -> 0.5 ms).", "",
             "| case | measure | at the step | at half the step | difference | relative |",
             "|---|---|---:|---:|---:|---:|"]
    for c in conv:
        for r in c["rows"]:
            nd = 4 if r["unit"] == "1" else 3
            lines.append(f"| {c['case']} | {r['quantity']} ({r['unit']}), {r['step']} | {fmt(r['at_step'], nd)} | "
                         f"{fmt(r['at_half_step'], nd)} | {fmt(r['difference'], nd)} | "
                         f"{fmt(100 * r['relative'], 2) + ' %' if r['relative'] is not None else ''} |")
        if "electrics_identical" in c:
            lines.append(f"| {c['case']} | V at cell 3 with the mechanics step halved | | | "
                         f"{'bit for bit the same' if c['electrics_identical'] else 'DIFFERS'} | |")
    return lines


def write_md(a, path, rows, results, argv, conv=()):
    revs = ", ".join(f"{r['case']} {r['cardem_revision']}" for r in rows)
    lines = [BEGIN, "", f"Generated by `studies/study.py {shlex.join(argv)}` at git revision {own_revision()} "
             f"(do not edit between the markers); size {a.size}, runs in `{fc.rel(a.dir)}/` made by cardem at "
             f"revision {revs}; every number also in `{fc.rel(a.csv)}`.", "",
             "| case | S2 (ms) | outcome | CV along (cm/s) | CV across (cm/s) | DF window (ms) | DF cell 1, 5 (Hz) | "
             "DF spread, "
             "5 probes (Hz) | 1/CL cell 1, 5 (Hz) | tips > 10 ms | rotors | tip speed (cm/s) | drift x, y (mm) | "
             "meander (mm²) | fibre strain | shortening (%) | wall (h) | cell-steps/s | memory (GB) |",
             "|---|---:|---|---:|---:|---|---|---:|---|---:|---:|---:|---|---:|---|---|---:|---:|---:|"]
    for r in rows:
        lines.append("| " + " | ".join([
            f"**{r['case']}**", f"{r['t_s2_ms']:g}" + ("" if r["s2_found"] else " (no spiral found)"),
            r["outcome"].replace("_", " ") + ("" if r["outcome"] != "transient_reentry" else
                                              f" (last activation {r['last_activation_ms']:.0f} ms)"),
            fmt(r["cv_along_cm_s"], 1), fmt(r["cv_across_cm_s"], 1), f"{r['df_from_ms']:g}-{r['df_to_ms']:g}",
            f"{fmt(r['df_cell1_hz'], 2)}, {fmt(r['df_cell5_hz'], 2)}", fmt(r["df_probe_spread_hz"], 2),
            f"{fmt(r['cl_rate_cell1_hz'], 2)}, {fmt(r['cl_rate_cell5_hz'], 2)}", str(r["tips_10ms"]),
            str(r["rotors"]), fmt(r["tip_speed_cm_s"], 1), f"{fmt(r['drift_x_mm'], 2)}, {fmt(r['drift_y_mm'], 2)}",
            fmt(r["meander_area_mm2"], 1),
            f"{fmt(r['strain_min'], 4)} .. {fmt(r['strain_max'], 4)}" if r["strain_min"] is not None else "—",
            f"{fmt(r['shortening_pct'], 2)} ± {fmt(r['shortening_spread_pct'], 2)}" if r["shortening_pct"] else "—",
            fmt(r["wall_h"], 2), f"{r['cell_steps_per_s']:.3g}" if r["cell_steps_per_s"] else "",
            fmt(r["max_rss_gb"], 2)]) + " |")
    lines += ["", "CV: the S1 plane wave's time from the top to the bottom of the tissue (along) and the same across "
              "the fibres in its own run. DF: the peak of the PSD of V at the probe over the window, the study's "
              f"{SIZES[a.size]['window_ms'][0]:g}-{SIZES[a.size]['window_ms'][1]:g} ms, which ends at the "
              "tissue's last activation where the re-entry ended earlier (a spectrum of the silence after it "
              "would put the peak at the lowest frequency); 1/CL, the mean cycle length's inverse over the same "
              "window, cross-checks it. Tips: method A (the study's classes) from S2 to the end, tracks over "
              "10 ms; rotors: method B (phase singularities) joined across tip jumps, over 10 ms; drift and "
              "meander of the longest track."]
    walls = [r["wall_h"] for r in rows if r["wall_h"]]
    if walls:
        per_case = SIZES[a.size]["duration_ms"] / 1000
        lines += ["", f"Wall time of the runs ({per_case:g} s of tissue per case, {a.threads} threads): "
                  + ", ".join(f"{r['case']} {fmt(r['wall_h'], 2)} h" for r in rows if r["wall_h"])
                  + f"; {sum(walls):.1f} h for the {len(walls)} case{'s' if len(walls) > 1 else ''}, against the study's 336 h (two weeks) on "
                  f"8 threads for 4 s of one case. Searches, convergence and sensitivity runs are not in these "
                  f"numbers (their walls are in the records under `{fc.rel(a.dir)}/`)."]
    lines += findings_lines(rows, conv)
    if conv:
        lines += convergence_lines(a, conv)
    figs = [p for res in results for p in res.get("figures", [])]
    if results and results[0].get("probes_figure"):
        figs.append(results[0]["probes_figure"])
    if results:
        figs += results[0].get("extra_figures", [])
    if figs:
        base = os.path.dirname(os.path.abspath(path))
        lines += [""] + [f"![{os.path.basename(p)}]({os.path.relpath(os.path.abspath(p), base)})" for p in figs]
    lines += ["", END]
    write_block(path, BEGIN, END, lines)


def write_block(path, begin, end, lines):
    """lines (from begin to end) in place of the block between those markers of path; a new file, or a
    file without the block, gets it appended."""
    block = "\n".join(lines).rstrip("\n")
    doc = open(path).read() if os.path.exists(path) else "# The study at full size\n"
    if begin in doc and end in doc:
        i, j = doc.index(begin), doc.index(end) + len(end)
        doc = doc[:i] + block + doc[j:]
    else:
        doc = doc.rstrip("\n") + "\n\n" + block + "\n"
    with open(path + ".tmp", "w") as fh:
        fh.write(doc)
    os.replace(path + ".tmp", path)


SENS_BEGIN, SENS_END = "<!-- study-sensitivity:begin -->", "<!-- study-sensitivity:end -->"


def report_sensitivity(a, argv, sens):
    """study_sensitivity.csv and the sensitivity block of the report (its own markers)."""
    write_csv(a.csv.replace(".csv", "_sensitivity.csv"),
              [{k: r.get(k) for k in ("name", "case", "outcome", "cv_along_cm_s", "df_cell1_hz", "df_cell5_hz",
                                      "cl_rate_cell1_hz", "cl_rate_cell5_hz", "tips_10ms", "tip_speed_cm_s",
                                      "strain_min", "strain_max", "wall_s")} for r in sens])
    lines = [SENS_BEGIN, "", f"Generated by `studies/study.py {shlex.join(argv)}` at git revision {own_revision()} "
             f"(do not edit between the markers); runs in `{fc.rel(os.path.join(a.dir, 'sensitivity'))}/`."] + sensitivity_lines(sens) + ["", SENS_END]
    write_block(a.out, SENS_BEGIN, SENS_END, lines)
    log(f"wrote the sensitivity table to {a.out} and {a.csv.replace('.csv', '_sensitivity.csv')}")


def cell3_figure(a, results):
    """V at cell 3 (the tissue's centre, probe 3) over the run for every case, and SL there for M, MR."""
    from cardem.plot import plt
    em = [r for r in results if r["case"] in fc.EM]
    fig, axes = plt.subplots(len(results) + len(em), 1, figsize=(9.0, 1.5 * (len(results) + len(em)) + 0.6),
                             squeeze=False, sharex=True, layout="constrained")
    axes = axes[:, 0]
    k = 0
    for r in results:
        with open_h5(r["file"]) as f:
            t = f["probes/3/time_ms"][:]
            step = max(1, int(round(0.5 / (t[1] - t[0])))) if t.size > 1 else 1
            traces = [("Vm", "V (mV)", "tab:blue")] + ([("SL", "SL (um)", "tab:green")] if r["case"] in fc.EM else [])
            for name, ylab, colour in traces:
                ax = axes[k]
                ax.plot(t[::step], f[f"probes/3/{name}"][::step], lw=0.6, color=colour)
                ax.axvline(r["t_s2_ms"], color="0.5", lw=0.6, ls="--")
                ax.set_ylabel(ylab)
                ax.set_title(f"{r['case']} ({fc.WHAT[r['case']]}): {name} at cell 3, S2 {r['t_s2_ms']:g} ms (dashed)",
                             fontsize=8, loc="left")
                k += 1
    axes[-1].set_xlabel("t (ms)")
    return save_fig(a, fig, "cell3")


def tip_bars_figure(a, rows):
    """The tip statistics of every case as bar charts."""
    from cardem.plot import plt
    measures = [("tips_10ms", "tips lasting > 10 ms"), ("rotors", "rotors (method B, > 10 ms)"),
                ("tip_speed_cm_s", "mean tip speed (cm/s)"), ("meander_area_mm2", "meander area of the longest (mm²)")]
    fig, axes = plt.subplots(1, len(measures), figsize=(11.0, 2.8), layout="constrained")
    names = [r["case"] for r in rows]
    for ax, (key, title) in zip(axes, measures):
        vals = [r[key] if r[key] is not None else 0.0 for r in rows]
        ax.bar(names, vals, color=["tab:red" if n in fc.EM else "tab:blue" for n in names])
        ax.set_title(title, fontsize=8)
        ax.tick_params(axis="x", labelsize=7, rotation=30)
    return save_fig(a, fig, "tip_stats")


def deformed_figure(a, r):
    """V on the deformed tissue (the cells at their DEM centres, true scale) at four times of the spiral."""
    from cardem import png as tissue_png
    t_s2, dur = r["t_s2_ms"], r["duration_ms"]
    times = [round((t_s2 + k * (dur - t_s2) / 4.0) / SNAPSHOT_MS) * SNAPSHOT_MS for k in range(1, 5)]
    argv = ["vm", r["file"], "-o", "x.png", "--times", ",".join(f"{t:g}" for t in times), "--deformed",
            "--magnify", "1", "--title", f"case {r['case']}: V on the deformed tissue (true scale)"]
    out = None
    for fig, _ in tissue_png.figures(tissue_png.parse(argv)):
        out = save_fig(a, fig, f"{r['case']}_vm_deformed")
    return out


def save_fig(a, fig, name):
    from cardem.plot import save
    return save(fig, os.path.join(a.fig_dir, f"study_{a.size}_{name}.png"), a.dpi)


def report(a, argv, sens=()):
    results, rows = [], []
    for case in a.cases:
        r = read_rec(a, case, "analysis")
        if not r:
            return False
        results.append(r)
        rows.append(row_of(a, r, read_rec(a, case, "s2")))
    if a.figures:
        ns = analysis_ns(a)
        for r in results:   # the spectra for the probes' figure
            r["psd"], r["spectra"] = fc.psd(ns, r["file"], r["window_ms"])
        results[0]["probes_figure"] = fc.probes_figure(ns, results)
        extra = [cell3_figure(a, results), tip_bars_figure(a, rows)]
        extra += [deformed_figure(a, r) for r in results if r["case"] == "M"]
        results[0]["extra_figures"] = [p for p in extra if p]
    conv = [c for c in (read_rec(a, case, "convergence") for case in a.conv_cases) if c]
    write_csv(a.csv, rows)
    if conv:
        write_csv(a.csv.replace(".csv", "_convergence.csv"),
                  [{"case": c["case"], **r} for c in conv for r in c["rows"]])
    write_md(a, a.out, rows, results, argv, conv)
    if sens:
        report_sensitivity(a, argv, sens)
    log(f"wrote {a.out} and {a.csv}")
    return True


# ---- the command -----------------------------------------------------------------

def parse(argv):
    ap = Parser(description=__doc__.split("\n\n")[0], formatter_class=Parser.raw, epilog=__doc__)
    ap.add_argument("--dir", help="where the runs and their records live (default out/study/full; quick: out/quick/study)")
    ap.add_argument("--cases", default="E,ER,M,MR,ER_bosch",
                    help="comma-separated subset of " + ",".join(CASES) + ", run in this order (default "
                         "E,ER,M,MR,ER_bosch: each pair with and without MEF as early as it can be); the report "
                         "lists them in the study's order")
    ap.add_argument("--status", action="store_true", help="print what is done and left, with the predicted time")
    ap.add_argument("--quick", action="store_true", help="the quick size: 60 x 30 cells, 300 ms, in out/quick/study")
    ap.add_argument("--until", choices=("s2", "run", "all"), default="all",
                    help="stop after the S2 searches, or after the runs (default: analyse and report too)")
    ap.add_argument("--reanalyse", action="store_true",
                    help="analyse the finished runs again (new analysis code) and rewrite the report")
    ap.add_argument("--convergence", default="E,M",
                    help="cases run again at dt / 2 (and M, MR at half the mechanics step) for the numerical "
                         "uncertainty (default E,M: one without, one with MEF; '' for none)")
    ap.add_argument("--no-sensitivity", dest="sensitivity", action="store_false",
                    help="leave out the one-at-a-time sensitivity runs on the small tissue")
    ap.add_argument("--sensitivity-only", action="store_true",
                    help="only the sensitivity runs (resumable) and their table, then stop")
    ap.add_argument("--segment-ms", type=float, help="segment length (default 500 ms full, 120 quick)")
    ap.add_argument("--threads", type=int, default=2, help="threads of each run (default 2)")
    ap.add_argument("--jobs", type=int, default=2, help="S2 trials at once (default 2; threads split among them)")
    ap.add_argument("--out", help="Markdown report (default docs/results/study.md; quick: in --dir)")
    ap.add_argument("--csv", help="CSV table (default docs/results/study.csv; quick: in --dir)")
    ap.add_argument("--fig-dir", help="figures (default docs/results/study/; quick: in --dir)")
    ap.add_argument("--no-figures", dest="figures", action="store_false", help="no PNGs")
    ap.add_argument("--dpi", type=float, default=90.0, help="figure resolution (default 90)")
    ap.add_argument("--cardem", default=os.environ.get("CARDEM", os.path.join(ROOT, "build", "bin", "cardem")),
                    help="the cardem binary (default $CARDEM, else build/bin/cardem)")
    ap.add_argument("--psd", default=os.environ.get("CARDEM_PSD", os.path.join(ROOT, "build", "bin", "cardem-psd")),
                    help="the cardem-psd binary (default $CARDEM_PSD, else build/bin/cardem-psd)")
    a = ap.parse_args(argv)
    a.size = "quick" if a.quick else "full"
    a.cases = [c.strip() for c in a.cases.split(",") if c.strip()]
    bad = [c for c in a.cases if c not in CASES]
    if bad or not a.cases:
        raise UserError(f"--cases: {', '.join(bad) or 'none'} not among {', '.join(CASES)}")
    a.conv_cases = [c.strip() for c in a.convergence.split(",") if c.strip()]
    if [c for c in a.conv_cases if c not in a.cases]:
        raise UserError(f"--convergence: {a.convergence} must be among --cases {','.join(a.cases)}")
    a.run_order = list(dict.fromkeys(a.cases))   # the runs in the order given; the report in the study's
    a.cases = [c for c in CASES if c in a.cases]
    if a.threads < 1 or a.jobs < 1 or (a.segment_ms is not None and a.segment_ms <= 0):
        raise UserError("--threads and --jobs must be >= 1, --segment-ms > 0")
    a.dir = os.path.abspath(a.dir or os.path.join(ROOT, "out", "quick", "study") if a.quick else
                            a.dir or os.path.join(ROOT, "out", "study", "full"))
    res = os.path.join(ROOT, "docs", "results")
    a.out = a.out or (os.path.join(a.dir, "study.md") if a.quick else os.path.join(res, "study.md"))
    a.csv = a.csv or (os.path.join(a.dir, "study.csv") if a.quick else os.path.join(res, "study.csv"))
    a.fig_dir = a.fig_dir or (os.path.join(a.dir, "figures") if a.quick else os.path.join(res, "study"))
    for exe in (a.cardem, a.psd):
        if not os.access(exe, os.X_OK):
            raise UserError(f"{exe}: not found; build it (bash scripts/build.sh) or give --cardem/--psd")
    return a


def main(argv):
    a = parse(argv)
    os.makedirs(a.dir, exist_ok=True)
    if a.status:
        status(a)
        return 0
    if a.sensitivity_only:
        report_sensitivity(a, argv, step_sensitivity(a))
        return 0
    status(a)
    if a.until == "s2":
        for case in a.run_order:
            step_s2(a, case)
        return 0
    for case in a.run_order:      # case by case: a stop leaves whole cases behind it
        s2 = step_s2(a, case)
        step_run(a, case, s2)
        step_across(a, case, s2)
    for case in a.conv_cases:     # then the convergence runs (dt / 2; M, MR: half the mechanics step)
        step_convergence(a, case, read_rec(a, case, "s2"))
    sens = step_sensitivity(a) if a.sensitivity else []
    if a.until == "run":
        return 0
    if a.figures:
        os.makedirs(a.fig_dir, exist_ok=True)
    for case in a.cases:
        joined(a, case)
        if a.reanalyse or not read_rec(a, case, "analysis"):
            log(f"{case}: analysis")
            step_analyse(a, case)
    for case in a.conv_cases:
        if a.reanalyse or not read_rec(a, case, "convergence"):
            log(f"{case}: convergence")
            analyse_convergence(a, case)
    report(a, argv, sens)
    status(a)
    return 0


if __name__ == "__main__":
    cli(main, "study.py")
