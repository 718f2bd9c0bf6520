#!/usr/bin/python3
"""four_cases.py — the four tissue cases M, E, MR, ER with S1-S2, run (or read) and compared.

    studies/four_cases.py --size small [--jobs 2 --threads 1]          # run, analyse, write docs/results/tissue.md
    studies/four_cases.py --size small --read out/four/small           # analyse existing outputs only
    studies/four_cases.py --size full --dry-run                        # print the cardem commands of the study
    studies/four_cases.py --size full --jobs 1 --threads 2             # one go, no resume: use studies/study.py

Per case two runs, written to --dir (default out/four/SIZE): CASE.h5, the
S1-S2 run, and CASE_across.h5, a plane wave across the fibres on a strip of
the same tissue (half its fibres, 20 cells tall, S1 to the left 8 fibres;
M and MR at the coarse DEM, which leaves the electrics bit for bit
unchanged). --read DIR reads those files instead of running.

Sizes (docs/results/tissue.md says what each shows):
  small  pipelines/tissue/four/CASE_small_s2.yaml: 300 x 100 cells, D 55 nS (CV scaled
         with the tissue), S2 times found there with cardem.s2_search, probes 1-5, Vm every
         1 ms; M and MR at the coarse DEM (electrics exact, fibre strain not the tissue's).
  half   pipelines/tissue/CASE.yaml at 600 x 200 cells, D 150 nS (as ER_half.yaml), 2000 ms.
  full   pipelines/tissue/CASE.yaml as they are (1200 x 400, D 600 nS), 4000 ms; M and MR
         with the real-mass DEM (--coarse-dem: at E's cost, without strain).
  quick  (--quick) the small pipelines on 60 x 30 cells for 150 ms at the coarse DEM, runs
         and doc in out/quick/four_cases: the study's code path in about a minute, not
         its results.
  How long on 2 cores: small about 35 min (1965 s of runs, docs/results/tissue.md), full
  about 9 h (M and MR 2.7 h each with the implicit DEM; docs/performance.md) in runs that
  cannot be resumed: studies/study.py does the full size in checkpointed segments, with
  the S2 searched per case, and ER_bosch.
  half takes the S2 times of the small pipelines (the S1 wave reaches the S2 band at
  the same time: CV scales with the tissue), full the S2 (time and region) of
  pipelines/tissue/CASE.yaml, searched at full size for E and ER (E: 188 ms on fibres
  0-899, rows 200-299, the control tissue's re-entry needs the wider band; ER: 113 ms
  on fibres 0-599, rows 200-299; the higher band keeps both rotors off the bottom
  border for 4 s;
  docs/results/tissue_s2.md; M and MR not yet), both unless --s2 CASE=MS.

Measures per case (the study's section 3):
  S2 and outcome   the S2 time of the run's pipeline; cardem.s2_search's class of the run
                   (classify_file: /analysis/activation, counted from S2 on)
  CV along         cardem.cv's paper method on the S1 wave of the S1-S2 run
                   (/analysis/activation@all: a second activation instance from t = 0)
  CV across        cardem.cv's paper method on CASE_across.h5
  DF 1, DF 5       cardem-psd on probes 1 and 5 (Vm every step) over the window:
                   --window A,B, default the middle half of the run [d/4, 3d/4]
                   (1000-3000 ms of the study's 4000 ms), fmin max(0.5, 1/T); a re-entry
                   that ends earlier has the window end at the last activation (df_window)
  tips             cardem.tips from S2 to the end, isovalue -5 mV (M, E) or -30 mV (MR, ER):
                   method A (the paper's classes): tracks lasting over 10 ms, their
                   lifetime-weighted mean speed; drift and meander area of the longest
                   track; method B (phase singularities) as a cross-check
  strain           M, MR: fibre_strain min..max over all cells and snapshots; also the
                   cell strain `strain` (SL / 1.9 - 1, what the SAC reads)
Figures (--fig-dir, default beside --out, names PREFIX_SIZE_*, --fig-prefix, default tissue_four): V snapshots
and tip trajectories per case, strain maps for M and MR, V at probes 1 and 5
with their spectra. --no-figures skips them.

The generated part of --out lies between the markers <!-- four_cases:begin -->
and <!-- four_cases:end -->; text outside them is kept. Bad input (a missing
case file, a file of another case, a missing probe) is one line, exit 2.
"""
import concurrent.futures
import json
import math
import os
import subprocess
import sys
import time

import numpy as np

from cardem import cv, s2_search, tips
from cardem import strain as cardem_strain
from cardem import png as tissue_png
from cardem import psd as cardem_psd
from cardem.cli import Parser, UserError, cli, json_clean
from cardem.plot import save as save_figure
from cardem.io import open_h5, read_tissue
from cardem.pipeline import find_stimulus, load_pipeline, number, pipeline_of_output, stimulus_pulses

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))

CASES = ("M", "E", "MR", "ER")
WHAT = {"M": "electro-mechanical, control", "E": "electrical only, control",
        "MR": "electro-mechanical, AF3", "ER": "electrical only, AF3",
        "ER_bosch": "electrical only, Bosch 1999 remodelling"}    # ER_bosch: studies/study.py
EM = ("M", "MR")
AFER = ("MR", "ER", "ER_bosch")
ISO = {"M": -5.0, "E": -5.0, "MR": -30.0, "ER": -30.0, "ER_bosch": -30.0}   # the paper's isovalues (mV)
DF_PROBES = ("1", "5")
PROBE_AT = {"1": (0.25, 0.75), "2": (0.75, 0.75), "3": (0.5, 0.5), "4": (0.25, 0.25), "5": (0.75, 0.25)}
COARSE_DEM = ["stages.mechanics.mass_scale=10000", "stages.mechanics.every_steps=50", "stages.mechanics.substeps=11"]
ACROSS = {"rows": 20, "s1_fibres": 8, "duration_ms": 130.0}
BEGIN, END = "<!-- four_cases:begin -->", "<!-- four_cases:end -->"

SIZES = {
    "small": {"pipeline": "pipelines/tissue/four/{case}_small_s2.yaml", "derived": False},
    "half": {"pipeline": "pipelines/tissue/{case}.yaml", "derived": True, "cells": (600, 200), "D_nS": 150.0,
             "s1_rows": 10, "duration_ms": 2000.0},
    "full": {"pipeline": "pipelines/tissue/{case}.yaml", "derived": True, "cells": (1200, 400), "D_nS": 600.0,
             "s1_rows": 15, "duration_ms": 4000.0},
    # --quick: the small pipelines on 60 x 30 cells for 150 ms, S2 at 80 ms (the code path, not the study)
    "quick": {"pipeline": "pipelines/tissue/four/{case}_small_s2.yaml", "derived": True, "cells": (60, 30),
              "D_nS": 55.0, "s1_rows": 4, "duration_ms": 150.0, "s2_ms": 80.0},
}


def probe_cells(nx, ny):
    """Probe label -> cell index (row x cells_x + fibre) at the fractions of PROBE_AT."""
    return {lab: int(round(fy * ny)) * nx + int(round(fx * nx)) for lab, (fx, fy) in PROBE_AT.items()}


def flow(v):
    """A YAML flow value for --set."""
    if isinstance(v, dict):
        return "{" + ", ".join(f"{k}: {flow(x)}" for k, x in v.items()) + "}"
    if isinstance(v, (list, tuple)):
        return "[" + ", ".join(flow(x) for x in v) + "]"
    if isinstance(v, str):
        return v if v.isidentifier() else f"'{v}'"      # probe labels '1'..'5' stay strings
    return f"{v:g}" if isinstance(v, float) else str(v)


def s2_time(tree, path):
    """The first S2 pulse time (ms) of a loaded pipeline."""
    return min(stimulus_pulses(find_stimulus(tree, "s2", path)[1]))


def small_s2(case):
    """The S2 time stored in the small pipeline of a case."""
    path = os.path.join(ROOT, SIZES["small"]["pipeline"].format(case=case))
    return s2_time(load_pipeline(path), path)


# ---- the runs ------------------------------------------------------------------

def plan(a, case):
    """(pipeline, main --set list, across --set list) of one case."""
    cfg = SIZES[a.size]
    pipe = cfg["pipeline"].format(case=case)
    main, tree = [], load_pipeline(os.path.join(ROOT, pipe))
    em = case in EM
    if cfg["derived"]:
        nx, ny = cfg["cells"]
        own = a.size == "full"        # the full pipelines hold their own (searched) S2
        t_s2 = a.s2[case] if case in a.s2 else cfg.get("s2_ms") or (s2_time(tree, pipe) if own else small_s2(case))
        dur = a.duration or cfg["duration_ms"]
        fields = ["Vm", "SL"] if em else ["Vm"]
        probes = [{"label": lab, "cell": c, "fields": fields} for lab, c in probe_cells(nx, ny).items()]
        main += [f"tissue.cells_x={nx}", f"tissue.cells_y={ny}", f"stages.coupling.D_nS={cfg['D_nS']:g}",
                 f"stimuli.0.region={flow({'y_cells': [ny - cfg['s1_rows'], ny]})}",
                 *([] if own else [f"stimuli.1.region={flow({'x_cells': [0, nx // 2], 'y_cells': [ny // 4, ny // 2]})}"]),
                 f"stimuli.1.t_ms={t_s2:g}", f"time.duration_ms={dur:g}",
                 "populations={all: {all: true}}",
                 f"stages.analysis=[{{module: activation, t_start_ms: {t_s2:g}}}, {{module: activation, population: all}}]",
                 f"probes={flow(probes)}",
                 "output.snapshot_every_ms=1",
                 f"output.snapshot_fields={flow(['Vm', 'x', 'y', 'strain', 'fibre_strain'] if em else ['Vm'])}"]
        if em and a.coarse_dem:
            main += COARSE_DEM
    else:
        nx, ny = tree["tissue"]["cells_x"], tree["tissue"]["cells_y"]
        if a.s2 or a.duration:
            raise UserError("--s2 and --duration apply to half and full; the small pipelines hold their own")
    dem = ((tree.get("stages") or {}).get("mechanics") or {}).get("module") == "dem"
    across = ([s for s in main if s.startswith(("tissue.", "stages.coupling.")) or s in COARSE_DEM]
              + [f"tissue.cells_x={nx // 2}", f"tissue.cells_y={ACROSS['rows']}",
                 f"stimuli.0.region={flow({'x_cells': [0, ACROSS['s1_fibres']]})}", "stimuli.1=~",
                 "stages.analysis={module: activation}", "probes=~", f"time.duration_ms={ACROSS['duration_ms']:g}",
                 "output.snapshot_every_ms=0", "output.snapshot_fields=~"])
    if dem and not any(s in main for s in COARSE_DEM) and cfg["derived"]:
        across += COARSE_DEM
    return pipe, main, across


def command(a, pipe, out, sets):
    cmd = [a.cardem, "run", pipe, "--output", out, "--quiet"]
    if a.threads:
        cmd += ["--threads", str(a.threads)]
    for s in sets:
        cmd += ["--set", s]
    return cmd


def shell(cmd):
    return " ".join(c if c and all(ch.isalnum() or ch in "/._-=:," for ch in c) else "'" + c.replace("'", "'\\''") + "'"
                    for c in cmd)


def run_all(a):
    """Run the 2 x cases runs, --jobs at a time; returns {file name: wall s}."""
    os.makedirs(a.dir, exist_ok=True)
    jobs = []
    for case in a.cases:
        pipe, main, across = plan(a, case)
        jobs.append((f"{case}.h5", command(a, pipe, os.path.join(a.dir, f"{case}.h5"), main)))
        jobs.append((f"{case}_across.h5", command(a, pipe, os.path.join(a.dir, f"{case}_across.h5"), across)))
    jobs.sort(key=lambda j: j[0].endswith("_across.h5"))      # the long S1-S2 runs first
    if a.dry_run:
        for _, cmd in jobs:
            print(shell(cmd))
        return None
    env = dict(os.environ)
    env.setdefault("OMP_WAIT_POLICY", "passive")

    def one(job):
        name, cmd = job
        w0 = time.monotonic()
        try:
            p = subprocess.run(cmd, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True, cwd=ROOT, env=env)
        except OSError as e:
            raise UserError(f"{cmd[0]}: cannot run ({e.strerror}); build it or give --cardem")
        if p.returncode:
            lines = [ln for ln in p.stderr.splitlines() if "error" in ln] or p.stderr.splitlines() or ["?"]
            raise UserError(f"cardem run for {name} failed (exit {p.returncode}): {lines[-1]}")
        wall = time.monotonic() - w0
        print(f"ran {name} in {wall:.0f} s", flush=True)
        return name, wall

    with concurrent.futures.ThreadPoolExecutor(max_workers=a.jobs) as ex:
        walls = dict(ex.map(one, jobs))
    path = os.path.join(a.dir, "runs.json")
    old = json.load(open(path)) if os.path.exists(path) else {}
    old.update(walls)
    with open(path, "w") as fh:
        json.dump(old, fh, indent=1)
    return walls


# ---- reading one case ----------------------------------------------------------

def case_of(tree):
    """Which case a pipeline is: mechanics (sac stage) x AF remodelling (ER_bosch: the Bosch set, electrical)."""
    st = tree.get("stages") or {}
    params = (st.get("ionic") or {}).get("params") or []
    params = [params] if isinstance(params, str) else params
    base = [os.path.basename(str(p)).lower() for p in params]
    af = any(b.startswith(("af", "bosch")) for b in base)
    em = "sac" in st
    if not em and any(b.startswith("bosch") for b in base):
        return "ER_bosch"
    return ("MR" if af else "M") if em else ("ER" if af else "E")


def dem_setting(tree):
    m = (tree.get("stages") or {}).get("mechanics") or {}
    if m.get("module") != "dem":
        return None
    ms = number(m.get("mass_scale", 1), "mass_scale")
    return {"mass_scale": ms, "every_steps": int(m.get("every_steps", 1)), "substeps": int(m.get("substeps", 1)),
            "real_mass": ms == 1.0}


def need(path, case, what):
    if not os.path.exists(path):
        raise UserError(f"{path}: no such file ({what} of case {case}); run without --read, or --cases to leave it out")
    return path


def cv_along(path):
    """cardem.cv's measures of the S1 wave from /analysis/activation@all (recorded from t = 0)."""
    with open_h5(path) as f:
        if "analysis/activation@all/t_first_ms" not in f:
            raise UserError(f"{path}: no /analysis/activation@all (an activation instance on population all "
                            f"from t = 0) for the S1 wave's CV")
    return cv_measures(path, "along", "activation@all")


def cv_measures(path, direction, group="activation"):
    """cardem.cv.measure's paper and fit CV (m/s) of a plane wave."""
    r = cv.measure(path, direction, group=group)
    p, q = r["paper"], r["fit"]
    return {"paper_m_s": p["cv_m_s"], "fit_axis_m_s": q["axis_cv_m_s"], "fit_rms_ms": q["rms_ms"],
            "angle_deg": q["angle_deg"]}


def psd(a, path, window):
    """cardem-psd on the DF probes: ({label: series}, {label: spectrum (n, 2)})."""
    t0, t1 = window
    fmin = max(0.5, math.ceil(1e6 / (t1 - t0)) / 1000.0)
    r = cardem_psd.spectra(path, probes=DF_PROBES, from_ms=t0, to_ms=t1, fmin_hz=fmin, exe=a.psd,
                               option="--psd")
    out = {}
    for s in r["doc"]["series"]:
        lab = s["name"].split()[1].split("/")[0]     # "probe 1/Vm"
        out[lab] = {k: s.get(k) for k in ("DF_Hz", "peak", "peak_share", "CL_Hz", "cycles", "mean_CL_ms", "rms",
                                          "resolution_Hz")}
    out["fmin_Hz"] = fmin
    spec = {k.split()[1].split("/")[0]: np.column_stack(v) for k, v in r["spectra"].items()}
    return out, spec


MIN_DF_WINDOW_MS = 400.0   # at least ~2 cycles of a 5 Hz re-entry; the DF's resolution is 1 / window


def df_window(window, cls, facts, t_s2_ms):
    """The DF window (t0, t1) of a run of class cls (cardem.s2_search.classify_file: cls, facts) whose
    re-entry ended (transient_reentry): the study's window clipped at the tissue's last activation (a spectrum of the silence after it would put the DF at the window's lowest
    frequency); when that leaves less than MIN_DF_WINDOW_MS, the window starts earlier, up to
    MIN_DF_WINDOW_MS before the end but never before S2 + 100 ms. A re-entry over before the window
    (or within 50 ms of its start) keeps the study's window: there is no rate in it, and the DF says so."""
    t0, t1 = window
    last_activation_ms = facts["last_activation_ms"]
    if cls != "transient_reentry" or not math.isfinite(last_activation_ms) or last_activation_ms >= t1 or last_activation_ms < t0 + 50.0:
        return (t0, t1)
    t1 = math.ceil(last_activation_ms)
    if t1 - t0 < MIN_DF_WINDOW_MS:
        t0 = min(t0, max(t1 - MIN_DF_WINDOW_MS, math.floor(t_s2_ms + 100.0)))
    return (float(t0), float(t1))


def tip_measures(path, case, t0, png=None):
    args = [path, "--iso", f"{ISO[case]:g}", "--t0", f"{t0:g}"]
    res, T = tips.analyse(args)
    if png:
        tips.write_png(res, T, png, zoom=False)
    out = {"iso_mV": res["iso_mV"], "snapshot_step_ms": res["snapshot_step_ms"], "t0_ms": t0}
    for m, r in res["methods"].items():
        s = r["summary"]
        lg = s.get("longest") or {}
        out[m] = {"tracks": s["tracks"], "tracks_long": s["tracks_long"], "mean_speed_m_s": s["mean_speed_m_s"],
                  "longest": lg, "snapshots": s["snapshots"], "t_last_ms": s["t_last_ms"],
                  "rotors": s["rotors"], "rotors_long": s["rotors_long"],
                  # the tracks lasting over 10 ms, each (n, 3): t (ms), x, y (um), for extracts and figures
                  "long_tracks": [t["points_t_x_y"] for t in r["tracks"] if t["long"]]}
    out["agreement"] = res.get("agreement")
    return out


def analyse_case(a, case, window_arg):
    path = need(os.path.join(a.dir, f"{case}.h5"), case, "the S1-S2 run")
    across = need(os.path.join(a.dir, f"{case}_across.h5"), case, "the plane wave across the fibres")
    w0 = time.monotonic()
    with open_h5(path) as f:
        tree, _ = pipeline_of_output(f)
        if tree is None:
            raise UserError(f"{path}: no /meta/pipeline_text: cannot tell the case, the S2 time or the stages")
        got = case_of(tree)
        if got != case:
            raise UserError(f"{path}: its pipeline is case {got} ({WHAT[got]}), not {case}")
        T = read_tissue(f, path)
        dur = float(f["meta"].attrs["duration_ms"])
        dt = float(f["meta"].attrs.get("dt_ms", number(tree["time"]["dt_ms"])))
        D = number(((tree.get("stages") or {}).get("coupling") or {}).get("D_nS", float("nan")))
        fields = sorted(k for k in f["fields"] if k != "time_ms") if "fields" in f else []
        strain = {}
        if case in EM:
            for name in ("fibre_strain", "strain"):
                if name in fields:
                    r = cardem_strain.field_range(path, name)[2]
                    strain[name] = {k: r[k] for k in ("min", "max", "t_min_ms", "t_max_ms")}
    t_s2 = s2_time(tree, path)
    cls, facts = s2_search.classify_file(path)
    window = df_window(window_arg or (dur / 4.0, 3.0 * dur / 4.0), cls, facts, t_s2)
    res = {"case": case, "file": path, "cells_x": T["nx"], "cells_y": T["ny"], "D_nS": D, "dt_ms": dt,
           "duration_ms": dur, "t_s2_ms": t_s2, "class": cls,
           "classify": {k: facts[k] for k in ("s2_activated_fraction", "escaped_cells", "reactivated_cells",
                                              "last_activation_ms", "max_count")},
           "dem": dem_setting(tree), "window_ms": list(window)}
    res["cv_along"] = cv_along(path)
    res["cv_across"] = cv_measures(across, "across")
    res["psd"], res["spectra"] = psd(a, path, window)
    png = fig_path(a, f"{case}_tips") if a.figures else None
    res["tips"] = tip_measures(path, case, t_s2, png)
    res["strain"] = strain
    if a.figures:
        res["figures"] = case_figures(a, case, path, res, fields)
        if png:
            res["figures"].insert(1, png)
    res["analysis_s"] = time.monotonic() - w0
    return res


# ---- figures -------------------------------------------------------------------

def fig_path(a, name):
    return os.path.join(a.fig_dir, f"{a.fig_prefix}_{a.size}_{name}.png")


def snapshot_times(res):
    """Six panel times: the S1 wave, just after S2, then evenly to the end (whole ms)."""
    t_s2, dur = res["t_s2_ms"], res["duration_ms"]
    late = [t_s2 + 10 + k * (dur - t_s2 - 10) / 4.0 for k in range(1, 5)]
    return [round(min(30.0, t_s2 / 2))] + [round(t_s2 + 10)] + [round(t) for t in late]


def case_figures(a, case, path, res, fields):
    out = []
    times = ",".join(f"{t:g}" for t in snapshot_times(res))
    label = f"case {case} ({WHAT[case]}), S2 at {res['t_s2_ms']:g} ms: {res['class'].replace('_', ' ')}"
    for fig, _ in tissue_png.figures(tissue_png.parse(["vm", path, "-o", "x.png", "--times", times, "--title", label])):
        out.append(save_figure(fig, fig_path(a, f"{case}_vm"), a.dpi))
    if case in EM:
        real = res["dem"] and res["dem"]["real_mass"]
        name = "fibre_strain" if real and "fibre_strain" in fields else "strain" if "strain" in fields else None
        if name:
            why = "" if name == "fibre_strain" else " (cell strain SL/1.9 - 1; coarse DEM: fibre strain not shown)"
            scale = []
            rng = res["strain"].get(name)
            if name == "strain" and rng and rng["max"] > rng["min"]:
                # The cell strain sits near SL_ref / 1.9 - 1 (0.16 at 2.2 um) and moves by about 1e-3
                # in a beat: a range symmetric about 0 would paint it one colour; use its own range.
                scale = ["--vmin", f"{rng['min']:.6g}", "--vmax", f"{rng['max']:.6g}", "--cmap", "viridis"]
            for fig, _ in tissue_png.figures(tissue_png.parse(["field", path, "--field", name, "-o", "x.png",
                                                               "--times", times, "--title", label + why, *scale])):
                out.append(save_figure(fig, fig_path(a, f"{case}_{name}"), a.dpi))
    return out


def probes_figure(a, results):
    """V at probes 1 and 5 over the run, and their spectra over the window with the DF marked."""
    from cardem.plot import plt  # matplotlib without a display
    n = len(results)
    fig, axes = plt.subplots(n, 2, figsize=(9.0, 1.9 * n + 0.6), squeeze=False, layout="constrained",
                             gridspec_kw={"width_ratios": [2.2, 1]})
    colours = {"1": "tab:blue", "5": "tab:red"}
    dfs = [r["psd"][lab]["DF_Hz"] for r in results for lab in DF_PROBES
           if r["psd"][lab].get("peak") and r["psd"][lab].get("cycles")]
    fmax = min(100.0, max([10.0] + [2.0 * f for f in dfs]))      # the fundamental and its first harmonic
    for row, r in zip(axes, results):
        with open_h5(r["file"]) as f:
            for lab in DF_PROBES:
                t = f[f"probes/{lab}/time_ms"][:]
                v = f[f"probes/{lab}/Vm"][:]
                k = max(1, int(round(0.5 / (t[1] - t[0])))) if t.size > 1 else 1   # 0.5 ms is plenty to draw
                row[0].plot(t[::k], v[::k], lw=0.7, color=colours[lab], label=f"cell {lab}")
        row[0].axvspan(*r["window_ms"], color="0.92", zorder=0)
        row[0].axvline(r["t_s2_ms"], color="0.5", lw=0.6, ls="--")
        row[0].set_ylabel("V (mV)")
        row[0].set_title(f"{r['case']}: {WHAT[r['case']]}; S2 {r['t_s2_ms']:g} ms (dashed), window shaded",
                         fontsize=8, loc="left")
        row[0].legend(fontsize=7, loc="upper right")
        for lab in DF_PROBES:
            sp = r["spectra"].get(lab)
            if sp is None or not len(sp):
                continue
            keep = sp[:, 0] <= fmax
            row[1].plot(sp[keep, 0], sp[keep, 1], lw=0.8, color=colours[lab])
            df = r["psd"][lab]
            if df.get("peak") and df.get("cycles"):
                row[1].axvline(df["DF_Hz"], color=colours[lab], lw=0.6, ls=":")
                row[1].annotate(f"{df['DF_Hz']:.2f} Hz", (df["DF_Hz"], sp[keep, 1].max()), fontsize=7,
                                color=colours[lab], xytext=(3, -10 if lab == "5" else -2),
                                textcoords="offset points")
        row[1].set_xlim(0, fmax)
        row[1].set_ylabel("PSD (mV²/Hz)")
        row[1].set_title(f"spectra {r['window_ms'][0]:g}-{r['window_ms'][1]:g} ms", fontsize=8, loc="left")
    axes[-1][0].set_xlabel("t (ms)")
    axes[-1][1].set_xlabel("frequency (Hz)")
    return save_figure(fig, fig_path(a, "probes_psd"), a.dpi)


# ---- the table -----------------------------------------------------------------

def f3(v, nd=3, unit=""):
    if v is None or (isinstance(v, float) and not math.isfinite(v)):
        return "—"
    return f"{v:.{nd}f}{unit}"


def df_cell(p):
    if not p.get("peak") or not p.get("cycles"):
        return "— (no beat in window)"
    return f"{p['DF_Hz']:.2f}"


def strain_cell(r, name="fibre_strain"):
    s = r["strain"].get(name)
    if r["case"] not in EM:
        return "— (no mechanics)"
    if not s:
        return f"— ({name} not recorded)"
    txt = f"{s['min']:.2e} .. {s['max']:.2e}"
    if name == "fibre_strain" and r["dem"] and not r["dem"]["real_mass"]:
        txt += " (coarse DEM²)"
    return txt


def outcome(r):
    c = r["classify"]
    name = r["class"].replace("_", " ")
    if r["class"] == "block":
        return (f"{name} ({100 * c['s2_activated_fraction']:.0f} % of the S2 cells activated, "
                f"{c['escaped_cells']} outside)")
    return (f"{name} ({c['reactivated_cells']} cells re-activated, last activation "
            f"{c['last_activation_ms']:.0f} of {r['duration_ms']:.0f} ms)")


def rel(path):
    """path relative to the repository when inside it."""
    p = os.path.relpath(os.path.abspath(path), ROOT)
    return path if p.startswith("..") else p


def tips_cells(r):
    A = r["tips"]["A"]
    lg = A["longest"]
    if not A["tracks_long"]:
        return ["0", "—", "—", "—"]
    return [str(A["tracks_long"]), f3(A["mean_speed_m_s"]),
            f"{lg['drift_x_um'] / 1000:+.2f}, {lg['drift_y_um'] / 1000:+.2f}", f3(lg["meander_area_mm2"], 2)]


def table(a, results, walls, argv):
    r0 = results[0]
    w = r0["window_ms"]
    lines = [BEGIN, "",
             f"Generated by `studies/four_cases.py {' '.join(argv)}` (do not edit between the markers). "
             f"Tissue {r0['cells_x']} x {r0['cells_y']} cells, D = {r0['D_nS']:g} nS, dt {r0['dt_ms']:g} ms, "
             f"{r0['duration_ms']:g} ms per case; outputs in `{rel(a.dir)}/`.", "",
             "| case | S2 (ms) | outcome (cardem.s2_search) | CV along (m/s) | CV across (m/s) | "
             "DF cell 1 (Hz) | DF cell 5 (Hz) | tips > 10 ms | mean tip speed (m/s) | drift x, y (mm) | "
             "meander area (mm²) | fibre strain range |",
             "|---|---:|---|---:|---:|---:|---:|---:|---:|---|---:|---|"]
    for r in results:
        lines.append("| " + " | ".join([f"**{r['case']}**", f"{r['t_s2_ms']:g}", outcome(r),
                                        f3(r["cv_along"]["paper_m_s"], 4), f3(r["cv_across"]["paper_m_s"], 4),
                                        df_cell(r["psd"]["1"]), df_cell(r["psd"]["5"]), *tips_cells(r),
                                        strain_cell(r)]) + " |")
    fmin = r0["psd"]["fmin_Hz"]
    lines += ["",
              f"- CV: `cardem.cv`'s paper method (two rows, or columns, at 25 % and 75 % of the interior): along on the "
              f"S1 wave of the S1-S2 run itself (`/analysis/activation@all`), across on `CASE_across.h5`, a plane "
              f"wave from the left {ACROSS['s1_fibres']} fibres of a strip of half the fibres, {ACROSS['rows']} "
              f"cells tall.",
              f"- DF: `cardem-psd` on probes 1 and 5 (V every step), window {w[0]:g}-{w[1]:g} ms (the middle half "
              f"of the run, as 1000-3000 ms of the study's 4000), peak searched above {fmin:g} Hz (1 / window).",
              "- Tips: `cardem.tips` method A (the paper's classes, r = 100 um, isovalue -5 mV for M and E, -30 mV "
              "for MR and ER) on the 1 ms V snapshots from S2 to the end; tracks lasting over 10 ms; mean speed "
              "lifetime-weighted over them; drift (last - first point) and meander area (convex hull, smoothed "
              "over 5 ms) of the longest.",
              "- Fibre strain: `/fields/fibre_strain` min .. max over all cells and snapshots (M, MR)."]
    if any(r["dem"] and not r["dem"]["real_mass"] for r in results):
        d = next(r["dem"] for r in results if r["dem"] and not r["dem"]["real_mass"])
        lines.append(f"- ² The DEM ran at the coarse setting (mass x {d['mass_scale']:g}, every {d['every_steps']} "
                     f"steps, {d['substeps']} substeps): the electrics are those of the real-mass DEM bit for bit "
                     f"(strain_source cell, ctest dem_electrics), but positions and fibre strain lag the real "
                     f"tissue's (docs/performance.md, \"DEM shortcuts\": x 100 already errs by 236 %); the cell "
                     f"strain below is exact.")
    lines += ["", "Cross-checks:", "",
              "| case | CV along, fit (m/s) | CV across, fit (m/s) | 1/CL cell 1, 5 (Hz) | method B: tips > 10 ms, "
              "longest (ms), its speed (m/s) | method A: longest (ms), period (ms), rotation | A vs B median "
              "distance (um) | cell strain range | wall: run, across, analysis (s) |",
              "|---|---:|---:|---|---|---|---:|---|---|"]
    for r in results:
        A, B = r["tips"]["A"], r["tips"]["B"]
        cl = ", ".join(f3(r["psd"][lab]["CL_Hz"], 2) for lab in DF_PROBES)
        lb, la = B["longest"], A["longest"]
        bcell = (f"{B['tracks_long']}, {lb['lifetime_ms']:.0f}, {f3(lb['mean_speed_m_s'])}" if lb else "0")
        acell = (f"{la['lifetime_ms']:.0f}, {f3(la.get('period_ms'), 0)}, {la.get('rotation') or '—'}" if la else "—")
        ag = r["tips"].get("agreement") or {}
        wall = ", ".join(f"{walls[k]:.0f}" if k in walls else "—" for k in (f"{r['case']}.h5", f"{r['case']}_across.h5"))
        lines.append("| " + " | ".join([r["case"], f3(r["cv_along"]["fit_axis_m_s"], 4),
                                        f3(r["cv_across"]["fit_axis_m_s"], 4), cl, bcell, acell,
                                        f3(ag.get("median_distance_um"), 0), strain_cell(r, "strain"),
                                        f"{wall}, {r['analysis_s']:.0f}"]) + " |")
    if walls:
        lines += ["", f"Runs: {sum(walls.values()):.0f} s of wall in all ({len(walls)} runs, "
                  f"{a.jobs} at a time, {a.threads or 'all'} thread(s) each)."]
    figs = [p for r in results for p in r.get("figures", [])] + ([results[0]["probes_figure"]]
                                                                 if results[0].get("probes_figure") else [])
    if figs:
        base = os.path.dirname(os.path.abspath(a.out))
        lines += [""] + [f"![{os.path.basename(p)}]({os.path.relpath(os.path.abspath(p), base)})" for p in figs]
    lines += ["", END]
    return "\n".join(lines) + "\n"


def write_doc(path, block, size):
    if os.path.exists(path):
        doc = open(path).read()
        if BEGIN in doc and END in doc:
            i, j = doc.index(BEGIN), doc.index(END) + len(END)
            doc = doc[:i] + block.rstrip("\n") + doc[j:]
            open(path, "w").write(doc)
            return
    with open(path, "w") as fh:
        fh.write(f"# Tissue: the four cases M, E, MR, ER ({size} size)\n\n" + block)


def parse(argv):
    ap = Parser(description=__doc__.split("\n\n")[0], formatter_class=Parser.raw, epilog=__doc__)
    ap.add_argument("--size", choices=list(SIZES), default="small", help="small (default), half, full or quick")
    ap.add_argument("--quick", action="store_true",
                    help="--size quick --coarse-dem, runs and doc in out/quick/four_cases (about 1 min)")
    ap.add_argument("--read", metavar="DIR", help="read DIR/CASE.h5 and DIR/CASE_across.h5 instead of running")
    ap.add_argument("--dir", help="where the runs write (default out/four/SIZE)")
    ap.add_argument("--out", default=os.path.join(ROOT, "docs", "results", "tissue.md"),
                    help="Markdown file for the table (default docs/results/tissue.md)")
    ap.add_argument("--json", metavar="FILE", help="also write every measure as JSON")
    ap.add_argument("--fig-dir", help="figures' directory (default: that of --out)")
    ap.add_argument("--fig-prefix", default="tissue_four",
                    help="figure names PREFIX_SIZE_* (default tissue_four), e.g. to keep another model's beside")
    ap.add_argument("--no-figures", dest="figures", action="store_false", help="no PNGs")
    ap.add_argument("--dpi", type=float, default=100.0, help="figure resolution (default 100)")
    ap.add_argument("--cases", default=",".join(CASES), help="comma-separated subset of M,E,MR,ER")
    ap.add_argument("--window", help="DF window A,B in ms (default: the middle half of each run)")
    ap.add_argument("--s2", action="append", default=[], metavar="CASE=MS", help="half/full: S2 time of a case")
    ap.add_argument("--duration", type=float, help="half/full: ms per S1-S2 run (default 2000 / 4000)")
    ap.add_argument("--coarse-dem", action="store_true",
                    help="half/full: M and MR at the coarse DEM (E's cost; electrics exact, strain not)")
    ap.add_argument("--jobs", type=int, default=2, help="runs at once (default 2)")
    ap.add_argument("--threads", type=int, default=1, help="--threads of each cardem run (default 1; 0: all)")
    ap.add_argument("--dry-run", action="store_true", help="print the cardem commands and stop")
    ap.add_argument("--cardem", default=os.environ.get("CARDEM", os.path.join(ROOT, "build", "bin", "cardem")))
    ap.add_argument("--psd", default=os.environ.get("CARDEM_PSD", os.path.join(ROOT, "build", "bin", "cardem-psd")))
    a = ap.parse_args(argv)
    if a.quick:
        q = os.path.join(ROOT, "out", "quick", "four_cases")
        a.size, a.coarse_dem = "quick", True
        a.dir = a.dir or os.path.join(q, "runs")
        if a.out == ap.get_default("out"):
            a.out = os.path.join(q, "tissue.md")
        os.makedirs(os.path.dirname(os.path.abspath(a.out)), exist_ok=True)
    a.cases = [c.strip() for c in a.cases.split(",") if c.strip()]
    bad = [c for c in a.cases if c not in CASES]
    if bad or not a.cases:
        raise UserError(f"--cases: {', '.join(bad) or 'none'} not among {', '.join(CASES)}")
    a.cases = [c for c in CASES if c in a.cases]     # the study's order
    s2 = {}
    for item in a.s2:
        case, _, v = item.partition("=")
        if case not in CASES:
            raise UserError(f"--s2 '{item}': give CASE=MS with CASE one of {', '.join(CASES)}")
        s2[case] = number(v, f"--s2 {case}")
    a.s2 = s2
    if a.window:
        try:
            w = tuple(float(x) for x in a.window.split(","))
        except ValueError:
            w = ()
        if len(w) != 2 or not 0 <= w[0] < w[1]:
            raise UserError(f"--window '{a.window}': give A,B in ms with 0 <= A < B")
        a.window = w
    if a.jobs < 1 or a.threads < 0 or a.dpi <= 0:
        raise UserError("--jobs must be >= 1, --threads >= 0, --dpi > 0")
    a.threads = a.threads or None
    a.dir = a.read or a.dir or os.path.join(ROOT, "out", "four", a.size)
    a.fig_dir = a.fig_dir or os.path.dirname(os.path.abspath(a.out))
    return a


def main(argv):
    a = parse(argv)
    walls = {}
    if not a.read:
        walls = run_all(a)
        if walls is None:      # --dry-run
            return 0
    elif os.path.exists(os.path.join(a.dir, "runs.json")):
        walls = json.load(open(os.path.join(a.dir, "runs.json")))
    for case in a.cases:       # every file present before the (slow) analysis starts
        need(os.path.join(a.dir, f"{case}.h5"), case, "the S1-S2 run")
        need(os.path.join(a.dir, f"{case}_across.h5"), case, "the plane wave across the fibres")
    if a.figures:
        os.makedirs(a.fig_dir, exist_ok=True)
    results = []
    for case in a.cases:
        results.append(analyse_case(a, case, a.window))
        r = results[-1]
        print(f"{case}: {r['class']}, CV {r['cv_along']['paper_m_s']:.4f} / {r['cv_across']['paper_m_s']:.4f} m/s, "
              f"DF {df_cell(r['psd']['1'])} / {df_cell(r['psd']['5'])} Hz, {r['tips']['A']['tracks_long']} tips "
              f"> 10 ms ({r['analysis_s']:.1f} s)", flush=True)
    if len({tuple(r["window_ms"]) for r in results}) > 1:
        print("note: the runs differ in length, so their DF windows differ", file=sys.stderr)
    if a.figures:
        results[0]["probes_figure"] = probes_figure(a, results)
    write_doc(a.out, table(a, results, walls, argv), a.size)
    print(a.out)
    if a.json:
        for r in results:
            r.pop("spectra", None)
        with open(a.json, "w") as fh:
            json.dump(json_clean({"size": a.size, "dir": a.dir, "walls_s": walls, "cases": results}), fh, indent=1)
    return 0


if __name__ == "__main__":
    cli(main, "four_cases.py")
