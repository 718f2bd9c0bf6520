#!/usr/bin/python3
"""fibroblast_iv.py — current-voltage relations of fibroblast_maccannell2007
(MacCannell et al. 2007, Biophys J 92:4121), measured on the running module.

    studies/fibroblast_iv.py [--cardem build/bin/cardem] [--outdir out/fib/iv]
                             [--png docs/models/fibroblast_maccannell2007_iv.png]
                             [--table FILE.md] [--check] [--set KEY=VALUE ...]

Every number comes from `cardem run` of a one-cell pipeline with the
module's voltage clamp (`clamp: on`): V is held at V_clamp_mV from t = 0,
the gates r, s start at their steady state at V0, and the module writes
its currents (fields fb_I_Kv, fb_I_K1, fb_I_NaK, fb_I_bNa, fb_I_ion, pA/pF).

1. Steady-state I-V, -120..+40 mV: V0 = V_clamp (gates at steady state),
   the currents of the first step.
2. I_Kv step protocol: holding at -80 mV (V0), steps to -60..+40 mV for
   1000 ms, peak and end-of-step I_Kv.
3. Resting potential: the zero of the steady-state total current (clamp
   runs bracketing it, then linear interpolation on a 0.01 mV grid), and a
   free run from -70 mV for 60 s (about 9 time constants of s).

The script also evaluates the published equations itself (its own
transcription, below) and reports the largest difference to the module,
and compares the resting potential with the paper's -49.6 mV.

--check exits 1 when (a) any clamp current differs from the transcription
by more than 1e-9 pA/pF, (b) the two resting potentials differ by more than
0.01 mV, (c) the resting potential lies more than 1.5 mV from -49.6 mV, or
(d) I_K1 does not reverse within 0.05 mV of E_K. --set passes overrides to
every run (e.g. --set stages.ionic.I_NaK_max=0 makes (c) fail: the negative
control of the test).

It runs in about 7 s (full and --quick alike: --quick writes the table
and the figure into --outdir, default out/quick/fibroblast_iv, instead of
where --table and --png say).
"""
import argparse
import os
import subprocess
import sys

import h5py
import numpy as np

PAPER_REST_mV = -49.6  # MacCannell et al. 2007, the active fibroblast at rest
REST_MARGIN_mV = 1.5
CURRENTS = ["fb_I_Kv", "fb_I_K1", "fb_I_NaK", "fb_I_bNa", "fb_I_ion"]

# Defaults of the module (MacCannell et al. 2007; see
# docs/models/fibroblast_maccannell2007.md for where each comes from).
K = dict(g_Kv=0.25, g_K1=0.4822, I_NaK_max=2.002, K_mK=1.0, K_mNa=11.0, V_rev=-150.0, B=-200.0,
         g_bNa=0.0095, Ko=5.4, Ki=129.4349, Nao=140.0, Nai=8.5547, T_K=310.0)


def transcription(V, r=None, s=None, k=K):
    """The paper's currents (pA/pF) at V; gates at steady state unless given."""
    V = np.asarray(V, float)
    RTF = 8.314472 * k["T_K"] / 96.4853415
    EK = RTF * np.log(k["Ko"] / k["Ki"])
    ENa = RTF * np.log(k["Nao"] / k["Nai"])
    if r is None:
        r = 1 / (1 + np.exp(-(V + 20) / 11))
    if s is None:
        s = 1 / (1 + np.exp((V + 23) / 7))
    dK = V - EK
    I_Kv = k["g_Kv"] * r * s * dK
    a = 0.1 / (1 + np.exp(0.06 * (dK - 200)))
    b = (3 * np.exp(0.0002 * (dK + 100)) + np.exp(0.1 * (dK - 10))) / (1 + np.exp(-0.5 * dK))
    I_K1 = k["g_K1"] * a / (a + b) * dK
    n15 = k["Nai"] ** 1.5
    I_NaK = (k["I_NaK_max"] * k["Ko"] / (k["Ko"] + k["K_mK"]) * n15 / (n15 + k["K_mNa"] ** 1.5)
             * (V - k["V_rev"]) / (V - k["B"]))
    I_bNa = k["g_bNa"] * (V - ENa)
    return dict(fb_I_Kv=I_Kv, fb_I_K1=I_K1, fb_I_NaK=I_NaK, fb_I_bNa=I_bNa,
                fb_I_ion=I_Kv + I_K1 + I_NaK + I_bNa), EK, ENa


def pipeline(V0, clamp, V_clamp, duration_ms, dt_ms, every_ms, out):
    ion = f"{{module: fibroblast_maccannell2007, V0: {V0!r} mV"
    if clamp:
        ion += f", clamp: on, V_clamp_mV: {V_clamp!r} mV"
    ion += "}"
    return f"""description: fibroblast_iv.py run
tissue: {{layout: cells, count: 1}}
time: {{duration_ms: {duration_ms}, dt_ms: {dt_ms}}}
stages:
  ionic: {ion}
probes:
  - {{label: f, cell: 0, fields: [Vm, {', '.join(CURRENTS)}], states: all, every_ms: {every_ms}}}
output: {{file: {out}}}
"""


class Runner:
    def __init__(self, cardem, outdir, sets):
        self.cardem, self.outdir, self.sets, self.n = cardem, outdir, sets, 0
        os.makedirs(outdir, exist_ok=True)

    def run(self, V0, clamp=True, V_clamp=-80.0, duration_ms=0.1, dt_ms=0.1, every_ms=None):
        self.n += 1
        path = os.path.join(self.outdir, f"run{self.n}.yaml")
        out = os.path.join(self.outdir, f"run{self.n}.h5")
        with open(path, "w") as f:
            f.write(pipeline(V0, clamp, V_clamp, duration_ms, dt_ms, every_ms or dt_ms, out))
        cmd = [self.cardem, "run", path, "--quiet", "--threads", "1"]
        for s in self.sets:
            cmd += ["--set", s]
        r = subprocess.run(cmd, capture_output=True, text=True)
        if r.returncode:
            sys.exit(f"fibroblast_iv.py: cardem failed (exit {r.returncode}): {r.stderr.strip()}")
        with h5py.File(out) as h:
            g = h["probes/f"]
            d = {k: g[k][:] for k in ["time_ms", "Vm", *CURRENTS]}
            d["r"], d["s"] = g["ionic/r"][:], g["ionic/s"][:]
        os.remove(out)
        os.remove(path)
        return d


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--cardem", default="build/bin/cardem")
    ap.add_argument("--outdir", default="out/fib/iv")
    ap.add_argument("--png", default=None)
    ap.add_argument("--table", default=None)
    ap.add_argument("--check", action="store_true")
    ap.add_argument("--set", action="append", default=[], dest="sets")
    ap.add_argument("--quick", action="store_true", help="table and figure into --outdir (~7 s)")
    a = ap.parse_args()
    if a.quick:
        if a.outdir == ap.get_default("outdir"):
            a.outdir = "out/quick/fibroblast_iv"
        os.makedirs(a.outdir, exist_ok=True)
        a.table = os.path.join(a.outdir, "fibroblast_iv_table.md")
        a.png = os.path.join(a.outdir, "fibroblast_maccannell2007_iv.png")
    R = Runner(a.cardem, a.outdir, a.sets)
    for st in a.sets:  # parameter overrides reach the transcription too
        key, _, val = st.partition("=")
        if key.startswith("stages.ionic.") and key[len("stages.ionic."):] in K:
            K[key[len("stages.ionic."):]] = float(val.split()[0])

    # 1. steady-state I-V
    Vs = np.arange(-120.0, 40.0 + 1e-9, 5.0)
    ss = {k: [] for k in CURRENTS}
    gates = []
    for V in Vs:
        d = R.run(V0=V, V_clamp=V)
        for k in CURRENTS:
            ss[k].append(d[k][0])
        gates.append((d["r"][0], d["s"][0]))
    ss = {k: np.array(v) for k, v in ss.items()}
    # the module's first step moved the gates by Rush-Larsen from their
    # steady state, which is a fixed point: compare at the recorded gates
    g = np.array(gates)
    ref, EK, ENa = transcription(Vs, g[:, 0], g[:, 1])
    worst = max(float(np.max(np.abs(ss[k] - ref[k]))) for k in CURRENTS)

    # 2. I_Kv steps from -80 mV
    Vstep = np.arange(-60.0, 40.0 + 1e-9, 10.0)
    peak, end = [], []
    for V in Vstep:
        d = R.run(V0=-80.0, V_clamp=V, duration_ms=1000, dt_ms=0.1, every_ms=1.0)
        i = int(np.argmax(np.abs(d["fb_I_Kv"])))
        peak.append(d["fb_I_Kv"][i])
        end.append(d["fb_I_Kv"][-1])
    peak, end = np.array(peak), np.array(end)

    # 3. resting potential: zero of the steady-state total current
    I = ss["fb_I_ion"]
    j = int(np.where(np.diff(np.sign(I)) != 0)[0][0])
    fine = np.arange(Vs[j], Vs[j + 1] + 1e-9, 0.01)
    If = []
    for V in fine[:: max(1, len(fine) // 50)]:
        If.append((V, R.run(V0=V, V_clamp=V)["fb_I_ion"][0]))
    If = np.array(If)
    k = int(np.where(np.diff(np.sign(If[:, 1])) != 0)[0][0])
    (v0, i0), (v1, i1) = If[k], If[k + 1]
    rest_clamp = v0 - i0 * (v1 - v0) / (i1 - i0)
    free = R.run(V0=-70.0, clamp=False, duration_ms=60000, dt_ms=0.1, every_ms=100.0)
    rest_free = float(free["Vm"][-1])
    # I_K1 reversal
    iK1 = ss["fb_I_K1"]
    jk = int(np.where(np.diff(np.sign(iK1)) != 0)[0][0])
    rev_K1 = Vs[jk] - iK1[jk] * (Vs[jk + 1] - Vs[jk]) / (iK1[jk + 1] - iK1[jk])
    # linear interpolation of a curved I_K1 over 5 mV: refine with the clamp
    vk = np.arange(Vs[jk], Vs[jk + 1] + 1e-9, 0.5)
    ik = np.array([R.run(V0=V, V_clamp=V)["fb_I_K1"][0] for V in vk])
    m = int(np.where(np.diff(np.sign(ik)) != 0)[0][0])
    rev_K1 = vk[m] - ik[m] * (vk[m + 1] - vk[m]) / (ik[m + 1] - ik[m])

    lines = []
    lines.append(f"E_K = {EK:.3f} mV, E_Na = {ENa:.3f} mV (Nernst, T {K['T_K']} K)")
    lines.append(f"resting potential: clamp zero {rest_clamp:.3f} mV, free run 60 s {rest_free:.3f} mV, "
                 f"paper {PAPER_REST_mV} mV (difference {rest_free - PAPER_REST_mV:+.3f} mV, margin {REST_MARGIN_mV})")
    lines.append(f"I_K1 reverses at {rev_K1:.3f} mV (E_K {EK:.3f})")
    lines.append(f"module vs transcription of the equations: max |difference| {worst:.3g} pA/pF over "
                 f"{len(Vs)} potentials x {len(CURRENTS)} currents")
    print("\n".join(lines))

    tab = ["| V (mV) | I_Kv | I_K1 | I_NaK | I_b,Na | total (pA/pF) |", "|---:|---:|---:|---:|---:|---:|"]
    for n, V in enumerate(Vs):
        if V % 10 == 0:
            tab.append(f"| {V:.0f} | " + " | ".join(f"{ss[k][n]:.4f}" for k in CURRENTS) + " |")
    tab2 = ["| step to (mV) | peak I_Kv | I_Kv at 1000 ms (pA/pF) |", "|---:|---:|---:|"]
    for n, V in enumerate(Vstep):
        tab2.append(f"| {V:.0f} | {peak[n]:.4f} | {end[n]:.4f} |")
    text = ("Steady-state currents (gates at r_inf, s_inf), voltage clamp of the module:\n\n" + "\n".join(tab)
            + "\n\nI_Kv on steps from a -80 mV holding potential (1000 ms):\n\n" + "\n".join(tab2) + "\n\n"
            + "\n".join("- " + l for l in lines) + "\n")
    if a.table:
        with open(a.table, "w") as f:
            f.write(text)
    else:
        print(text)

    if a.png:
        from cardem.plot import plt, save  # matplotlib without a display (Agg)
        fig, ax = plt.subplots(1, 3, figsize=(15, 4.6))
        names = {"fb_I_Kv": "I_Kv", "fb_I_K1": "I_K1", "fb_I_NaK": "I_NaK", "fb_I_bNa": "I_b,Na", "fb_I_ion": "total"}
        Vd = np.linspace(-120, 40, 321)
        dense, _, _ = transcription(Vd)
        for kk in CURRENTS:
            l, = ax[0].plot(Vs, ss[kk], "o", ms=4, label=names[kk] + " (module)")
            ax[0].plot(Vd, dense[kk], "-", lw=1, color=l.get_color())
        ax[0].axhline(0, color="k", lw=0.5)
        ax[0].axvline(PAPER_REST_mV, color="grey", ls=":", lw=1)
        ax[0].set(xlabel="V (mV)", ylabel="current (pA/pF)", title="steady state (dots: module, lines: equations)",
                  ylim=(-3, 6))
        ax[0].legend(fontsize=7)
        sel = (Vs >= -70) & (Vs <= -30)
        ax[1].plot(Vs[sel], ss["fb_I_ion"][sel], "ko-", ms=4, label="total, module")
        for kk in CURRENTS[:-1]:
            ax[1].plot(Vs[sel], ss[kk][sel], "-", lw=1, label=names[kk])
        ax[1].axhline(0, color="k", lw=0.5)
        ax[1].axvline(PAPER_REST_mV, color="r", ls=":", label="paper rest -49.6 mV")
        ax[1].axvline(rest_free, color="b", ls="--", lw=1, label=f"module rest {rest_free:.2f} mV")
        ax[1].set(xlabel="V (mV)", ylabel="pA/pF", title="near rest")
        ax[1].legend(fontsize=7)
        ax[2].plot(Vstep, peak, "o-", label="peak")
        ax[2].plot(Vstep, end, "s--", label="at 1000 ms")
        ax[2].axhline(0, color="k", lw=0.5)
        ax[2].set(xlabel="step potential (mV)", ylabel="I_Kv (pA/pF)", title="I_Kv, steps from -80 mV")
        ax[2].legend(fontsize=8)
        fig.suptitle("fibroblast_maccannell2007 (MacCannell et al. 2007) on cardem: studies/fibroblast_iv.py")
        fig.tight_layout()
        save(fig, a.png, dpi=110)
        print(f"wrote {a.png}")

    if a.check:
        bad = []
        if not worst <= 1e-9:
            bad.append(f"module differs from the equations by {worst:.3g} pA/pF (> 1e-9)")
        if not abs(rest_clamp - rest_free) <= 0.01:
            bad.append(f"clamp zero {rest_clamp:.4f} and free rest {rest_free:.4f} mV differ by more than 0.01 mV")
        if not abs(rest_free - PAPER_REST_mV) <= REST_MARGIN_mV:
            bad.append(f"rest {rest_free:.3f} mV is more than {REST_MARGIN_mV} mV from the paper's {PAPER_REST_mV}")
        if not abs(rev_K1 - EK) <= 0.05:
            bad.append(f"I_K1 reverses at {rev_K1:.3f} mV, not at E_K {EK:.3f}")
        if bad:
            sys.exit("FAIL: " + "; ".join(bad))
        print("check: ok")


if __name__ == "__main__":
    main()
