#!/usr/bin/python3
"""Single-cell electro-mechanics of Brocklehurst et al. (section 2.1): the
four cases M, E, MR, ER and the force reduction of every AF set.

For each Na+ mode of colman2013 (clamp_Nai_Ki true, the module default, and
false) and each case, pace one cell with the case's pacing pipeline
(pipelines/pace/colman2013_<set>[_sac].yaml: for M/MR stretched from SL 1.9
to 2.2 um by a constant force for 2 s, then 100 beats at 1 Hz, 2 nA, 2 ms),
then run pipelines/single_cell/<case>.yaml (beat 101, every step recorded)
from that final state. The AF sweep does the same for control and AF1-AF4
with the SAC (G 0.0061) and without it (G = 0: same pipelines, the SAC
stage switched off, which tests/single_cell shows equals removing it).

Biomarkers of beat 101:
  V_rest      V at the stimulus onset, mV
  V_max       overshoot (peak V), mV
  dV/dt max   largest right-hand-side dV/dt of the beat (state "dVdt"), mV/ms
  APD90       from the time of dV/dt max to V_max - 90% (V_max - V_rest)
  Cai         peak (and diastolic minimum) free Ca2+, uM
  F peak      peak normalised active force F_active (Rice eq. 35)
  shortening  (L(0) - min L) / L(0) in %, L = cell_length_target (the cell
              length at the start of the beat is its stretched rest)

Writes docs/results/single_cell.md (between the marker comments) and
docs/results/single_cell.png. Usage, from the repository root after the
build (full: about 3 min on 2 cores; --reuse keeps the runs already in
out/single_cell and only remakes the tables and the figure; --quick: one
mode, 3 paced beats instead of 100, into --outdir (default
out/quick/single_cell_table), ~30 s):
    PYTHONPATH=build/python /usr/bin/python3 studies/single_cell_table.py [--reuse] [--quick] [--outdir DIR]
"""
import argparse
import os
import subprocess
import sys
from concurrent.futures import ThreadPoolExecutor

import numpy as np

from cardem.biomarkers import probe_beat as biomarkers
from cardem.docs import output_path, replace_between

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
CARDEM = os.path.join(ROOT, "build", "bin", "cardem")
OUT = os.path.join(ROOT, "out", "single_cell")
DOC = os.path.join(ROOT, "docs", "results", "single_cell.md")
PNG = os.path.join(ROOT, "docs", "results", "single_cell.png")
DT_MS = 0.02
# Variants: (label, ionic base parameter file, clamp_Nai_Ki). The base goes
# under the case's remodelling file: the calibrated control of
# docs/models/calibration.md, or the uncalibrated reconstruction.
MODES = [("calibrated, clamped", "calibrated", "true"), ("reconstruction, clamped", "reconstruction", "true"),
         ("calibrated, dynamic", "calibrated", "false"), ("reconstruction, dynamic", "reconstruction", "false")]
MODE_BASE = {m[0]: m[1] for m in MODES}
MODE_CLAMP = {m[0]: m[2] for m in MODES}


def slug(mode):
    return mode.replace(", ", "_")
CASES = [("M", "control", True), ("E", "control", False), ("MR", "af3", True), ("ER", "af3", False)]
AF_SETS = [("control", "control"), ("AF1", "af1"), ("AF2", "af2"), ("AF3", "af3"), ("AF4", "af4")]
PAPER_REDUCTION = {"af1": 94, "af2": 92, "af3": 83, "af4": 92}
EM_STAGES = ("ionic", "sac", "myofilament")
BEGIN, END = "<!-- single-cell:begin -->", "<!-- single-cell:end -->"
OPT = {"reuse": False, "quick_beats": None}  # set by main() from the command line


def run(args):
    r = subprocess.run([CARDEM, "run"] + args + ["--quiet", "--threads", "1"], cwd=ROOT,
                       capture_output=True, text=True)
    if r.returncode != 0:
        sys.exit("cardem failed: %s\n%s" % (" ".join(args), r.stderr))


def simulate(job):
    """Pace, then beat 101. job = (mode, case pipeline, set key, em, G or None)."""
    mode, case, key, em, G = job
    tag = "%s_%s_%s%s" % (mode, case, key, "" if G is None else "_G%g" % G)
    state = os.path.join(OUT, slug(mode), tag + "_state.h5")
    sets = ["--set", "stages.ionic.params=[ionic/colman2013/%s.yaml, ionic/colman2013/%s.yaml]" % (
                MODE_BASE[mode], key),
            "--set", "stages.ionic.clamp_Nai_Ki=%s" % MODE_CLAMP[mode]]
    if G is not None:
        sets += ["--set", "stages.sac.G=%g" % G]
    pace = "pipelines/pace/colman2013_%s%s.yaml" % ("control" if em else key, "_sac" if em else "")
    short = [] if OPT["quick_beats"] is None else [
        "--set", "time.duration_ms=%d" % ((2000 if em else 0) + 1000 * OPT["quick_beats"])]
    if not (OPT["reuse"] and os.path.exists(state)):
        run([pace, *sets, *short, "--set", "output.file=%s" % os.path.join(OUT, slug(mode), tag + "_pace.h5"),
             "--set", "output.final_state=%s" % state])
    for stage in (EM_STAGES if em else ("ionic",)):
        sets += ["--set", "stages.%s.initial_state=%s" % (stage, state)]
    beat = os.path.join(OUT, slug(mode), tag + "_beat.h5")
    if OPT["reuse"] and os.path.exists(beat):
        return job, beat
    run(["pipelines/single_cell/%s.yaml" % case, *sets, "--set", "output.file=%s" % beat])
    return job, beat


def fmt(b, k, f):
    return f % b[k] if k in b and np.isfinite(b[k]) else "—"


def case_table(res, mode):
    rows = ["| case | V_rest (mV) | overshoot (mV) | dV/dt max (mV/ms) | APD90 (ms) | Cai peak (uM) | "
            "Cai diastolic (uM) | F_active peak | SL rest (um) | SL min (um) | shortening (%) | "
            "I_sac at rest (pA) |",
            "|---|---|---|---|---|---|---|---|---|---|---|---|"]
    # M0 and MR0: the EM cell with the SAC off (G = 0), the study's Fig 1c "without I_SAC".
    rows_of = [(case, res[mode, case, key, None]) for case, key, em in CASES]
    rows_of[1:1] = [("M0 (G = 0)", res[mode, "M", "control", 0.0])]
    rows_of[4:4] = [("MR0 (G = 0)", res[mode, "M", "af3", 0.0])]
    for case, b in rows_of:
        rows.append("| %s | %s | %s | %s | %s | %s | %s | %s | %s | %s | %s | %s |" % (
            case, fmt(b, "V_rest", "%.2f"), fmt(b, "V_max", "%.2f"), fmt(b, "dVdt", "%.1f"),
            fmt(b, "APD90", "%.1f"), fmt(b, "Ca_peak", "%.3f"), fmt(b, "Ca_dia", "%.4f"),
            fmt(b, "F_peak", "%.4f"), fmt(b, "SL_rest", "%.4f"), fmt(b, "SL_min", "%.4f"),
            fmt(b, "short", "%.2f"), fmt(b, "I_sac_rest", "%.2f")))
    return "\n".join(rows)


def af_table(res, mode):
    rows = ["| set | with SAC: F_active peak | reduction vs control | shortening (%) | V_rest (mV) | "
            "G = 0: F_active peak | reduction vs control | shortening (%) | Cai peak (uM) | paper: reduction |",
            "|---|---|---|---|---|---|---|---|---|---|"]
    ref = {G: res[mode, "M", "control", G]["F_peak"] for G in (None, 0.0)}
    for name, key in AF_SETS:
        cells = []
        for G in (None, 0.0):
            b = res[mode, "M", key, G]
            F = b["F_peak"]
            cells += ["%.4f" % F, "—" if key == "control" else "%.0f %%" % (100 * (1 - F / ref[G])),
                      "%.2f" % b["short"], "%.2f" % b["V_rest"] if G is None else "%.3f" % b["Ca_peak"]]
        paper = "%d %%" % PAPER_REDUCTION[key] if key in PAPER_REDUCTION else "—"
        rows.append("| %s | %s | %s |" % (name, " | ".join(cells), paper))
    return "\n".join(rows)


def plot(res, mode, ax_row, title):
    styles = {"M": ("k", "-"), "E": ("0.55", "-"), "MR": ("tab:red", "-"), "ER": ("tab:orange", "--")}
    for case, key, em in CASES:
        b = res[mode, case, key, None]
        c, ls = styles[case]
        kw = dict(color=c, ls=ls, lw=1.2, label=case)
        ax_row[0].plot(b["time_ms"], b["Vm"], **kw)
        ax_row[1].plot(b["time_ms"], b["Cai"] * 1e3, **kw)
        if em:
            ax_row[2].plot(b["time_ms"], b["SL"], **kw)
            ax_row[3].plot(b["time_ms"], b["F_active"], **kw)
    for ax, yl in zip(ax_row, ("V (mV)", "Cai (uM)", "SL (um)", "F_active (normalised)")):
        ax.set(xlim=(0, 1000), xlabel="time (ms)", ylabel=yl)
    ax_row[0].set_title(title, fontsize=9, loc="left")
    ax_row[0].legend(fontsize=8)


def main():
    global OUT
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--reuse", action="store_true", help="keep the runs already made (tables and figure only)")
    ap.add_argument("--quick", action="store_true", help="one mode, 3 paced beats, into --outdir (~30 s)")
    ap.add_argument("--outdir", help="write the doc and figure here instead of docs/results (and the runs under it)")
    a = ap.parse_args()
    OPT["reuse"] = a.reuse
    modes = MODES
    if a.quick:
        a.outdir = a.outdir or os.path.join(ROOT, "out", "quick", "single_cell_table")
        OPT["quick_beats"], modes = 3, MODES[:1]
    if a.outdir:
        OUT = os.path.join(a.outdir, "runs")
    doc, png = output_path(DOC, a.outdir), output_path(PNG, a.outdir)
    os.makedirs(OUT, exist_ok=True)
    for mode, _, _ in modes:
        os.makedirs(os.path.join(OUT, slug(mode)), exist_ok=True)
    jobs = set()
    for mode, _, _ in modes:
        for case, key, em in CASES:
            jobs.add((mode, case, key, em, None))
        for _, key in AF_SETS:
            for G in (None, 0.0):
                jobs.add((mode, "M", key, True, G))
    with ThreadPoolExecutor(max_workers=os.cpu_count() or 2) as ex:
        done = list(ex.map(simulate, sorted(jobs, key=str)))
    res = {(j[0], j[1], j[2], j[4]): biomarkers(p) for j, p in done}
    # SOURCE_REV names the source when the tree is not a git checkout
    # (e.g. an export of a commit built elsewhere).
    rev = os.environ.get("SOURCE_REV") or subprocess.run(
        ["git", "-C", ROOT, "describe", "--always", "--dirty"], capture_output=True, text=True).stdout.strip()
    text = ["Generated by `studies/single_cell_table.py` (source %s); do not edit by hand. Beat 101 at "
            "1 Hz (2 nA, 2 ms), dt %g ms, RA cell; M/MR stretched to SL 2.2 um for 2 s before the 100 "
            "paced beats. — : the case has no myofilament (E, ER) or no SAC.\n" % (rev, DT_MS)]
    for mode, base, flag in modes:
        text.append("#### %s: `%s.yaml`, Nai and Ki %s (`clamp_Nai_Ki: %s`%s)\n\n%s\n\nActive force of every "
                    "AF set (case M with the set's parameter file), %s:\n\n%s\n" % (
                        mode.split(",")[0].capitalize(), base, "clamped" if flag == "true" else "dynamic", flag,
                        ", the committed colman2013 default" if flag == "true" else "",
                        case_table(res, mode), mode, af_table(res, mode)))
    text = "\n".join(text)
    replace_between(doc, BEGIN, END, text)

    from cardem.plot import plt, save  # matplotlib without a display (Agg)
    fig, axes = plt.subplots(len(modes), 4, figsize=(16, 3.8 * len(modes)), squeeze=False)
    for row, (mode, base, flag) in zip(axes, modes):
        plot(res, mode, row, "beat 101 at 1 Hz, %s (%s.yaml, clamp_Nai_Ki: %s)" % (mode, base, flag))
    fig.tight_layout()
    save(fig, png, dpi=100)
    print(text)
    print("wrote %s and %s" % (doc, png))


if __name__ == "__main__":
    main()
