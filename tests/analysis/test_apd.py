#!/usr/bin/python3
"""The apd analysis module through the command line.

usage: test_apd.py CASE CARDEM MODULE_PATH WORKDIR SOURCE_DIR

known:      test_vtrace prescribes a train of smoothstep APs (5 cells with
            sub-step onset delays, 5 beats, cycle lengths 250, 235, ... ms,
            rest rising 1.5 mV a beat): every apd state against the closed
            form, to bounds derived from dt (below); two instances on two
            populations (APD90 from the -20 mV crossing with t_start; APD50
            from dV/dt max with a 0 mV threshold), NaN outside each
            population; count and last activation bit-identical to the
            activation module's, mean cycle length (t_last - t_first) /
            (count - 1).
every:      activation and apd with `every: k` (k = 1, 4, 10) see Vm every k
            steps: the activation times (first, last) and APD90 against the
            closed form to the bound of samples k dt apart (a crossing off
            by the window's (k - 1) dt fails it), T_up 10 ms.
unfinished: the rest rises 3 mV a beat and repol_fraction is 0.99: no AP
            reaches its 99 % level, yet every upstroke is a new beat (count,
            cycle lengths, the trough as the next beat's V_min), n_APD 0.
restore:    checkpoints in the upstroke before and after its steepest step,
            after the threshold, in the plateau, the repolarisation and the diastole: the restored
            runs (1 and 2 threads) end with the same bits in every apd state.
colman:     a colman2013 (control) cell paced 5 beats at 1 Hz by
            pipelines/single_cell/E.yaml without its initial state, then beat
            6 by E.yaml from that state: apd against the biomarkers of
            cardem.biomarkers.probe_beat (studies/single_cell_table.py) on the same trace (V_min = V_rest
            and V_peak = V_max exactly; dV/dt max within 1 %; APD90 from
            dV/dt max within dt), and against a reimplementation of its rules
            in numpy on the every-step trace (1e-9).

Bounds for the closed form (smoothstep S(x) = 3x^2 - 2x^3, h = dt / T):
  a crossing interpolated linearly between samples is off by at most
  dt^2 max|V''| / (8 min|V'|) over the step, i.e. dt^2 max|S''| /
  (8 T min S') (2.8e-5 ms for the upstroke at -20 mV, T_up = 1 ms);
  the steepest chord of S' = 6x(1 - x) (a parabola) over a step centred
  within h/2 of x = 1/2 lies in [1.5 - 2 h^2, 1.5 - h^2 / 2] A / T_up
  (1.4992 .. 1.4998 at h = 0.02), its time within dt/2 of T_up / 2;
  the peak and the diastolic minimum are flat parts of the curve: exact.
"""
import os
import subprocess
import sys

import h5py
import numpy as np

case, cardem, modpath, work, src = sys.argv[1:6]
os.makedirs(work, exist_ok=True)
DT = 0.02
EPS = 1e-9  # rounding of times of order 1000 ms and of the closed form


def run(text, *extra, tag="", expect=0):
    path = os.path.join(work, case + tag + ".yaml")
    with open(path, "w") as f:
        f.write(text)
    out = os.path.join(work, case + tag + ".h5")
    if os.path.exists(out):
        os.remove(out)
    r = subprocess.run([cardem, "run", path, "--module-path", modpath, "--output", out, "--quiet", *extra],
                       capture_output=True, text=True, cwd=src)
    if r.returncode != expect:
        sys.exit(f"{case}{tag}: exit {r.returncode}, expected {expect}: {r.stderr}")
    return out


def cli(*args):
    r = subprocess.run([cardem, "run", *args, "--quiet"], capture_output=True, text=True, cwd=src)
    if r.returncode:
        sys.exit(f"{case}: cardem run {' '.join(args)}: exit {r.returncode}: {r.stderr}")


def analysis(out, group):
    with h5py.File(out, "r") as f:
        return {k: v[()] for k, v in f["analysis/" + group].items()}


# ---------------------------------------------------------------- closed form
TRACE = dict(V_rest_mV=-80.0, dV_rest_mV=0.0, V_peak_mV=30.0, t0_ms=10.0, CL_ms=300.0, dCL_ms=0.0, n_beats=3,
             T_up_ms=1.0, T_plat_ms=2.0, T_rep_ms=100.0, delay_ms=0.0)


def S_inv(p):
    """x in [0, 1] with 3x^2 - 2x^3 = p."""
    return 0.5 - np.sin(np.arcsin(1.0 - 2.0 * p) / 3.0)


def crossing_bound(x, T, dt=DT):
    """Time error of a linearly interpolated crossing at x of a smoothstep of duration T, samples dt apart."""
    h = dt / T
    xs = np.linspace(max(x - h, 0.0), min(x + h, 1.0), 201)
    return dt ** 2 * np.max(np.abs(6.0 - 12.0 * xs)) / (8.0 * T * np.min(6.0 * xs * (1.0 - xs)))


def beats(tr, c, th, f, from_dvdt):
    """Every beat of cell c: analytic measures and their error bounds."""
    out, tk = [], tr["t0_ms"] + c * tr["delay_ms"]
    Vp, Tup = tr["V_peak_mV"], tr["T_up_ms"]
    for k in range(tr["n_beats"]):
        if k:
            tk += tr["CL_ms"] + (k - 1) * tr["dCL_ms"]
        vr, vr1 = tr["V_rest_mV"] + k * tr["dV_rest_mV"], tr["V_rest_mV"] + (k + 1) * tr["dV_rest_mV"]
        A = Vp - vr
        xa = S_inv((th - vr) / A)
        b = dict(t_act=tk + Tup * xa, e_act=crossing_bound(xa, Tup), dvdt=1.5 * A / Tup, t_dvdt=tk + Tup / 2,
                 V_min=vr, V_peak=Vp, apd=np.nan, e_apd=0.0)
        q = f * A / (Vp - vr1)  # the level V_p - f A on the fall from V_p to V_r(k+1)
        if q < 1.0:
            y = S_inv(q)
            t_rep = tk + Tup + tr["T_plat_ms"] + tr["T_rep_ms"] * y
            start, e_start = (b["t_dvdt"], DT / 2) if from_dvdt else (b["t_act"], b["e_act"])
            b.update(apd=t_rep - start, e_apd=crossing_bound(y, tr["T_rep_ms"]) + e_start)
        out.append(b)
    return out


def near(name, got, want, tol):
    if not abs(got - want) <= tol + EPS:
        sys.exit(f"{case}: {name} = {got!r}, closed form {want!r} (tolerance {tol:.3g})")


def check_cell(a, k, tr, c, th=-20.0, f=0.9, t_start=0.0, from_dvdt=False):
    """The states of population cell k (tissue cell c) against the closed form."""
    bs = beats(tr, c, th, f, from_dvdt)
    counted = [b for b in bs if b["t_act"] >= t_start]
    last, h = bs[-1], DT / tr["T_up_ms"]
    near("count", a["count"][k], len(counted), 0)
    near("t_act_ms", a["t_act_ms"][k], last["t_act"], last["e_act"])
    near("V_peak_mV", a["V_peak_mV"][k], last["V_peak"], 1e-12)
    near("V_min_mV", a["V_min_mV"][k], last["V_min"], 1e-12)
    unit = last["dvdt"] / 1.5
    lo, hi = unit * (1.5 - 2 * h * h), unit * (1.5 - h * h / 2)
    if not lo - EPS <= a["dVdt_max"][k] <= hi + EPS:
        sys.exit(f"{case}: dVdt_max {a['dVdt_max'][k]!r} outside [{lo!r}, {hi!r}] (closed form {last['dvdt']})")
    near("t_dVdt_max_ms", a["t_dVdt_max_ms"][k], last["t_dvdt"], DT / 2)
    cl = [bs[i]["t_act"] - bs[i - 1]["t_act"] for i in range(1, len(bs))]
    e_cl = 2 * max(b["e_act"] for b in bs)
    near("CL_ms", a["CL_ms"][k], cl[-1], e_cl)
    cl_counted = [cl[i - 1] for i in range(1, len(bs)) if bs[i - 1]["t_act"] >= t_start]
    near("CL_mean_ms", a["CL_mean_ms"][k], np.mean(cl_counted) if cl_counted else np.nan, e_cl)
    done = [b for b in bs if np.isfinite(b["apd"])]
    if done:
        near("APD_ms", a["APD_ms"][k], done[-1]["apd"], done[-1]["e_apd"])
    else:
        assert np.isnan(a["APD_ms"][k]), a["APD_ms"][k]
    done_counted = [b for b in done if b["t_act"] >= t_start]
    near("n_APD", a["n_APD"][k], len(done_counted), 0)
    if done_counted:
        near("APD_mean_ms", a["APD_mean_ms"][k], np.mean([b["apd"] for b in done_counted]),
             max(b["e_apd"] for b in done_counted))
    near("phase", a["phase"][k], 0.0 if np.isfinite(last["apd"]) else 1.0, 0)
    return bs


def scene(tissue, dur, tr, analysis_text, extra=""):
    p = ", ".join(f"{k}: {v}" for k, v in tr.items())
    return f"""
tissue: {tissue}
time: {{duration_ms: {dur}, dt_ms: {DT}}}
{extra}stages:
  ionic: {{module: test_vtrace, {p}}}
  analysis: {analysis_text}
output: {{file: unused.h5}}
"""


if case == "known":
    tr = dict(TRACE, n_beats=5, CL_ms=250.0, dCL_ms=-15.0, dV_rest_mV=1.5, delay_ms=0.0137)
    text = scene("{layout: cells, count: 5}", 1050, tr, """
    - {module: apd, population: a, t_start_ms: 300}
    - {module: apd, population: b, apd_from: dvdt_max, repol_fraction: 0.5, threshold_mV: 0}
    - {module: activation, t_start_ms: 300}""",
                 extra="populations:\n  a: {index_range: [0, 3]}\n  b: {index_range: [3, 5]}\n")
    out = run(text)
    a, b, act = analysis(out, "apd@a"), analysis(out, "apd@b"), analysis(out, "activation")
    worst = 0.0
    for c in range(3):
        bs = check_cell(a, c, tr, c, t_start=300.0)
        worst = max(worst, max(x["e_apd"] for x in bs))
        assert np.isnan(b["count"][c]) and np.isnan(b["APD_ms"][c]), "apd@b outside its population"
    for c in range(3, 5):
        check_cell(b, c, tr, c, th=0.0, f=0.5, from_dvdt=True)
        assert np.isnan(a["count"][c]) and np.isnan(a["APD_ms"][c]), "apd@a outside its population"
    sel = slice(0, 3)
    assert np.array_equal(a["count"][sel], act["count"][sel]), (a["count"], act["count"])
    assert np.array_equal(a["t_act_ms"][sel].view(np.uint64), act["t_last_ms"][sel].view(np.uint64)), \
        (a["t_act_ms"], act["t_last_ms"])
    cl = (act["t_last_ms"][sel] - act["t_first_ms"][sel]) / (act["count"][sel] - 1)
    assert np.allclose(a["CL_mean_ms"][sel], cl, rtol=1e-12, atol=0), (a["CL_mean_ms"], cl)
    print(f"known: 5 cells x 5 beats; APD90 {a['APD_ms'][:3]} ms (mean {a['APD_mean_ms'][:3]}),"
          f" dV/dt max {a['dVdt_max'][:3]} mV/ms, CL {a['CL_ms'][:3]} ms (mean {a['CL_mean_ms'][:3]});"
          f" APD50 from dV/dt max {b['APD_ms'][3:]} ms; all within the dt bounds (APD90 bound {worst:.2g} ms);"
          " count and t_act equal activation's bit for bit")

elif case == "every":
    tr = dict(TRACE, n_beats=3, CL_ms=250.0, T_up_ms=10.0, delay_ms=0.0137)
    worst = {}
    for k in (1, 4, 10):
        out = run(scene("{layout: cells, count: 3}", 620, tr, f"""
    - {{module: activation, every: {k}}}
    - {{module: apd, every: {k}}}"""), tag=f"_k{k}")
        act, a = analysis(out, "activation"), analysis(out, "apd")
        h = k * DT
        for c in range(3):
            bs = beats(tr, c, -20.0, 0.9, False)
            xa = S_inv((-20.0 - tr["V_rest_mV"]) / (tr["V_peak_mV"] - tr["V_rest_mV"]))
            e_act = crossing_bound(xa, tr["T_up_ms"], h)
            near(f"k={k} t_first_ms[{c}]", act["t_first_ms"][c], bs[0]["t_act"], e_act)
            near(f"k={k} t_last_ms[{c}]", act["t_last_ms"][c], bs[-1]["t_act"], e_act)
            near(f"k={k} apd t_act_ms[{c}]", a["t_act_ms"][c], bs[-1]["t_act"], e_act)
            y = S_inv(0.9)
            e_apd = e_act + crossing_bound(y, tr["T_rep_ms"], h)
            near(f"k={k} APD_ms[{c}]", a["APD_ms"][c], bs[-1]["apd"], e_apd)
            worst[k] = max(worst.get(k, 0.0), abs(act["t_first_ms"][c] - bs[0]["t_act"]))
    print("every: activation and APD90 with every 1, 4, 10 on the closed form; largest activation-time error "
          + ", ".join(f"k={k}: {w:.2g} ms" for k, w in worst.items()) + " (a window late by (k-1) dt would be "
          + ", ".join(f"{(k - 1) * DT:.2g}" for k in worst) + " ms)")

elif case == "unfinished":
    tr = dict(TRACE, n_beats=4, CL_ms=200.0, dV_rest_mV=3.0, delay_ms=0.31)
    out = run(scene("{layout: cells, count: 2}", 820, tr, "{module: apd, repol_fraction: 0.99}"))
    a = analysis(out, "apd")
    for c in range(2):
        check_cell(a, c, tr, c, f=0.99)
    assert np.all(a["n_APD"] == 0) and np.all(np.isnan(a["APD_ms"])) and np.all(a["count"] == 4)
    print(f"unfinished: count {a['count']}, n_APD {a['n_APD']}, V_min {a['V_min_mV']} mV (the trough),"
          f" CL {a['CL_ms']} ms, phase {a['phase']}")

elif case == "restore":
    tr = dict(TRACE, CL_ms=150.0, T_rep_ms=60.0, delay_ms=0.13)
    text = scene("{layout: cells, count: 3}", 400, tr, "{module: apd, threshold_mV: 0}")
    full = run(text, tag="_full")
    ref = analysis(full, "apd")
    for c in range(3):
        check_cell(ref, c, tr, c, th=0.0)
    # Beat 3 starts at 310, 310.13, 310.26 ms; dV/dt max at s = 0.5 ms, 0 mV
    # at 0.657 ms: at 310.58 ms cell 0 has passed its steepest step but not
    # the threshold (the run_ states carry it), at 310.7 ms it is activated
    # and still rising.
    for i, t_ck in enumerate([310.4, 310.58, 310.7, 312.0, 340.0, 395.0]):
        ck = os.path.join(work, f"ck_{i}.h5")
        run(text, "--checkpoint-every", str(t_ck), "--checkpoint", ck, tag=f"_first{i}")
        rest = run(text, "--restore", ck, "--threads", str(1 + i % 2), tag=f"_rest{i}")
        got = analysis(rest, "apd")
        for k in ref:
            if not np.array_equal(ref[k].view(np.uint64), got[k].view(np.uint64)):
                sys.exit(f"restore: {k} after a checkpoint at {t_ck} ms: {got[k]!r}, uninterrupted {ref[k]!r}")
    print(f"restore: 6 checkpoints (upstroke before and after dV/dt max, after 0 mV, plateau, repolarisation,"
          " diastole),"
          f" {len(ref)} states bit-identical on 1 and 2 threads")

elif case == "colman":
    from cardem.biomarkers import probe_beat  # the rules of docs/results/single_cell.md

    e_yaml = os.path.join(src, "pipelines", "single_cell", "E.yaml")
    state = os.path.join(work, "state.h5")
    beats_n = 5
    pace = os.path.join(work, "pace.h5")
    cli(e_yaml, "--output", pace, "--set", "stages.ionic.initial_state=~", "--set", f"stimuli.0.count={beats_n}",
        "--set", f"time.duration_ms={beats_n * 1000}", "--set", "probes=~", "--set", f"output.final_state={state}",
        "--set", "stages.analysis=[{module: apd}, {module: activation}]")
    p, act = analysis(pace, "apd"), analysis(pace, "activation")
    assert p["count"][0] == beats_n and p["n_APD"][0] == beats_n, (p["count"], p["n_APD"])
    assert p["t_act_ms"][0] == act["t_last_ms"][0]
    assert abs(p["CL_mean_ms"][0] - (act["t_last_ms"][0] - act["t_first_ms"][0]) / (beats_n - 1)) < 1e-9
    assert abs(p["CL_ms"][0] - 1000.0) < 0.5, p["CL_ms"]
    res = {}
    for mode in ("threshold", "dvdt_max"):
        out = os.path.join(work, f"beat_{mode}.h5")
        cli(e_yaml, "--output", out, "--set", f"stages.ionic.initial_state={state}",
            "--set", f"stages.analysis={{module: apd, apd_from: {mode}}}")
        res[mode] = {k: v[0] for k, v in analysis(out, "apd").items()}
    a, d = res["threshold"], res["dvdt_max"]
    tab = probe_beat(out)
    # the same rules in numpy on the trace the module saw (every step)
    with h5py.File(out, "r") as f:
        t, V = f["probes/cell/time_ms"][()], f["probes/cell/Vm"][()]
    assert np.allclose(np.diff(t), DT, rtol=0, atol=1e-9)
    i = int(np.nonzero((V[:-1] < -20.0) & (V[1:] >= -20.0))[0][0])
    t_act = t[i] + DT * (-20.0 - V[i]) / (V[i + 1] - V[i])
    ipk = int(np.argmax(V))
    slopes = np.diff(V[: ipk + 1]) / DT
    j = int(np.argmax(slopes))
    level = V[ipk] - 0.9 * (V[ipk] - V[: i + 1].min())
    r = ipk + int(np.nonzero((V[ipk:-1] >= level) & (V[ipk + 1:] < level))[0][0])
    t_rep = t[r] + DT * (V[r] - level) / (V[r] - V[r + 1])
    mine = dict(t_act_ms=t_act, dVdt_max=slopes[j], t_dVdt_max_ms=t[j] + DT / 2, V_peak_mV=V[ipk],
                APD_ms=t_rep - t_act, V_min_mV=V[: i + 1].min())
    for k, v in mine.items():
        assert abs(a[k] - v) <= 1e-9 * max(1.0, abs(v)), (k, a[k], v)
    assert abs(d["APD_ms"] - (t_rep - (t[j] + DT / 2))) < 1e-9
    # against the table's rules: V_rest at the stimulus onset, RHS dV/dt
    assert a["V_min_mV"] == tab["V_rest"] and a["V_peak_mV"] == tab["V_max"], (a, tab)
    rel = a["dVdt_max"] / tab["dVdt"] - 1.0
    assert abs(rel) < 0.01, (a["dVdt_max"], tab["dVdt"])
    assert abs(d["APD_ms"] - tab["APD90"]) <= DT + 1e-9, (d["APD_ms"], tab["APD90"])
    assert abs((a["APD_ms"] - d["APD_ms"]) - (a["t_dVdt_max_ms"] - a["t_act_ms"])) < 1e-9
    print(f"colman: beat {beats_n + 1}: APD90 {a['APD_ms']:.4f} ms from -20 mV, {d['APD_ms']:.4f} from dV/dt max,"
          f" table {tab['APD90']:.4f}; dV/dt max {a['dVdt_max']:.3f} mV/ms (step slope) against {tab['dVdt']:.3f}"
          f" (RHS) ({100 * rel:+.2f} %); V_min {a['V_min_mV']:.4f} = V_rest, V_peak {a['V_peak_mV']:.4f} = V_max;"
          f" paced beats: APD90 mean {p['APD_mean_ms'][0]:.2f} ms, CL mean {p['CL_mean_ms'][0]:.4f} ms")
else:
    sys.exit(f"unknown case {case}")
