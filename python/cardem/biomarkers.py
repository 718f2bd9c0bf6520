"""Action-potential biomarkers of a Vm trace: activation, upstroke, peak,
diastolic minimum, APD and cycle length of every beat, by the rule of the
C analysis module modules/analysis/apd.c (docs/models/apd.md), step for
step, so that a probe recorded at every step gives the module's numbers.

The trace is read as the module sees the run: the step from t[k] to t[k+1]
has V_0 = v[k] and V_1 = v[k+1], dt = t[k+1] - t[k].

  activation  upward crossing of threshold_mV, interpolated
                  t_act = t + dt (V_th - V_0) / (V_1 - V_0);
  dV/dt max   largest step slope (V_1 - V_0) / dt from the diastolic
              minimum to the peak; its time the step's midpoint;
  V_min       the lowest V since the previous activation; V_peak the highest
              V after the activation;
  APD         from the activation (apd_from "threshold"), the time of dV/dt
              max ("dvdt_max") or a given time in ms (a number), to the
              downward crossing of V_peak - repol_fraction (V_peak - V_min),
              interpolated like the activation (0.9: APD90);
  cycle       time between successive activations.

Two documented variants of the reference points, for single-beat tables
that start at the stimulus onset (studies/single_cell_table.py):
v_rest="first" takes V at the first sample as the minimum; dvdt=array
takes dV/dt from the ionic module's right-hand side as recorded by a probe
(the value recorded at t[k+1] is the slope of the step from t[k], so the
time of dV/dt max is t[k], the start of that step).

Units: t in ms, V in mV, dV/dt in mV/ms.
"""
import numpy as np

NAN = float("nan")


def _steps(t, v, dvdt):
    """Per step k (t[k] -> t[k+1]): (dt, slope, time of the slope)."""
    dt = np.diff(t)
    if dvdt is None:
        return dt, np.diff(v) / dt, t[:-1] + 0.5 * dt
    d = np.asarray(dvdt, float).reshape(-1)
    if d.size != t.size:
        raise ValueError(f"dvdt has {d.size} samples for {t.size} times")
    return dt, d[1:], t[:-1].copy()


def _apd_run(t_ms, v_mV, threshold_mV, repol_fraction, apd_from, t_start_ms, dvdt, v_rest):
    t = np.asarray(t_ms, float).reshape(-1)
    v = np.asarray(v_mV, float).reshape(-1)
    if t.size != v.size:
        raise ValueError(f"{t.size} times for {v.size} values")
    if v_rest not in ("min", "first"):
        raise ValueError(f"v_rest '{v_rest}': 'min' or 'first'")
    if not (apd_from in ("threshold", "dvdt_max") or isinstance(apd_from, (int, float))):
        raise ValueError(f"apd_from '{apd_from}': 'threshold', 'dvdt_max' or a time in ms")
    th, f = float(threshold_mV), float(repol_fraction)
    s = dict(count=0.0, t_act_ms=NAN, APD_ms=NAN, APD_mean_ms=NAN, n_APD=0.0, dVdt_max=NAN, t_dVdt_max_ms=NAN,
             V_peak_mV=NAN, V_min_mV=NAN, CL_ms=NAN, CL_mean_ms=NAN)
    beats = []
    if t.size < 2:
        return s, beats
    dts, slopes, mids = _steps(t, v, dvdt)
    v_first = float(v[0])
    run_min, run_slope, run_t = v_first, 0.0, 0.0
    phase = False
    for k in range(t.size - 1):
        v0, v1, dt = float(v[k]), float(v[k + 1]), float(dts[k])
        slope, mid, tk = float(slopes[k]), float(mids[k]), float(t[k])
        if v1 < run_min:
            run_min, run_slope, run_t = v1, slope, mid
        elif slope > run_slope:
            run_slope, run_t = slope, mid
        if v0 < th and v1 >= th:
            ts = tk + dt * (th - v0) / (v1 - v0)
            if ts >= t_start_ms:
                if s["count"] >= 1.0:
                    n = s["count"]
                    x = ts - s["t_act_ms"]
                    s["CL_mean_ms"] = x if n == 1.0 else s["CL_mean_ms"] + (x - s["CL_mean_ms"]) / n
                s["count"] += 1.0
            s["CL_ms"] = ts - s["t_act_ms"]
            s["t_act_ms"] = ts
            s["V_min_mV"] = v_first if v_rest == "first" else run_min
            s["V_peak_mV"] = v1
            s["dVdt_max"] = run_slope
            s["t_dVdt_max_ms"] = run_t
            phase = True
            run_min, run_slope, run_t = v1, slope, mid
            beats.append(dict(_beat(s), APD_ms=NAN, t_repol_ms=NAN))
        elif phase:
            if v1 > s["V_peak_mV"]:
                s["V_peak_mV"] = v1
                if slope > s["dVdt_max"]:
                    s["dVdt_max"], s["t_dVdt_max_ms"] = slope, mid
                beats[-1].update(_beat(s))
                continue
            vp = s["V_peak_mV"]
            level = vp - f * (vp - s["V_min_mV"])
            if v0 >= level and v1 < level:
                tr = tk + dt * (v0 - level) / (v0 - v1)
                ref = (s["t_dVdt_max_ms"] if apd_from == "dvdt_max" else
                       s["t_act_ms"] if apd_from == "threshold" else float(apd_from))
                s["APD_ms"] = apd = tr - ref
                phase = False
                if s["t_act_ms"] >= t_start_ms:
                    s["n_APD"] += 1.0
                    n = s["n_APD"]
                    s["APD_mean_ms"] = apd if n == 1.0 else s["APD_mean_ms"] + (apd - s["APD_mean_ms"]) / n
                beats[-1].update(APD_ms=apd, t_repol_ms=tr)
    return s, beats


def _beat(s):
    return {k: s[k] for k in ("t_act_ms", "dVdt_max", "t_dVdt_max_ms", "V_min_mV", "V_peak_mV", "CL_ms")}


def beats(t_ms, v_mV, threshold_mV=-20.0, repol_fraction=0.9, apd_from="threshold", t_start_ms=0.0,
          dvdt=None, v_rest="min"):
    """Every beat of the trace (see the module doc), in time order: dicts
    with t_act_ms (ms), dVdt_max (mV/ms), t_dVdt_max_ms, V_min_mV, V_peak_mV
    (mV), CL_ms (ms since the previous activation, NaN for the first),
    APD_ms and t_repol_ms (ms; NaN while the beat has not repolarised, or
    when a new upstroke came first). threshold_mV, repol_fraction,
    apd_from and t_start_ms are the apd module's parameters; dvdt, v_rest
    the two variants of the module doc."""
    return _apd_run(t_ms, v_mV, threshold_mV, repol_fraction, apd_from, t_start_ms, dvdt, v_rest)[1]


def apd_states(t_ms, v_mV, threshold_mV=-20.0, repol_fraction=0.9, apd_from="threshold", t_start_ms=0.0,
               dvdt=None, v_rest="min"):
    """What the apd module writes under /analysis/apd for one cell at the
    end of the trace: count, t_act_ms, APD_ms, APD_mean_ms, n_APD, dVdt_max,
    t_dVdt_max_ms, V_peak_mV, V_min_mV, CL_ms, CL_mean_ms (units as in
    beats(); count and n_APD as floats, like the module's)."""
    return _apd_run(t_ms, v_mV, threshold_mV, repol_fraction, apd_from, t_start_ms, dvdt, v_rest)[0]


def apd(t_ms, v_mV, repol_fraction=0.9, **kw):
    """APD (ms) of the last repolarised beat of the trace (NaN if none):
    apd_states(...)["APD_ms"]; keyword arguments as there."""
    return apd_states(t_ms, v_mV, repol_fraction=repol_fraction, **kw)["APD_ms"]


def activation_times(t_ms, v_mV, threshold_mV=-20.0):
    """Times (ms) of every upward crossing of threshold_mV, interpolated
    like the activation and apd modules (one per beat)."""
    return np.array([b["t_act_ms"] for b in beats(t_ms, v_mV, threshold_mV)], float)


def beat_table(t_ms, v_mV, dvdt, apd_percent=(50, 90)):
    """The biomarkers of one beat that starts at its stimulus onset, by the
    single-cell tables' rule (beats() with v_rest="first", dvdt given,
    apd_from="dvdt_max"): V_rest (V at the onset, mV), V_max (peak, mV),
    dVdt (largest right-hand-side dV/dt, mV/ms), t_dVdt_ms (the start of
    that step, ms), and APD<x> for every x of apd_percent (ms, from the
    time of dV/dt max to V_max - x% (V_max - V_rest)); NaN where the beat
    does not reach it. dvdt: the ionic module's "dVdt" state recorded by
    the probe at every sample of t_ms."""
    out = {}
    for x in apd_percent:
        b = beats(t_ms, v_mV, repol_fraction=x / 100.0, apd_from="dvdt_max", dvdt=dvdt, v_rest="first")
        b = b[0] if b else dict(V_min_mV=float(np.asarray(v_mV)[0]), V_peak_mV=NAN, dVdt_max=NAN,
                                t_dVdt_max_ms=NAN, APD_ms=NAN)
        out.update(V_rest=b["V_min_mV"], V_max=b["V_peak_mV"], dVdt=b["dVdt_max"], t_dVdt_ms=b["t_dVdt_max_ms"])
        out["APD%d" % x] = b["APD_ms"]
    return out


def probe_beat(path, probe="cell", apd_percent=(50, 90)):
    """beat_table() of a single-cell output file whose probe (default
    "cell") records Vm, Cai and ionic/dVdt at every step, plus the traces
    (time_ms, Vm, Cai in mM, dVdt_trace, and SL, F_active,
    cell_length_target, I_sac, Nai when recorded) and Ca_peak, Ca_dia (uM);
    with a myofilament (F_active recorded) also F_peak (normalised active
    force), SL_rest, SL_min (um), short (shortening (L(0) - min L) / L(0) in
    %, L = cell_length_target) and I_sac_rest (pA)."""
    from .io import open_h5
    with open_h5(path) as f:
        g = f["probes/" + probe]
        b = {k: g[k][()] for k in ("time_ms", "Vm", "Cai")}
        b["dVdt_trace"] = g["ionic/dVdt"][()]
        for k in ("SL", "F_active", "cell_length_target", "I_sac", "ionic/Nai"):
            if k in g:
                b[k.split("/")[-1]] = g[k][()]
    b.update(beat_table(b["time_ms"], b["Vm"], b["dVdt_trace"], apd_percent))
    b.update(Ca_peak=b["Cai"].max() * 1e3, Ca_dia=b["Cai"].min() * 1e3)
    if "F_active" in b:
        L = b["cell_length_target"]
        b.update(F_peak=b["F_active"].max(), SL_rest=b["SL"][0], SL_min=b["SL"].min(),
                 short=100.0 * (L[0] - L.min()) / L[0], I_sac_rest=b["I_sac"][0])
    return b
