#!/usr/bin/python3
"""Schemes and speed against error for the CRN-family kernel (issue 3 item 6).

For courtemanche1998, colman2013 control and colman2013 AF3 (module
defaults, i.e. colman2013 with Nai/Ki clamped), runs
build/tests/ionic/crn_scheme_study: a GSL rk8pd reference (abs = rel =
1e-10) and every scheme (rush_larsen, euler, rl2) at dt 0.001 ... 0.05 ms,
10 beats at 1 Hz (2 nA, 2 ms), biomarkers of beat 10. Error = scheme -
reference; cost = thread CPU time of the stepping per simulated second and
per cell-step (one cell, one thread).

Writes the table between the markers in docs/performance.md and the
work-precision figure docs/performance_schemes.png. Models run one after
the other (timing); the machine's CPU idle share during the study goes into
the text. Usage (repository root, after the build):
    PYTHONPATH=build/python /usr/bin/python3 studies/scheme_study.py [--beats N] [--wait-idle S]
(--wait-idle: before each model wait up to S s for the CPUs to be >= 90 %
idle; the machine has 2 cores shared with other jobs.) Full: about 10 min
on one core. --quick: courtemanche1998 only, 1 beat, the table and figure
in --outdir (default out/quick/scheme_study).
"""
import argparse
import os
import subprocess
import sys
import time

from cardem.docs import output_path, replace_between

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
TOOL = os.path.join(ROOT, "build", "tests", "ionic", "crn_scheme_study")
DOC = os.path.join(ROOT, "docs", "performance.md")
PNG = os.path.join(ROOT, "docs", "performance_schemes.png")
MODELS = [("crn", "courtemanche1998"), ("colman", "colman2013 control"),
          ("colman_af3", "colman2013 AF3")]
SCHEMES = ["rush_larsen", "euler", "rl2", "rush_larsen+table", "rl2+table"]
BEGIN, END = "<!-- schemes:begin -->", "<!-- schemes:end -->"
METRICS = [("APD90", "APD90 (ms)", 1.0), ("V_max", "V_max (mV)", 1.0),
           ("dVdt_max", "dV/dt max (mV/ms)", 1.0), ("Cai_peak", "peak Cai (%)", None)]


def cpu_times():
    with open("/proc/stat") as f:
        v = [int(x) for x in f.readline().split()[1:]]
    return sum(v), v[3] + v[4]


def idle_pct(seconds=1.0):
    t0, i0 = cpu_times()
    time.sleep(seconds)
    t1, i1 = cpu_times()
    return 100.0 * (i1 - i0) / max(1, t1 - t0)


def wait_idle(limit_s):
    t0 = time.time()
    p = idle_pct()
    while p < 90.0 and time.time() - t0 < limit_s:
        print("scheme_study: CPUs only %.0f %% idle; waiting..." % p, file=sys.stderr)
        time.sleep(4)
        p = idle_pct()
    return p


def parse(line):
    kind, rest = line.split(" ", 1)
    d = {}
    for kv in rest.split():
        k, v = kv.split("=", 1)
        try:
            d[k] = float(v)
        except ValueError:
            d[k] = v
    return kind, d


def study(model, beats, tool=TOOL):
    r = subprocess.run([tool, "--model", model, "--beats", str(beats),
                        "--schemes", ",".join(SCHEMES)],
                       capture_output=True, text=True)
    if r.returncode != 0:
        sys.exit("crn_scheme_study failed:\n" + r.stderr)
    out = {"runs": []}
    for line in r.stdout.splitlines():
        kind, d = parse(line)
        if kind == "run":
            out["runs"].append(d)
        else:
            out[kind] = d
    return out


def error(run, ref, key):
    if "V_max" not in run:
        return float("nan")
    if key == "Cai_peak":
        return 100.0 * (run[key] - ref[key]) / ref[key]
    return run[key] - ref[key]


def ran(res):
    """The (model, label) pairs of MODELS that res holds, in MODELS' order."""
    return [(m, label) for m, label in MODELS if m in res]


def table(res, beats, idle):
    rows = ["| model | scheme | dt (ms) | APD90 error (ms) | V_max error (mV) | dV/dt max error "
            "(mV/ms) | peak Cai error (%) | ns / cell-step | CPU s / simulated s |",
            "|---|---|---:|---:|---:|---:|---:|---:|---:|"]
    for model, label in ran(res):
        ref = res[model]["ref"]
        for run in res[model]["runs"]:
            note = "" if run["limit_ok"] else " (refused)"
            if not run["finite"] or not run["fired"]:
                errs = ["NaN" if not run["finite"] else "no AP"] * 4
            else:
                errs = ["%+.3g" % error(run, ref, k) for k, _, _ in METRICS]
            cost = run["cpu_s"] / (beats * 1.0)  # beats of 1 s
            rows.append("| %s | %s | %g%s | %s | %.0f | %.3g |" % (
                label, run["scheme"], run["dt"], note, " | ".join(errs),
                run["ns_per_step"], cost))
    refs = "; ".join("%s: APD90 %.2f ms, V_max %.2f mV, dV/dt max %.1f mV/ms, peak Cai %.4f uM"
                     % (label, res[m]["ref"]["APD90"], res[m]["ref"]["V_max"],
                        res[m]["ref"]["dVdt_max"], 1e3 * res[m]["ref"]["Cai_peak"])
                     for m, label in ran(res))
    lim = "; ".join("%s: V bound %.4g ms, tau_min %.4g ms" % (
        label, res[m]["limits"]["v_bound_ms"], res[m]["limits"]["tau_min_ms"])
        for m, label in ran(res))
    return ("Generated by `studies/scheme_study.py` (%d beats at 1 Hz, 2 nA / 2 ms, beat %d "
            "measured; GSL rk8pd abs = rel = 1e-10); do not edit by hand. CPU idle during the "
            "study: %.0f %% of both CPUs (one CPU busy with the study is 50 %%; lower means "
            "other jobs ran, which the CPU-time cost mostly, but not wholly, discounts).\n\n"
            "Reference (beat %d): %s.\n\nLimits: %s. \"(refused)\": beyond the scheme's dt "
            "limit, which the modules refuse at create; the kernel was run there anyway.\n\n"
            % (beats, beats, idle, beats, refs, lim) + "\n".join(rows) + "\n")


def plot(res, beats, png):
    from cardem.plot import plt, save  # matplotlib without a display (Agg)
    fig, axes = plt.subplots(2, 2, figsize=(11, 8))
    colors = {"rush_larsen": "C0", "euler": "C3", "rl2": "C2", "rush_larsen+table": "C1",
              "rl2+table": "C4"}
    styles = dict(crn="-", colman="--", colman_af3=":")
    marks = dict(crn="o", colman="s", colman_af3="^")
    for ax, (key, label, _) in zip(axes.flat, METRICS):
        for model, mlabel in ran(res):
            ref = res[model]["ref"]
            for sc in SCHEMES:
                pts = [(r["cpu_s"] / beats, abs(error(r, ref, key)), r["dt"])
                       for r in res[model]["runs"]
                       if r["scheme"] == sc and r["finite"] and r["fired"] and r["limit_ok"]]
                pts = [p for p in pts if p[1] > 0]
                if not pts:
                    continue
                x, y, _ = zip(*pts)
                ax.loglog(x, y, styles[model], marker=marks[model], color=colors[sc],
                          label="%s, %s" % (mlabel, sc), ms=4)
                if model == "crn":
                    for xi, yi, dt in pts:
                        ax.annotate("%g" % dt, (xi, yi), fontsize=6, xytext=(2, 2),
                                    textcoords="offset points")
        ax.set(xlabel="CPU s per simulated s (one cell)", ylabel="|error| " + label,
               title=label)
        ax.grid(True, which="both", lw=0.3)
    axes[0, 0].legend(fontsize=6, ncol=1)
    fig.suptitle("CRN-family schemes: error vs cost (dt in ms next to the CRN points; "
                 "only dt the modules accept)", fontsize=10)
    fig.tight_layout()
    save(fig, png, dpi=110)


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--beats", type=int, default=10)
    ap.add_argument("--wait-idle", type=float, default=0.0)
    ap.add_argument("--quick", action="store_true", help="courtemanche1998, 1 beat, into --outdir")
    ap.add_argument("--tool", default=TOOL, help="the crn_scheme_study binary (default build/tests/ionic/)")
    ap.add_argument("--outdir", help="write the table and figure here instead of docs/")
    a = ap.parse_args()
    models = MODELS
    if a.quick:
        a.outdir = a.outdir or os.path.join(ROOT, "out", "quick", "scheme_study")
        a.beats, models = 1, MODELS[:1]
    doc, png = output_path(DOC, a.outdir), output_path(PNG, a.outdir)
    start = time.time()
    res = {}
    t0, i0 = cpu_times()
    for m, _ in models:
        wait_idle(a.wait_idle)
        res[m] = study(m, a.beats, a.tool)
    t1, i1 = cpu_times()
    idle = 100.0 * (i1 - i0) / max(1, t1 - t0)  # over the studies and the waits
    text = table(res, a.beats, idle)
    replace_between(doc, BEGIN, END, text)
    plot(res, a.beats, png)
    print(text)
    print("%.0f s; wrote %s and %s" % (time.time() - start, doc, png))


if __name__ == "__main__":
    main()
