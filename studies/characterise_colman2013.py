#!/usr/bin/python3
"""Single-cell characterisation of colman2013 for control, AF1-AF4, Bosch.

Both Na+ modes: Nai and Ki clamped at their initial values
(clamp_Nai_Ki = true) and dynamic (false, CRN's equations). For each mode
and remodelling set: pace one cell 100 beats at 1 Hz (2 nA, 2 ms) with
pipelines/pace/colman2013_control.yaml and the set's parameter file, then
run one more beat from that final state with every step recorded. The
biomarkers are those of that 101st beat:

  V_rest    V at the stimulus onset (end of the previous beat), mV
  V_max     peak V, mV
  dV/dt max largest dV/dt of the beat, mV/ms, from the right-hand side: the
            module publishes it per cell as the diagnostic state "dVdt"
            (value at the start of each step), recorded by the probe
  APDx      from the time of dV/dt max to the first downward crossing of
            V_max - x% (V_max - V_rest), linear interpolation
  Cai       peak and diastolic (minimum) myoplasmic free Ca2+, uM
  drift     change of APD90 and Nai from beat 100 to beat 101

Writes the Markdown tables (one per mode) between the marker comments in
docs/models/colman2013.md and docs/models/colman2013_af.png.
Usage (from the repository root, after the build; full: 12 cells of 101
beats, about 2 min on 2 cores; --quick: 3 paced beats, into --outdir
(default out/quick/characterise_colman2013), ~15 s):
    PYTHONPATH=build/python /usr/bin/python3 studies/characterise_colman2013.py [--beats N] [--quick] [--outdir DIR]
"""
import argparse
import os
import subprocess
import sys
from concurrent.futures import ThreadPoolExecutor

import h5py
import numpy as np

from cardem.biomarkers import beats, probe_beat
from cardem.docs import output_path, replace_between

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
CARDEM = os.path.join(ROOT, "build", "bin", "cardem")
PACE = os.path.join(ROOT, "pipelines", "pace", "colman2013_control.yaml")
OUT = os.path.join(ROOT, "out", "characterise")
DOC = os.path.join(ROOT, "docs", "models", "colman2013.md")
PNG = os.path.join(ROOT, "docs", "models", "colman2013_af.png")
MODES = [("clamped", "true"), ("dynamic", "false")]  # clamp_Nai_Ki
SETS = [("control", "control"), ("AF1", "af1"), ("AF2", "af2"), ("AF3", "af3"),
        ("AF4", "af4"), ("Bosch 1999", "bosch1999")]
DT_MS = 0.02
SCHEME = "rl2"  # the module's default (docs/performance.md)
BEGIN, END = "<!-- characterisation:begin -->", "<!-- characterisation:end -->"


def run(args):
    r = subprocess.run([CARDEM, "run"] + args + ["--quiet", "--threads", "1"], cwd=ROOT,
                       capture_output=True, text=True)
    if r.returncode != 0:
        sys.exit("cardem failed: %s\n%s" % (" ".join(args), r.stderr))


def simulate(mode, key, beats):
    params = ("--set", "stages.ionic.params=[ionic/colman2013/%s.yaml]" % key,
              "--set", "stages.ionic.clamp_Nai_Ki=%s" % dict(MODES)[mode],
              "--set", "stages.ionic.scheme=%s" % SCHEME)
    key = "%s_%s" % (mode, key)
    state = os.path.join(OUT, "%s_state.h5" % key)
    run([PACE, *params, "--set", "stimuli.0.count=%d" % beats,
         "--set", "time.duration_ms=%d" % (1000 * beats),
         "--set", "output.file=%s" % os.path.join(OUT, "%s_pace.h5" % key),
         "--set", "output.final_state=%s" % state])
    run([PACE, *params, "--set", "stages.ionic.initial_state=%s" % state,
         "--set", "stimuli.0.count=1", "--set", "time.duration_ms=1000",
         "--set", "probes.0.every_ms=%g" % DT_MS,
         # the pace pipeline's final_state is the tissue's paced state (out/states/): not this beat's
         "--set", "output.final_state=~",
         "--set", "output.file=%s" % os.path.join(OUT, "%s_beat.h5" % key)])
    return key


def repolarised_at(t, V):
    """Time (ms, on t's clock) V falls through V_max - 90% (V_max - V(t[0])):
    cardem.biomarkers' APD90 measured from t = 0, with the onset's V as rest."""
    b = beats(t, V, apd_from=0.0, v_rest="first")
    return b[0]["APD_ms"] if b else np.nan


def biomarkers(key):
    b = probe_beat(os.path.join(OUT, "%s_beat.h5" % key), apd_percent=(20, 50, 90))
    b.update(t=b["time_ms"], V=b["Vm"], Ca=b["Cai"])
    with h5py.File(os.path.join(OUT, "%s_pace.h5" % key), "r") as f:
        g = f["probes/cell"]
        tp, Vp, naip = g["time_ms"][()], g["Vm"][()], g["ionic/Nai"][()]
    t0 = tp[-1] - 1000.0  # start of the last paced beat (1 ms samples)
    last = (tp > t0 - 1e-9) & (tp < tp[-1] - 1e-9)
    # same threshold rule, 1 ms samples before
    b["dAPD90"] = repolarised_at(b["t"], b["V"]) - repolarised_at(tp[last] - t0, Vp[last])
    b["dNai"] = b["Nai"][-1] - naip[-1]
    b["Nai"] = b["Nai"][-1]
    return b


def table(res, mode, beats):
    rows = ["| set | V_rest (mV) | V_max (mV) | dV/dt max (mV/ms) | APD20 (ms) | "
            "APD50 (ms) | APD90 (ms) | Cai peak (uM) | Cai diastolic (uM) | "
            "Nai (mM) | drift/beat: APD90 (ms), Nai (mM) |",
            "|---|---|---|---|---|---|---|---|---|---|---|"]
    for name, key in SETS:
        b = res[mode, key]
        rows.append("| %s | %.2f | %.2f | %.1f | %.1f | %.1f | %.1f | %.3f | %.4f | %.2f | "
                    "%+.2f, %+.4f |" % (name, b["V_rest"], b["V_max"], b["dVdt"], b["APD20"],
                                        b["APD50"], b["APD90"], b["Ca_peak"], b["Ca_dia"],
                                        b["Nai"], b["dAPD90"], b["dNai"]))
    c = res[mode, "control"]
    checks = []
    for name, key in SETS[1:]:
        b = res[mode, key]
        checks.append("| %s | %s | %s | %s | %s | %s |" % (
            name,
            "yes" if b["APD90"] < c["APD90"] else "**no**",
            "yes" if b["V_rest"] < c["V_rest"] else "**no**",
            "yes" if b["Ca_peak"] < c["Ca_peak"] else "**no**",
            "yes" if b["dVdt"] > c["dVdt"] else "**no**",
            "yes" if b["V_max"] > c["V_max"] else "**no**"))
    return ("#### Nai and Ki %s (`clamp_Nai_Ki: %s`)\n\n" % (mode, dict(MODES)[mode]) +
            "Beat %d at 1 Hz after %d paced beats (2 nA, 2 ms), dt %g ms, scheme %s, RA cell. "
            "Generated by `studies/characterise_colman2013.py`; do not edit by hand.\n\n"
            % (beats + 1, beats, DT_MS, SCHEME) + "\n".join(rows) +
            "\n\nWhat the study relies on, against control (%s):\n\n" % mode +
            "| set | APD90 shorter | rest hyperpolarised | Ca transient lower | "
            "dV/dt max higher | overshoot higher |\n|---|---|---|---|---|---|\n" +
            "\n".join(checks) + "\n")


def plot(res, beats, png):
    from cardem.plot import plt, save  # matplotlib without a display (Agg)
    fig, axes = plt.subplots(len(MODES), 2, figsize=(11, 4 * len(MODES)), squeeze=False)
    for ax, (mode, _) in zip(axes, MODES):
        for name, key in SETS:
            b = res[mode, key]
            # Bosch carries AF1's numbers (bosch1999.yaml): dashed, on top of it.
            style = dict(label=name, lw=1.2, ls="--" if key == "bosch1999" else "-")
            ax[0].plot(b["t"], b["V"], **style)
            ax[1].plot(b["t"], b["Ca"] * 1e3, **style)
        ax[0].set(xlim=(0, 700), xlabel="time (ms)", ylabel="V (mV)",
                  title="colman2013, Nai/Ki %s: APs, beat %d at 1 Hz" % (mode, beats + 1))
        ax[1].set(xlim=(0, 700), xlabel="time (ms)", ylabel="Cai (uM)",
                  title="Ca2+ transients (Nai/Ki %s)" % mode)
        ax[0].legend(fontsize=8)
    fig.tight_layout()
    save(fig, png, dpi=110)


def main():
    global OUT
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--beats", type=int, default=100, help="paced beats before the measured one")
    ap.add_argument("--quick", action="store_true", help="3 paced beats, into --outdir (~15 s)")
    ap.add_argument("--outdir", help="write the doc and figure here instead of docs/models (and the runs under it)")
    a = ap.parse_args()
    if a.quick:
        a.outdir = a.outdir or os.path.join(ROOT, "out", "quick", "characterise_colman2013")
        a.beats = 3
    if a.outdir:
        OUT = os.path.join(a.outdir, "runs")
    doc, png = output_path(DOC, a.outdir), output_path(PNG, a.outdir)
    os.makedirs(OUT, exist_ok=True)
    jobs = [(mode, key) for mode, _ in MODES for _, key in SETS]
    with ThreadPoolExecutor(max_workers=os.cpu_count() or 2) as ex:
        list(ex.map(lambda j: simulate(j[0], j[1], a.beats), jobs))
    res = {(mode, key): biomarkers("%s_%s" % (mode, key)) for mode, key in jobs}
    text = "\n".join(table(res, mode, a.beats) for mode, _ in MODES)
    replace_between(doc, BEGIN, END, text)
    plot(res, a.beats, png)
    print(text)
    print("wrote %s and %s" % (doc, png))


if __name__ == "__main__":
    main()
