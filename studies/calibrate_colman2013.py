#!/usr/bin/python3
"""Open calibration of the colman2013 reconstruction (docs/models/calibration.md).

The full Colman et al. 2013 model is not public; the reconstruction
(CRN 1998 + Colman's published membrane changes, module defaults) rests
12 mV too negative and hardly contracts. This command fits a few
physically motivated parameters, each inside a published range, to the
targets written in docs/models/calibration.md, by Nelder-Mead (scipy, as
the study fitted its Rice parameters) over paced single cells run by
cardem itself: the same pipelines, protocol (100 beats at 1 Hz, then beat
101 recorded every step) and biomarkers as studies/single_cell_table.py (cardem.biomarkers.probe_beat).

    PYTHONPATH=build/python /usr/bin/python3 studies/calibrate_colman2013.py fit      # ~40 min on 2 cores
    PYTHONPATH=build/python /usr/bin/python3 studies/calibrate_colman2013.py report   # targets at the committed set
    PYTHONPATH=build/python /usr/bin/python3 studies/calibrate_colman2013.py probe [--ik1 maleckar2009] g_K1=0.062,g_bNa=0.0015 ...
                                                  # E/M0/M biomarkers at given points, no fit

`fit` writes pipelines/params/ionic/colman2013/calibrated.yaml (values,
objective and residuals in its comments) and out/calibration/fit.json;
`report` evaluates the committed calibrated.yaml and reconstruction.yaml,
adds the sensitivity table (each parameter +10 %) and writes the tables
of docs/models/calibration.md between its markers. The fit is
deterministic: run again, it reproduces the committed values.

How long: fit ~40 min, report ~5 min, checks ~10 min on 2 cores; `report
--quick` (3 paced beats, into --outdir, default
out/quick/calibrate_colman2013) ~30 s: its numbers are not the table's (the
table needs the 100 paced beats), it runs the table's code on them.

For the recovery test (tests/studies/test_calibrate.py) `fit` also takes
--targets FILE.json (synthetic targets), --fit NAMES, --beats N, --cases E,
--out DIR and --params-out FILE.
"""
import argparse
import hashlib
import json
import math
import os
import re
import subprocess
import sys
from concurrent.futures import ThreadPoolExecutor

import numpy as np

from cardem.biomarkers import probe_beat as biomarkers  # one biomarker rule for every table
from cardem.docs import output_path, replace_between

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
# CARDEM: another build of cardem (with CARDEM_MODULE_PATH for its modules), e.g. a copy
# that a long fit keeps using while the tree is rebuilt.
CARDEM = os.environ.get("CARDEM", os.path.join(ROOT, "build", "bin", "cardem"))
PARAMS_DIR = os.path.join(ROOT, "pipelines", "params", "ionic", "colman2013")
CALIBRATED = os.path.join(PARAMS_DIR, "calibrated.yaml")
RECONSTRUCTION = os.path.join(PARAMS_DIR, "reconstruction.yaml")
DOC = os.path.join(ROOT, "docs", "models", "calibration.md")
BEGIN, END = "<!-- calibration:begin -->", "<!-- calibration:end -->"
EM_STAGES = ("ionic", "sac", "myofilament")

# The fitted parameters: name, reconstruction value, published range, why it
# may differ (docs/models/calibration.md, "Parameters").
PARAMS = [
    ("g_K1", 0.1, (0.045, 0.18), "nS/pF",
     "IK1 density: isolated human atrial myocytes vary about 2-fold (Workman 2006: -4.1 +- 0.4 pA/pF, "
     "SEM of 30 cells); CRN 0.09, Colman 0.1"),
    ("g_bNa", 6.744375e-4, (6.744375e-4, 0.004), "nS/pF",
     "background Na+: CRN 6.744e-4, Colman/MSCSF 0.004 nS/pF, the two published values"),
    ("g_CaL", 0.12375, (0.0619, 0.2475), "nS/pF",
     "ICaL density: -5.0 +- 0.5 (Workman 2006) to -9.1 +- 1.0 pA/pF (Van Wagoner 1999), CRN x0.5-2"),
    ("I_up_max", 0.005, (0.0025, 0.01), "mM/ms",
     "SERCA uptake: CRN's value x0.5-2 (SERCA content varies between patients; Dobrev 2009)"),
]
PARAM = {p[0]: p for p in PARAMS}

# Fitted targets: key, case, biomarker, kind, value(s), tolerance, source. Cases: E (electrical only),
# M (electro-mechanical with I_SAC), M0 (the same cell with I_SAC off, G = 0: the grey traces of the
# study's Fig 1c, "without I_SAC"; they have force and shortening, so they are the EM cell, not E),
# M/M0 a ratio of the two.
TARGETS = [
    ("M0_rest", "M0", "V_rest", "point", -75.0, 2.0, "study 2.1 (Fig 1c, grey): rest -75 mV without I_SAC"),
    ("M_rest", "M", "V_rest", "point", -68.0, 2.0, "study 2.1 (Fig 1c, black): -68 mV with I_SAC"),
    ("M_short", "M", "short", "range", (7.0, 10.0), 1.0, "study 2.1: 7-10 % shortening"),
    ("M0_APD90", "M0", "APD90", "range", (176.0, 413.0), 20.0,
     "1 Hz human atrial SR myocytes: 176 +- 12 ms (Workman 2003, 1.25 Hz) to 413 ms (Van Wagoner 1999 "
     "Fig 5C, CL 1000 ms)"),
    ("M_M0_APD90", "M/M0", "APD90", "range", (0.85, 1.15), 0.05,
     "study Fig 1c: the APs with and without I_SAC nearly overlie (APD90 with = without)"),
]
# Keep the fitted factors near the published values: lambda (ln(x/x0)/ln 2)^2
# per parameter, so a factor of 2 costs as much as lambda^-1/2 tolerances.
PRIOR_WEIGHT = 0.05


def bad_input(msg):
    """Bad input: one line on stderr, exit status 2."""
    print("calibrate_colman2013.py: " + msg, file=sys.stderr)
    sys.exit(2)


def run(args):
    r = subprocess.run([CARDEM, "run"] + args + ["--quiet", "--threads", "1"], cwd=ROOT,
                       capture_output=True, text=True)
    if r.returncode != 0:
        raise RuntimeError("cardem failed: %s\n%s" % (" ".join(args), r.stderr))


def beat101(case, values, out, beats=100, af="control", base="reconstruction", period_ms=1000.0, extra=()):
    """Pace case E or M (`beats` beats of period_ms, M after its 2 s stretch),
    then record the next beat; values: {param: value} on top of base.yaml
    and the AF set; extra: more --set arguments (both runs). Returns the
    beat file."""
    # The key holds the parameter files' text, so a changed calibrated.yaml is never read from the cache.
    texts = [open(os.path.join(PARAMS_DIR, f + ".yaml")).read() for f in (base, af)]
    key = json.dumps([case, sorted(values.items()), beats, af, base, texts] +
                     ([period_ms] if period_ms != 1000.0 else []) + list(extra))
    tag = "%s_%s_%s" % (case, af, hashlib.sha1(key.encode()).hexdigest()[:12])
    os.makedirs(out, exist_ok=True)
    beat = os.path.join(out, tag + "_beat.h5")
    if os.path.exists(beat):
        return beat
    em = case in ("M", "M0")
    sets = ["--set", "stages.ionic.params=[ionic/colman2013/%s.yaml, ionic/colman2013/%s.yaml]" % (base, af)]
    if case == "M0":  # the EM cell without I_SAC (equal to removing the stage: ctest single_cell_ablation)
        sets += ["--set", "stages.sac.G=0"]
    for k, v in sorted(values.items()):
        sets += ["--set", "stages.ionic.%s=%.10g" % (k, v)]
    state = os.path.join(out, tag + "_state.h5")
    t0 = 2000 if em else 0
    sets += list(extra)
    run(["pipelines/pace/colman2013_control%s.yaml" % ("_sac" if em else ""), *sets,
         "--set", "stimuli.0.count=%d" % beats, "--set", "stimuli.0.period_ms=%.10g" % period_ms,
         "--set", "time.duration_ms=%.10g" % (t0 + period_ms * beats),
         "--set", "probes.0.every_ms=10",
         "--set", "output.file=%s" % os.path.join(out, tag + "_pace.h5"),
         "--set", "output.final_state=%s" % state])
    for stage in (EM_STAGES if em else ("ionic",)):
        sets += ["--set", "stages.%s.initial_state=%s" % (stage, state)]
    tmp = beat + ".part"
    run(["pipelines/single_cell/%s.yaml" % ("M" if em else case), *sets, "--set", "output.file=%s" % tmp,
         "--set", "time.duration_ms=%.10g" % period_ms])
    os.replace(tmp, beat)
    return beat


def evaluate(values, out, cases=("E", "M", "M0"), beats=100, base="reconstruction", extra=()):
    with ThreadPoolExecutor(max_workers=2) as ex:
        paths = dict(zip(cases, ex.map(lambda c: beat101(c, values, out, beats, base=base, extra=extra), cases)))
    return {c: biomarkers(p) for c, p in paths.items()}


def marker_value(b, case, marker):
    """Biomarker `marker` of `case` in the evaluate() result b; case "M/M0"
    is the ratio of M's to M0's."""
    return b["M"][marker] / b["M0"][marker] if case == "M/M0" else b[case][marker]


def residual(t, b):
    key, case, marker, kind, value, tol = t[:6]
    x = marker_value(b, case, marker)
    if not np.isfinite(x):
        return 1e3
    if kind == "point":
        return (x - value) / tol
    lo, hi = value
    return (x - hi) / tol if x > hi else (x - lo) / tol if x < lo else 0.0


def objective_terms(values, b, targets, prior_weight=PRIOR_WEIGHT):
    r = [residual(t, b) for t in targets]
    prior = sum((math.log(values[n] / PARAM[n][1]) / math.log(2.0)) ** 2 for n in values)
    return r, sum(x * x for x in r) + prior_weight * prior


def fit(args):
    from scipy.optimize import minimize
    names = args.fit.split(",") if args.fit else [p[0] for p in PARAMS]
    unknown = [n for n in names if n not in PARAM]
    if unknown:
        bad_input("--fit %s: not a fitted parameter (choose from %s)" % (
            ",".join(unknown), ", ".join(PARAM)))
    cases = tuple(args.cases.split(","))
    if not set(cases) <= {"E", "M", "M0"}:
        bad_input("--cases %s: choose from E, M, M0" % args.cases)
    targets = TARGETS
    if args.targets:  # synthetic targets {case: {marker: value}}: points with unit tolerance
        try:
            syn = json.load(open(args.targets))
            targets = [("%s_%s" % (c, m), c, m, "point", float(v), syn.get("tol", {}).get(m, 1.0), "synthetic")
                       for c, d in syn["values"].items() for m, v in d.items()]
        except (OSError, ValueError, KeyError, AttributeError, TypeError) as e:
            bad_input("--targets %s: %s (expected {\"values\": {CASE: {MARKER: "
                     "number}}, \"tol\": {MARKER: number}})" % (args.targets, e))
    missing = sorted({t[1] for t in targets if t[1] != "M/M0"} - set(cases))
    if missing:
        bad_input("the targets need case(s) %s; add them to --cases" % ",".join(missing))
    x0 = np.zeros(len(names))  # u = ln(x / x_reconstruction)
    lo = np.array([math.log(PARAM[n][2][0] / PARAM[n][1]) for n in names])
    hi = np.array([math.log(PARAM[n][2][1] / PARAM[n][1]) for n in names])
    log = []

    def values_of(u):
        return {n: PARAM[n][1] * math.exp(x) for n, x in zip(names, u)}

    def J(u):
        if np.any(u < lo - 1e-12) or np.any(u > hi + 1e-12):  # outside the published range
            return 1e6 * (1.0 + float(np.sum(np.maximum(lo - u, 0) + np.maximum(u - hi, 0))))
        v = values_of(u)
        b = evaluate(v, args.out, cases, args.beats)
        r, j = objective_terms(v, b, targets, args.prior_weight)
        log.append({"values": v, "J": j, "residuals": r})
        print("J %.4f  %s  residuals %s" % (j, " ".join("%s=%.5g" % kv for kv in v.items()),
                                              " ".join("%.2f" % x for x in r)), flush=True)
        return j

    # First simplex: each parameter 30 % up from the reconstruction (inside its range).
    simplex = [x0] + [x0 + 0.3 * np.eye(len(names))[i] for i in range(len(names))]
    res = minimize(J, x0, method="Nelder-Mead",
                   options={"initial_simplex": np.array(simplex), "xatol": 0.005, "fatol": 1e-3,
                            "maxfev": args.max_evals})
    best = values_of(res.x)
    b = evaluate(best, args.out, cases, args.beats)
    r, j = objective_terms(best, b, targets, args.prior_weight)
    inside = all(PARAM[n][2][0] * (1 - 1e-9) <= v <= PARAM[n][2][1] * (1 + 1e-9) for n, v in best.items())
    record = {"values": best, "J": j, "residuals": dict(zip([t[0] for t in targets], r)),
              "evaluations": len(log), "converged": bool(res.success), "inside_ranges": inside,
              "message": str(res.message)}
    os.makedirs(args.out, exist_ok=True)
    json.dump({"result": record, "log": log}, open(os.path.join(args.out, "fit.json"), "w"), indent=1)
    write_params(args.params_out, best, record)
    print("fit: J %.4f after %d evaluations (%s); %s" % (j, len(log), res.message,
                                                         "inside the ranges" if inside else "OUTSIDE a range"))
    return 0 if inside else 1


def write_params(path, values, record):
    lines = ["# colman2013 calibrated control: written by",
             "#   PYTHONPATH=build/python /usr/bin/python3 studies/calibrate_colman2013.py fit",
             "# (Nelder-Mead on the targets of docs/models/calibration.md; do not edit by hand).",
             "# Put it before the remodelling file: params: [ionic/colman2013/calibrated.yaml,",
             "# ionic/colman2013/af3.yaml]; reconstruction.yaml holds the uncalibrated values.",
             "# Objective %.4f after %d evaluations; residuals (in tolerances): %s" % (
                 record["J"], record["evaluations"],
                 ", ".join("%s %.2f" % kv for kv in record["residuals"].items()))]
    for n, v in values.items():
        p = PARAM.get(n)
        lines.append("%s: %.4g %s   # reconstruction %g, range %g-%g" % (
            n, v, p[3] if p else "", p[1] if p else float("nan"), *(p[2] if p else (0, 0))))
    open(path, "w").write("\n".join(lines) + "\n")


def read_params(path):
    vals = {}
    for line in open(path):
        m = re.match(r"^(\w+):\s*([-+0-9.eE]+)", line)
        if m:
            vals[m.group(1)] = float(m.group(2))
    return vals


def report(args):
    cal = read_params(CALIBRATED)
    out = args.out
    if args.quick:
        out = args.out = os.path.join(args.outdir or os.path.join(ROOT, "out", "quick", "calibrate_colman2013"), "runs")
        args.outdir, args.beats = os.path.dirname(out), 3
    doc = output_path(DOC, args.outdir)
    rows = []
    base = evaluate({}, out, beats=args.beats)
    best = evaluate(cal, out, beats=args.beats)
    _, j0 = objective_terms({}, base, TARGETS)
    r1, j1 = objective_terms(cal, best, TARGETS)
    r0, _ = objective_terms({n: PARAM[n][1] for n in cal}, base, TARGETS)
    rows.append("| target | source | reconstruction | calibrated | residual (tolerances) |")
    rows.append("|---|---|---|---|---|")
    for t, a, b in zip(TARGETS, r0, r1):
        key, case, marker, kind, value, tol, src = t
        want = ("%g" % value) if kind == "point" else "%g-%g" % value
        rows.append("| %s %s = %s (tol %g) | %s | %.2f | %.2f | %.2f |" % (
            case, marker, want, tol, src, marker_value(base, case, marker), marker_value(best, case, marker), b))
    rows.append("")
    rows.append("Objective (sum of squared residuals + %g x prior): reconstruction %.3f, calibrated %.3f." %
                (PRIOR_WEIGHT, j0, j1))
    rows.append("")
    rows.append("| parameter | reconstruction | calibrated | factor | range |")
    rows.append("|---|---|---|---|---|")
    for n, v in cal.items():
        p = PARAM[n]
        rows.append("| `%s` | %g %s | %.4g | x%.3f | %g-%g |" % (n, p[1], p[3], v, v / p[1], *p[2]))
    rows.append("")
    # Sensitivity: each parameter +10 % from the calibrated set.
    markers = [("E", "V_rest"), ("M0", "V_rest"), ("M", "V_rest"), ("E", "APD90"), ("M0", "APD90"),
               ("M", "APD90"), ("M", "short"), ("M0", "Ca_peak"), ("M", "Ca_peak")]
    rows.append("Sensitivity: change of each biomarker when one parameter is raised by 10 % from the "
                "calibrated set (beat 101).\n")
    rows.append("| +10 % | " + " | ".join("%s %s" % m for m in markers) + " |")
    rows.append("|---" * (len(markers) + 1) + "|")
    for n in cal:
        v = dict(cal)
        v[n] *= 1.1
        bb = evaluate(v, out, beats=args.beats)
        rows.append("| `%s` | " % n + " | ".join("%+.2f" % (bb[c][m] - best[c][m]) for c, m in markers) + " |")
    text = "\n".join(rows) + "\n"
    replace_between(doc, BEGIN, END, text)
    print(text)
    return 0


CBEGIN, CEND = "<!-- calibration-checks:begin -->", "<!-- calibration-checks:end -->"
AF_SETS = [("AF1", "af1", 94), ("AF2", "af2", 92), ("AF3", "af3", 83), ("AF4", "af4", 92)]
RATES_HZ = (1, 2, 3, 4)


def pacing_period_ms(hz):
    """Pacing period of a rate, a whole number of 0.02 ms steps (3 Hz: 333.34 ms)."""
    return round(1000.0 / hz / 0.02) * 0.02


def s2_captures(base, af, s2_ms, out):
    """After 100 S1 beats at 1 Hz (the paced state) and one more S1 at 0 ms,
    does an S2 at s2_ms capture (V_max > 0 mV and dV/dt max > 40 mV/ms after
    it, the rule of tests/ionic/test_colman2013.c)?"""
    import h5py
    f = s2_run(base, af, s2_ms, out)
    with h5py.File(f) as h:
        g = h["probes/cell"]
        t, V, dV = g["time_ms"][()], g["Vm"][()], g["ionic/dVdt"][()]
    after = t > s2_ms + 0.02   # from the step after the S2 onset (dt 0.02 ms)
    return bool(V[after].max() > 0.0 and dV[after].max() > 40.0)


def s2_run(base, af, s2_ms, out):
    """The S1-S2 run of s2_captures (made once): its output file."""
    beat = beat101("E", {}, out, af=af, base=base)
    state = beat.replace("_beat.h5", "_state.h5")
    f = os.path.join(out, "s2_%s_%g.h5" % (os.path.basename(beat)[:-len("_beat.h5")], s2_ms))
    if not os.path.exists(f):
        run(["pipelines/single_cell/E.yaml",
             "--set", "stages.ionic.params=[ionic/colman2013/%s.yaml, ionic/colman2013/%s.yaml]" % (base, af),
             "--set", "stages.ionic.initial_state=%s" % state,
             "--set", "stimuli=[{name: s1, t_ms: 0, duration_ms: 2, amplitude_nA: 2}, "
                      "{name: s2, t_ms: %g, duration_ms: 2, amplitude_nA: 2}]" % s2_ms,
             "--set", "time.duration_ms=%g" % (s2_ms + 300), "--set", "output.file=%s" % f])
    return f


def shortest_s2(base, af, out, lo=40.0, hi=600.0):
    """Bisection to 1 ms on the S2 coupling interval (lo fails, hi captures)."""
    if not s2_captures(base, af, hi, out):
        return float("nan")
    while hi - lo > 1.0:
        mid = math.floor(0.5 * (lo + hi))
        if s2_captures(base, af, mid, out):
            hi = mid
        else:
            lo = mid
    return hi


def checks_for(base, out):
    """The checks C1-C8 of docs/models/calibration.md for base (the
    calibrated or the reconstruction parameter file)."""
    jobs = [(c, a, 1000.0) for c in ("M", "M0") for a in ["control"] + [k for _, k, _ in AF_SETS]]
    jobs += [("E", a, 1000.0) for a in ("control", "af3", "bosch1999")]
    jobs += [("E", a, pacing_period_ms(hz)) for a in ("control", "af3") for hz in RATES_HZ[1:]]
    with ThreadPoolExecutor(max_workers=2) as ex:
        paths = list(ex.map(lambda j: beat101(j[0], {}, out, af=j[1], base=base, period_ms=j[2]), jobs))
    b = {j: biomarkers(p) for j, p in zip(jobs, paths)}
    with ThreadPoolExecutor(max_workers=2) as ex:
        s2 = dict(zip(("control", "af3"), ex.map(lambda a: shortest_s2(base, a, out), ("control", "af3"))))
    return b, s2


def checks(args):
    out = args.out
    res = {base: checks_for(base, out) for base in ("reconstruction", "calibrated")}
    rows = ["| check | expected | reconstruction | calibrated | calibrated agrees? |", "|---|---|---|---|---|"]

    def yes(ok):
        return "yes" if ok else "**no**"

    def M(base, a="control", case="M"):
        return res[base][0][(case, a, 1000.0)]

    def E(base, a="control", period=1000.0):
        return res[base][0][("E", a, period)]

    for case, how in (("M", "with I_SAC"), ("M0", "without I_SAC")):
        for name, key, paper in AF_SETS:
            red = {bs: 100.0 * (1.0 - M(bs, key, case)["F_peak"] / M(bs, "control", case)["F_peak"]) for bs in res}
            rows.append("| C1 %s force reduction (%s, %s) | %d %% | %.0f %% | %.0f %% | %s |" % (
                name, case, how, paper, red["reconstruction"], red["calibrated"],
                yes(abs(red["calibrated"] - paper) <= 10)))
    for label, key in (("AF3", "af3"), ("Bosch", "bosch1999")):
        for m, word, sign in (("V_rest", "rest", -1), ("V_max", "overshoot", 1), ("dVdt", "dV/dt max", 1)):
            d = {bs: E(bs, key)[m] - E(bs)[m] for bs in res}
            rows.append("| C2 %s: %s vs control (E) | %s | %+.1f | %+.1f | %s |" % (
                label, word, "lower" if sign < 0 else "higher", d["reconstruction"], d["calibrated"],
                yes(sign * d["calibrated"] > 0)))
    for m, word, sign in (("V_max", "overshoot", -1), ("dVdt", "dV/dt max", -1), ("Ca_dia", "diastolic Cai", 1),
                          ("Ca_peak", "systolic Cai", 1)):
        d = {bs: M(bs)[m] - M(bs, case="M0")[m] for bs in res}
        rows.append("| C3 I_SAC: %s, M - M0 | %s | %+.3g | %+.3g | %s |" % (
            word, "lower" if sign < 0 else "higher (slightly)", d["reconstruction"], d["calibrated"],
            yes(sign * d["calibrated"] > 0)))
    for m, unit in (("V_rest", "mV"), ("APD90", "ms")):
        rows.append("| C4 %s, E / M0 (troponin: CRN's / Rice's) | close | %.1f / %.1f %s | %.1f / %.1f %s | "
                    "(reported) |" % (m, E("reconstruction")[m], M("reconstruction", case="M0")[m], unit,
                                      E("calibrated")[m], M("calibrated", case="M0")[m], unit))
    a50 = {bs: E(bs)["APD50"] for bs in res}
    rows.append("| C5 E APD50 | 9-200 ms | %.1f | %.1f | %s |" % (
        a50["reconstruction"], a50["calibrated"], yes(9 <= a50["calibrated"] <= 200)))
    cd = {bs: E(bs)["Ca_dia"] * 1e3 for bs in res}
    rows.append("| C6 E diastolic Cai | 164 +- 8 nM | %.0f nM | %.0f nM | %s |" % (
        cd["reconstruction"], cd["calibrated"], yes(abs(cd["calibrated"] - 164) <= 3 * 8)))
    for a, label in (("control", "control"), ("af3", "AF3")):
        txt = {bs: ", ".join("%.0f" % E(bs, a, pacing_period_ms(hz))["APD90"] for hz in RATES_HZ) for bs in res}
        apd = [E("calibrated", a, pacing_period_ms(hz))["APD90"] for hz in RATES_HZ]
        falls = all(np.isfinite(apd)) and all(x > y for x, y in zip(apd, apd[1:]))
        rows.append("| C7 %s APD90 at 1, 2, 3, 4 Hz (ms) | falls with rate; 2 Hz ~27 %% below 1 Hz | %s | %s | %s "
                    "(2 Hz: %+.0f %%) |" % (label, txt["reconstruction"], txt["calibrated"], yes(falls),
                                            100 * (apd[1] / apd[0] - 1)))
    s2 = {bs: res[bs][1] for bs in res}
    rows.append("| C8 shortest capturing S1-S2 (ms), control / AF3 | AF3 much shorter (ERP 203 -> 104) | %g / %g | "
                "%g / %g | %s |" % (s2["reconstruction"]["control"], s2["reconstruction"]["af3"],
                                    s2["calibrated"]["control"], s2["calibrated"]["af3"],
                                    yes(s2["calibrated"]["af3"] < 0.8 * s2["calibrated"]["control"])))
    rows.append("")
    rows.append("Biomarkers of beat 101 (1 Hz), calibrated set:\n")
    rows.append("| case | V_rest (mV) | overshoot (mV) | dV/dt max (mV/ms) | APD50 (ms) | APD90 (ms) | Cai dia / peak "
                "(uM) | F_active peak | shortening (%) |")
    rows.append("|---|---|---|---|---|---|---|---|---|")
    for case, a in (("M", "control"), ("M0", "control"), ("E", "control"), ("M", "af3"), ("M0", "af3"),
                    ("E", "af3")):
        bb = res["calibrated"][0][(case, a, 1000.0)]
        name = {"M": "M", "M0": "M0", "E": "E"}[case] if a == "control" else {"M": "MR", "M0": "MR0", "E": "ER"}[case]
        rows.append("| %s | %.2f | %.2f | %.1f | %.1f | %.1f | %.3f / %.3f | %s | %s |" % (
            name, bb["V_rest"], bb["V_max"], bb["dVdt"], bb["APD50"], bb["APD90"],
            bb["Ca_dia"], bb["Ca_peak"], "%.4f" % bb["F_peak"] if "F_peak" in bb else "—",
            "%.2f" % bb["short"] if "short" in bb else "—"))
    text = "\n".join(rows) + "\n"
    replace_between(DOC, CBEGIN, CEND, text)
    print(text)
    return 0


PROBE_MARKERS = (("V_rest", "mV"), ("APD90", "ms"), ("dVdt", "mV/ms"), ("short", "%"), ("Ca_peak", "uM"))


def probe(args):
    """Beat-101 biomarkers of E, M0 and M at given points of parameter space
    (no fit): a measured map of where the cell can rest, e.g. with the
    other IK1 form (--ik1 maleckar2009)."""
    points = []
    for spec in args.points:
        vals = {}
        for item in spec.split(","):
            name, eq, v = item.partition("=")
            try:
                vals[name.strip()] = float(v)
            except ValueError:
                bad_input("point '%s': give NAME=VALUE[,NAME=VALUE...] with numbers (e.g. g_K1=0.062,g_bNa=0.0015)"
                          % spec)
            if not eq or not name.strip():
                bad_input("point '%s': give NAME=VALUE[,NAME=VALUE...]" % spec)
        points.append(vals)
    extra = ("--set", "stages.ionic.ik1=%s" % args.ik1)
    cases = ("E", "M0", "M")
    columns = [(c, m, u) for c in cases for m, u in PROBE_MARKERS if not (m == "short" and c == "E")]
    header = ["ik1", "base"] + [p[0] for p in PARAMS] + \
        ["%s_%s_%s" % (c, m, u.replace("/", "_per_").replace("%", "pct")) for c, m, u in columns]
    base = read_params(os.path.join(PARAMS_DIR, args.base + ".yaml"))
    rows = []
    for vals in points:
        b = evaluate(vals, args.out, cases, args.beats, base=args.base, extra=extra)
        row = [args.ik1, args.base] + ["%.6g" % vals.get(n, base.get(n, PARAM[n][1])) for n, *_ in PARAMS]
        row += ["%.4g" % b[c][m] for c, m, _ in columns]
        rows.append(row)
        print(" ".join("%s=%s" % kv for kv in zip(header, row)), flush=True)
    if args.csv:
        with open(args.csv + ".part", "w") as f:
            f.write("# calibrate_colman2013.py probe --ik1 %s --base %s %s\n"
                    % (args.ik1, args.base, " ".join(args.points)))
            f.write(",".join(header) + "\n")
            for r in rows:
                f.write(",".join(r) + "\n")
        os.replace(args.csv + ".part", args.csv)
    return 0


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    sub = ap.add_subparsers(dest="cmd", required=True)
    f = sub.add_parser("fit", help="fit the parameters (writes the calibrated parameter file)")
    f.add_argument("--fit", help="comma-separated parameter names (default: all of PARAMS)")
    f.add_argument("--targets", help="synthetic targets JSON (recovery test) instead of TARGETS")
    f.add_argument("--cases", default="M,M0", help="cases simulated per evaluation: E, M, M0 (default M,M0)")
    f.add_argument("--beats", type=int, default=100, help="paced beats before the recorded one (default 100)")
    f.add_argument("--max-evals", type=int, default=120, help="objective calls of Nelder-Mead (default 120)")
    f.add_argument("--prior-weight", type=float, default=PRIOR_WEIGHT,
                   help="weight of the pull to the published values (default %g)" % PRIOR_WEIGHT)
    f.add_argument("--out", default=os.path.join(ROOT, "out", "calibration"),
                   help="cardem runs and fit.json (cached by inputs; default out/calibration)")
    f.add_argument("--params-out", default=CALIBRATED, help="parameter file written (default calibrated.yaml)")
    r = sub.add_parser("report", help="tables of docs/models/calibration.md at the committed set")
    r.add_argument("--out", default=os.path.join(ROOT, "out", "calibration"))
    r.add_argument("--beats", type=int, default=100, help="paced beats before the recorded one (default 100)")
    r.add_argument("--outdir", help="write the doc here instead of docs/models")
    r.add_argument("--quick", action="store_true", help="3 paced beats, runs and doc in --outdir (~30 s; "
                   "the numbers are not the table's, the code path is)")
    c = sub.add_parser("checks", help="the checks not fitted to (C1-C8), reconstruction and calibrated")
    c.add_argument("--out", default=os.path.join(ROOT, "out", "calibration"))
    pr = sub.add_parser("probe", help="E, M0, M biomarkers at given parameter points (no fit)")
    pr.add_argument("points", nargs="+", metavar="NAME=V[,NAME=V...]",
                    help="one point per argument, on top of --base (e.g. g_K1=0.062,g_bNa=0.0015)")
    pr.add_argument("--ik1", default="crn1998", choices=("crn1998", "maleckar2009"),
                    help="colman2013's IK1 form (default crn1998)")
    pr.add_argument("--base", default="reconstruction", choices=("reconstruction", "calibrated"),
                    help="parameter file under the point (default reconstruction)")
    pr.add_argument("--beats", type=int, default=100, help="paced beats before the recorded one (default 100)")
    pr.add_argument("--csv", help="also write the table to this CSV file")
    pr.add_argument("--out", default=os.path.join(ROOT, "out", "calibration"))
    a = ap.parse_args()
    if not os.path.exists(CARDEM):
        sys.exit("%s missing: build first (bash scripts/build.sh)" % CARDEM)
    try:
        return {"fit": fit, "report": report, "checks": checks, "probe": probe}[a.cmd](a)
    except RuntimeError as e:  # a cardem run failed: its command and message, no traceback
        sys.exit("calibrate_colman2013.py: %s" % e)


if __name__ == "__main__":
    sys.exit(main())
