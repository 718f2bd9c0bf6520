#!/usr/bin/python3
"""cv_study.py — conduction velocity of the electrical-only cases, along and
across the fibres, and its convergence in dt.

    studies/cv_study.py [--cases E,ER,ER_bosch] [--dts 0.005,0.01,0.02,0.025,0.04]
                        [--threads N] [--out docs/results/tissue_cv.md] [--keep DIR]

Each case runs its small pipeline (pipelines/tissue/<case>_small.yaml: the
study's fibre layout, D = 600 nS, paced initial states) twice per dt:
  along:  60 fibres x 100 cells, S1 to the top 8 rows, 40 ms;
  across: 300 fibres x 20 cells, S1 to the left 8 fibres, 100 ms;
and measures CV with python3 -m cardem.cv (least-squares fit over the interior, and
the paper's two-line timing). dt above the coupling bound C_m/(D k_max) =
0.0278 ms runs with `stability: warn` (the bound is sufficient, not
necessary). Errors are relative to the finest dt. Writes a Markdown table.
Full (the defaults): 30 runs, about 15 min on 2 cores. --quick: case E at
dt 0.01 and 0.02 ms on a strip a third the size, into --out (default
out/quick/cv_study/tissue_cv.md), ~10 s.
"""
import argparse
import os
import shutil
import subprocess
import sys
import tempfile
import time

from cardem import UserError
from cardem import cv as cardem_cv
from cardem.cli import json_clean

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
CARDEM = os.path.join(ROOT, "build", "bin", "cardem")

def geometry(along, along_ms, across, across_ms):
    """The --set lists of the two runs: along (cells_x, cells_y), S1 to the
    top 8 rows; across (cells_x, cells_y), S1 to the left 8 fibres."""
    return {"along": ["--set", f"tissue.cells_x={along[0]}", "--set", f"tissue.cells_y={along[1]}",
                      "--set", f"stimuli.0.region.y_cells=[{along[1] - 8},{along[1]}]",
                      "--set", f"time.duration_ms={along_ms:g}"],
            "across": ["--set", f"tissue.cells_x={across[0]}", "--set", f"tissue.cells_y={across[1]}",
                       "--set", "stimuli.0.region=~", "--set", "stimuli.0.region.x_cells=[0,8]",
                       "--set", f"time.duration_ms={across_ms:g}"]}


GEOMETRY = geometry((60, 100), 40, (300, 20), 100)
QUICK_GEOMETRY = geometry((20, 40), 20, (100, 12), 40)   # --quick: a strip a third the size, E only, two dt


def run_case(case, direction, dt, threads, work, sets=(), geometry=GEOMETRY):
    pipe = os.path.join(ROOT, "pipelines", "tissue", f"{case}_small.yaml")
    out = os.path.join(work, f"{case}_{direction}_{dt}.h5")
    cmd = [CARDEM, "run", pipe, "--quiet", "--output", out, "--threads", str(threads),
           "--set", f"time.dt_ms={dt}", "--set", "output.snapshot_fields=~", "--set", "output.snapshot_every_ms=~",
           *geometry[direction]]
    uses_dem = "module: dem" in open(pipe).read()
    for kv in sets:
        if kv.startswith("stages.mechanics.") and not uses_dem:
            continue  # DEM settings are for the electro-mechanical cases; static_grid has none
        cmd += ["--set", kv]
    if dt > 0.1 / 3.6:
        cmd += ["--set", "stages.coupling.stability=warn"]
    t0 = time.time()
    r = subprocess.run(cmd, capture_output=True, text=True, cwd=ROOT)
    wall = time.time() - t0
    if r.returncode == 1:  # the run failed (a NaN, a blow-up): a result of the study, not an error
        return {"failed": r.stderr.strip().splitlines()[-1]}, wall
    if r.returncode:
        sys.exit(f"cv_study: {case} {direction} dt {dt}: cardem failed: {r.stderr.strip()}")
    try:
        return json_clean(cardem_cv.measure(out, direction)), wall
    except UserError as e:
        sys.exit(f"cv_study: {case} {direction} dt {dt}: cardem.cv failed: {e}")


def speed(res, key):
    """CV in m/s from cardem.cv's JSON. fit: the front's speed along the
    run's axis, 1 / |dt/dy| (along) or 1 / |dt/dx| (across), um/ms = mm/s.
    In an anisotropic tissue a slightly tilted front has a normal speed
    1/|grad t| well below the fibre CV (a 0.6 ms spread over 1 mm across the
    fibres turns it by 20 degrees), and the fibre CV is what the paper
    times, so the axis slowness is used. paper: cardem.cv's two-line timing."""
    if key == "paper":
        return res["paper"]["cv_m_s"]
    slowness = res["fit"]["b_ms_per_um"] if res["direction"] == "along" else res["fit"]["a_ms_per_um"]
    return 1.0 / abs(slowness) / 1000.0


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--cases", default="E,ER,ER_bosch")
    ap.add_argument("--dts", default="0.005,0.01,0.02,0.025,0.04")
    ap.add_argument("--threads", type=int, default=2)
    ap.add_argument("--out", default=None, help="write the Markdown here too")
    ap.add_argument("--keep", default=None, help="keep the runs in this directory")
    ap.add_argument("--set", action="append", default=[], metavar="PATH=VALUE",
                    help="pass to every run (stages.mechanics.* only to the dem cases M, MR)")
    ap.add_argument("--quick", action="store_true", help="E, two dt, a small strip (~10 s)")
    a = ap.parse_args()
    geometry = GEOMETRY
    if a.quick:
        a.cases, a.dts, a.threads, geometry = "E", "0.01,0.02", 1, QUICK_GEOMETRY
        a.out = a.out or os.path.join(ROOT, "out", "quick", "cv_study", "tissue_cv.md")
        os.makedirs(os.path.dirname(os.path.abspath(a.out)), exist_ok=True)
    cases = a.cases.split(",")
    dts = sorted(float(x) for x in a.dts.split(","))
    work = a.keep or tempfile.mkdtemp(prefix="cv_study_")
    os.makedirs(work, exist_ok=True)
    rows = {}
    for case in cases:
        for dt in dts:
            for d in ("along", "across"):
                res, wall = run_case(case, d, dt, a.threads, work, a.set, geometry)
                rows[(case, dt, d)] = (res, wall)
                if "failed" in res:
                    print(f"{case:9s} dt {dt:<6g} {d:6s}: {res['failed']}", file=sys.stderr)
                    continue
                print(f"{case:9s} dt {dt:<6g} {d:6s}: fit {speed(res, 'fit'):.4f} m/s, "
                      f"paper {speed(res, 'paper'):.4f} m/s ({wall:.1f} s)", file=sys.stderr)
    lines = ["| case | dt (ms) | CV along, fit (m/s) | error | CV along, paper (m/s) | CV across, fit (m/s) | error "
             "| anisotropy | fit RMS along/across (ms) | wall (s) |", "|---|---|---|---|---|---|---|---|---|---|"]
    for case in cases:
        ref_al = speed(rows[(case, dts[0], "along")][0], "fit")
        ref_ac = speed(rows[(case, dts[0], "across")][0], "fit")
        for dt in dts:
            al, w1 = rows[(case, dt, "along")]
            ac, w2 = rows[(case, dt, "across")]
            if "failed" in al or "failed" in ac:
                why = (al if "failed" in al else ac)["failed"].split(": ")[-2:]
                lines.append(f"| {case} | {dt:g} (warn) | run failed: {': '.join(why)} | | | | | | | {w1 + w2:.1f} |")
                continue
            va, vc = speed(al, "fit"), speed(ac, "fit")
            lines.append(f"| {case} | {dt:g}{' (warn)' if dt > 0.1 / 3.6 else ''} | {va:.4f} | "
                         f"{100 * (va / ref_al - 1):+.2f} % | {speed(al, 'paper'):.4f} | {vc:.4f} | "
                         f"{100 * (vc / ref_ac - 1):+.2f} % | {va / vc:.2f} | "
                         f"{al['fit']['rms_ms']:.3f} / {ac['fit']['rms_ms']:.3f} | {w1 + w2:.1f} |")
    text = "\n".join(lines) + "\n"
    print(text)
    if a.out:
        with open(a.out, "w") as f:
            f.write(f"<!-- made by studies/cv_study.py --cases {a.cases} --dts {a.dts}"
                    f"{' --quick' if a.quick else ''} -->\n" + text)
    if not a.keep:
        shutil.rmtree(work)


if __name__ == "__main__":
    main()
