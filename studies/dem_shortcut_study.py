#!/usr/bin/python3
"""dem_shortcut_study.py — work against error of the mechanics: the explicit
DEM's shortcuts, multi-rate (`every_steps` k: the mechanics every k
electrical steps) and mass scaling (`mass_scale` s: the critical step grows
as sqrt(s)), and the implicit scheme at mechanics steps of k dt, against
the real-mass explicit run at every electrical step.

    studies/dem_shortcut_study.py [--pipeline pipelines/tissue/M_strip.yaml]
        [--settings S:K,...,iK,iK:RHO,iK:RHO/KEY=VALUE/...,...] [--duration-ms T]
        [--threads N] [--jobs J] [--cardem BIN] [--module-path DIR] [--keep DIR]
        [--reuse] [--reference REF.h5...] [--set PATH=VALUE]... [--compare-every-ms C] [--out FILE.md]
        [--figure FILE.png]

Each explicit setting S:K runs the pipeline with mass_scale S, every_steps K
and the fewest substeps whose DEM step (dt K / substeps) stays below 0.97 of
the damped critical step (the module's own estimate for this tissue, read
from `cardem check --verbose`, times sqrt(s); the module refuses a step above
it, so a too-small count fails loudly rather than silently). 1:1 is the
reference, with the pipeline's own substeps. An implicit setting iK (or
iK:RHO) runs `scheme: implicit` with every_steps K (mechanics step K dt),
substeps 1 and rho_inf RHO (default 0.5); its Newton corrections per step
come from the run's log. /KEY=VALUE after a setting sets another mechanics
parameter for that run (e.g. i50:0.5/refactor_every=20/newton_tol_um=1e-4).
--reference takes the reference from a run made before (e.g. the joined
segments of bench/pipelines/dem_300x100.yaml) instead of running 1:1; its
cost columns are then blank.

Errors are taken at the snapshots that fall on the end of a mechanics step
of every setting (a multiple of --compare-every-ms, default the longest
mechanics step; between its steps a setting's fields hold their last
values, which would count the hold, not the scheme).

Errors against the reference, over all cells and 1 ms snapshots (those of
the fields the pipeline snapshots; the others are left blank):
  SL        max |SL - SL_ref| over the reference's shortening range
            (SL changes only through the electrics: the SAC feedback);
  x, y      max |x - x_ref| (|y - y_ref|) over the reference's largest
            displacement in y;
  fibre     max |e_f - e_f,ref| over max |e_f,ref|  (the paper's fibre strain);
  range     max over snapshots of the error of the strain map's range
            (min and max of e_f over the tissue), over max |e_f,ref|;
  I_sac     max |I - I_ref| over the reference's range of I_sac;
  t_act     max |t_act - t_act,ref| (ms) of the first activation.
Speed: the DEM module's step time (from --verbose) and the whole run's wall
time, as a ratio to the reference's (both only comparable when the runs had
a core each: --jobs at most the number of idle cores). Writes a Markdown
table. --cardem and --module-path run a copy of the build, so rebuilding
during a long study cannot change the binaries under it.

How long it runs (measured 2026-12-23, one thread per run): on M_strip
(300 ms) the explicit reference 221 s and each implicit setting 10-20 s;
on bench/pipelines/dem_300x100.yaml (500 ms) each implicit setting 2-7 min,
its explicit reference about 35 min on 2 threads (make it apart with
scripts/run_segments.sh and pass it with --reference). --quick: M_strip
for 20 ms with the reference and the settings 10:1 and i10, the runs and
the table in out/quick/dem_shortcut_study (--keep), about 30 s.
"""
import argparse
import concurrent.futures
import math
import os
import re
import subprocess
import sys
import time

import h5py
import numpy as np

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
CARDEM = os.path.join(ROOT, "build", "bin", "cardem")
DT_MS = 0.02


def lib_env(cardem):
    env = dict(os.environ, OMP_WAIT_POLICY="passive")
    lib = os.path.join(os.path.dirname(os.path.abspath(cardem)), "lib")
    if os.path.isdir(lib):  # a copied build: its libcardem beside it
        env["LD_LIBRARY_PATH"] = lib + ":/usr/lib/x86_64-linux-gnu/hdf5/serial"
    return env


def critical_step_ms(cardem, modpath, pipe):
    """The dem module's damped critical step at mass_scale 1 for this tissue."""
    cmd = [cardem, "check", pipe, "--verbose", "--set", "stages.mechanics.mass_scale=1",
           "--set", "stages.mechanics.stability=warn"] + (["--module-path", modpath] if modpath else [])
    r = subprocess.run(cmd, capture_output=True, text=True, cwd=ROOT, env=lib_env(cardem))
    m = re.search(r"critical step ([0-9.eE+-]+) ms", r.stderr)
    if r.returncode or not m:
        sys.exit(f"dem_shortcut_study: cannot read the critical step from cardem check: {r.stderr.strip()}")
    return float(m.group(1))


def substeps_for(scale, every, ref_substeps, crit_ms):
    if scale == 1 and every == 1:
        return ref_substeps
    return max(1, math.ceil(DT_MS * every / (0.97 * crit_ms * math.sqrt(scale))))


def run(cardem, modpath, pipe, setting, sub, duration, threads, out, reuse, sets=()):
    scheme, scale, every, rho, extra = setting
    log = out[:-3] + ".log"
    if reuse and os.path.exists(out) and os.path.exists(log + ".wall"):
        return open(log).read(), float(open(log + ".wall").read())
    cmd = [cardem, "run", pipe, "--quiet", "--verbose", "--output", out, "--threads", str(threads),
           "--set", f"time.duration_ms={duration}",
           "--set", f"stages.mechanics.mass_scale={scale:g}", "--set", f"stages.mechanics.every_steps={every}",
           "--set", f"stages.mechanics.substeps={sub}"]
    if scheme == "implicit":
        cmd += ["--set", "stages.mechanics.scheme=implicit", "--set", f"stages.mechanics.rho_inf={rho:g}"]
    for kv in extra:
        cmd += ["--set", f"stages.mechanics.{kv}"]
    for kv in sets:
        cmd += ["--set", kv]
    if modpath:
        cmd += ["--module-path", modpath]
    env = lib_env(cardem)
    t0 = time.time()
    r = subprocess.run(cmd, capture_output=True, text=True, cwd=ROOT,
                       env=env)
    wall = time.time() - t0
    if r.returncode:
        sys.exit(f"dem_shortcut_study: {label(setting)}: cardem failed: {r.stderr.strip().splitlines()[-1]}")
    open(log, "w").write(r.stderr)
    open(log + ".wall", "w").write(f"{wall}\n")
    return r.stderr, wall


def label(setting):
    scheme, scale, every, rho, extra = setting
    base = f"implicit k {every} rho {rho:g}" if scheme == "implicit" else f"s {scale:g} k {every}"
    return " ".join([base] + list(extra))


def out_name(setting):
    scheme, scale, every, rho, extra = setting
    base = f"i{every}_r{rho:g}" if scheme == "implicit" else f"s{scale:g}_k{every}"
    return "_".join([base] + [re.sub(r"[^A-Za-z0-9.+-]", "", kv.replace("=", "")) for kv in extra]) + ".h5"


def dem_seconds(log):
    m = re.search(r"mechanics:dem: ([0-9.eE+-]+) s in step", log)
    return float(m.group(1)) if m else float("nan")


def newton_per_step(log):
    m = re.search(r"implicit: \d+ steps, \d+ Newton corrections \(([0-9.]+) per step", log)
    return float(m.group(1)) if m else float("nan")


def load(path, every_ms):
    """Fields at the snapshots on multiples of every_ms."""
    with h5py.File(path, "r") as h:
        f = h["fields"]
        t = f["time_ms"][:]
        keep = np.abs(t / every_ms - np.round(t / every_ms)) < 1e-6
        return {k: f[k][:][keep] for k in ("SL", "x", "y", "fibre_strain", "I_sac") if k in f} | {
            "t_ms": t[keep], "t_act": h["analysis/activation/t_first_ms"][:]}


def load_segments(paths, every_ms):
    """load() of each segment, joined in time (the first activation times
    from the last segment, which carries those of the ones before)."""
    parts = [load(p, every_ms) for p in paths]
    for prev, d in zip(parts, parts[1:]):  # a segment restored at t starts with the snapshot its parent ended on
        if len(d["t_ms"]) and len(prev["t_ms"]) and abs(d["t_ms"][0] - prev["t_ms"][-1]) < 1e-6:
            for k in d:
                if k != "t_act":
                    d[k] = d[k][1:]
    t = np.concatenate([d["t_ms"] for d in parts])
    if np.any(np.diff(t) <= 0):
        sys.exit("dem_shortcut_study: --reference: segments overlap or are out of order")
    out = {k: np.concatenate([d[k] for d in parts]) for k in parts[0] if k != "t_act"}
    out["t_act"] = parts[-1]["t_act"]
    return out


def errors(a, ref):
    """Errors of run a against ref at the snapshot times both have."""
    common, ia, ir = np.intersect1d(np.round(a["t_ms"], 6), np.round(ref["t_ms"], 6), return_indices=True)
    if len(common) < 2:
        sys.exit("dem_shortcut_study: the run and the reference share fewer than 2 snapshot times")
    A = {k: v[ia] for k, v in a.items() if k not in ("t_ms", "t_act")}
    R = {k: v[ir] for k, v in ref.items() if k not in ("t_ms", "t_act")}
    nan = float("nan")
    disp = np.max(np.abs(R["y"] - R["y"][0]))
    fs = np.max(np.abs(R["fibre_strain"]))
    err = lambda k, scale: np.max(np.abs(A[k] - R[k])) / scale if k in A and k in R else nan
    rng = lambda e: np.stack([e.min(axis=1), e.max(axis=1)], axis=1)
    return {
        "SL": err("SL", np.max(np.abs(R["SL"] - R["SL"][0])) if "SL" in R else 1.0),
        "x": err("x", disp),
        "y": err("y", disp),
        "fibre": err("fibre_strain", fs),
        "range": np.max(np.abs(rng(A["fibre_strain"]) - rng(R["fibre_strain"]))) / fs,
        "I_sac": err("I_sac", np.ptp(R["I_sac"]) if "I_sac" in R else 1.0),
        "t_act": np.max(np.abs(a["t_act"] - ref["t_act"])),
    }


def pct(v):
    return "—" if v != v else f"{v:.2%}"


def figure(path, runs, ny, nx):
    """Displacement of the top row and of the middle row against time, per
    setting, with the quasi-static estimate (the summed cell shortening)."""
    from cardem.plot import plt, save  # matplotlib without a display (Agg)
    fig, ax = plt.subplots(1, 2, figsize=(11, 4))
    rows = [("top row", ny - 1), (f"row {ny // 2}", ny // 2)]
    for label, out in runs:
        with h5py.File(out, "r") as h:
            t = h["fields/time_ms"][:]
            y = h["fields/y"][:]
            sl = h["fields/SL"][:]
        for a, (_, r) in zip(ax, rows):
            a.plot(t, (y[:, r * nx:(r + 1) * nx] - y[0, r * nx:(r + 1) * nx]).mean(axis=1), label=label)
        if label.startswith("mass_scale 1,"):
            L0 = sl[0]
            dl = np.cumsum((sl / L0 - 1.0).reshape(len(t), ny, nx), axis=1)  # sum of relative changes
            with h5py.File(out, "r") as h:
                length = float(h["/tissue"].attrs.get("cell_length_um", 100.0))
            for a, (_, r) in zip(ax, rows):
                a.plot(t, length * dl[:, r].mean(axis=1), "k--", lw=1, label="summed cell shortening")
    for a, (name, _) in zip(ax, rows):
        a.set_title(f"{name}: mean displacement along the fibres")
        a.set_xlabel("t (ms)")
        a.set_ylabel("y - y(0) (um)")
        a.legend(fontsize=8)
    fig.tight_layout()
    save(fig, path, dpi=90)


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--pipeline", default=os.path.join(ROOT, "pipelines", "tissue", "M_strip.yaml"))
    ap.add_argument("--settings", default="1:1,1:5,1:25,4:1,10:1,10:5,100:1,100:25")
    ap.add_argument("--duration-ms", type=float, default=300)
    ap.add_argument("--threads", type=int, default=1, help="threads per run")
    ap.add_argument("--jobs", type=int, default=1, help="runs at once")
    ap.add_argument("--cardem", default=CARDEM)
    ap.add_argument("--module-path", default="")
    ap.add_argument("--ref-substeps", type=int, default=24)
    ap.add_argument("--keep", default=os.path.join(ROOT, "out", "dem_study"))
    ap.add_argument("--reuse", action="store_true", help="reuse runs already in --keep")
    ap.add_argument("--set", action="append", default=[], metavar="PATH=VALUE",
                    help="passed to every run, the reference's included (e.g. stages.mechanics.strain_source=cell)")
    ap.add_argument("--reference", nargs="+", help="the reference run's output (explicit, real mass, every step), "
                    "made before: one file, or its segments in time order (a segment lost leaves a gap; errors are "
                    "taken at the times both have); default: run 1:1 here")
    ap.add_argument("--out", help="write the Markdown table here (default: stdout)")
    ap.add_argument("--figure", help="PNG of the displacements of the top and middle rows against time")
    ap.add_argument("--figure-settings", default="1:1,4:1,10:1,100:1",
                    help="which settings the figure shows (default: the real mass and three mass scalings)")
    ap.add_argument("--compare-every-ms", type=float, default=0.0,
                    help="compare at snapshots on multiples of this (default: the longest mechanics step)")
    ap.add_argument("--quick", action="store_true", help="20 ms, settings 10:1 and i10, in --keep (~30 s)")
    a = ap.parse_args()
    if a.quick:
        if a.keep == ap.get_default("keep"):
            a.keep = os.path.join(ROOT, "out", "quick", "dem_shortcut_study")
        a.duration_ms, a.settings = 20.0, "1:1,10:1,i10"
        a.out = a.out or os.path.join(a.keep, "dem_shortcut.md")
    settings = []  # (scheme, mass_scale, every_steps, rho_inf, (KEY=VALUE, ...))
    for item in a.settings.split(","):
        head, *extra = item.split("/")
        try:
            if any(kv.count("=") != 1 or not kv.split("=")[0] for kv in extra):
                raise ValueError
            if head.startswith("i"):
                parts = head[1:].split(":")
                settings.append(("implicit", 1.0, int(parts[0]), float(parts[1]) if len(parts) > 1 else 0.5,
                                 tuple(extra)))
            else:
                s_, k_ = head.split(":")
                settings.append(("explicit", float(s_), int(k_), 1.0, tuple(extra)))
        except ValueError:
            sys.exit(f"dem_shortcut_study: --settings: '{item}' is neither SCALE:EVERY (e.g. 10:5) nor iEVERY[:RHO] "
                     "(e.g. i50:0.5), each optionally followed by /KEY=VALUE (e.g. /refactor_every=20)")
    REF = ("explicit", 1.0, 1, 1.0, ())
    if a.reference:
        for f in a.reference:
            if not os.path.exists(f):
                sys.exit(f"dem_shortcut_study: --reference {f}: no such file")
        settings = [st for st in settings if st != REF]
    elif REF not in settings:
        settings.insert(0, REF)
    os.makedirs(a.keep, exist_ok=True)
    settings = sorted(settings, key=lambda x: (x != REF, x))
    crit = critical_step_ms(a.cardem, a.module_path, a.pipeline)
    if DT_MS / a.ref_substeps > crit:
        sys.exit(f"dem_shortcut_study: --ref-substeps {a.ref_substeps} gives a step above the critical {crit} ms")
    every_ms = a.compare_every_ms or max([DT_MS * st[2] for st in settings] + [DT_MS])
    jobs = {}
    with concurrent.futures.ThreadPoolExecutor(max_workers=a.jobs) as pool:
        for st in settings:
            scheme, s_, k_, rho, _ = st
            sub = 1 if scheme == "implicit" else substeps_for(s_, k_, a.ref_substeps, crit)
            out = os.path.join(a.keep, out_name(st))
            jobs[st] = (sub, out, pool.submit(run, a.cardem, a.module_path, a.pipeline, st, sub,
                                              a.duration_ms, a.threads, out, a.reuse, a.set))
    rows, ref, ref_dem, ref_wall = [], None, float("nan"), float("nan")
    if a.reference:
        ref = load_segments(a.reference, every_ms)
    for st in settings:
        sub, out, fut = jobs[st]
        log, wall = fut.result()
        data = load(out, every_ms)
        if ref is None:
            ref, ref_dem, ref_wall = data, dem_seconds(log), wall
        rows.append((st, sub, DT_MS * st[2] / sub, errors(data, ref), newton_per_step(log),
                     dem_seconds(log), wall, ref_dem / dem_seconds(log), ref_wall / wall))
        print(f"{label(st)} substeps {sub}: {wall:.0f} s", file=sys.stderr)
    refdesc = (", ".join(f"`{os.path.relpath(f, ROOT)}`" for f in a.reference) if a.reference else
               f"explicit, mass_scale 1, every_steps 1, substeps {a.ref_substeps}")
    lines = [f"Pipeline `{os.path.relpath(a.pipeline, ROOT)}`{''.join(f' --set {kv}' for kv in a.set)}, "
             f"{a.duration_ms:g} ms, {a.threads} thread(s); "
             f"reference: {refdesc}. Errors are maxima over "
             f"cells and the snapshots on multiples of {every_ms:g} ms, relative to the reference's range "
             "(t_act: ms).", "",
             "| scheme | mass_scale | every_steps | substeps | mechanics step (ms) | rho_inf | other | SL | x | y "
             "| fibre strain | strain range | I_sac | t_act (ms) | Newton / step | DEM s | run s | DEM speed-up "
             "| run speed-up |",
             "|---|---|---|---|---|---|---|---|---|---|---|---|---|---|---|---|---|---|---|"]
    for (scheme, s_, k_, rho, extra), sub, h, e, nw, dem_s, wall, sd, sw in rows:
        imp = scheme == "implicit"
        ratio = lambda v: "—" if v != v else f"{v:.2f}"
        lines.append(f"| {scheme} | {s_:g} | {k_} | {sub} | {h:.3g} | {f'{rho:g}' if imp else '—'} | "
                     f"{', '.join(extra) or '—'} | {pct(e['SL'])} | {pct(e['x'])} | {pct(e['y'])} | "
                     f"{pct(e['fibre'])} | {pct(e['range'])} | {pct(e['I_sac'])} | {e['t_act']:.3g} | "
                     f"{f'{nw:.2f}' if imp else '—'} | {dem_s:.3g} | {wall:.0f} | {ratio(sd)} | {ratio(sw)} |")
    text = "\n".join(lines) + "\n"
    if a.figure:
        with h5py.File(a.reference[0] if a.reference else jobs[REF][1], "r") as h:
            nx = int(h["/tissue/fibre"][:].max()) + 1
            ny = int(h["/tissue/row"][:].max()) + 1
        show = [("explicit", float(x.split(":")[0]), int(x.split(":")[1]), 1.0, ())
                for x in a.figure_settings.split(",")]
        figure(a.figure, [(f"mass_scale {st[1]:g}, every_steps {st[2]}", jobs[st][1]) for st in show
                          if st in jobs], ny, nx)
    if a.out:
        open(a.out, "w").write(text)
    sys.stdout.write(text)


if __name__ == "__main__":
    main()
