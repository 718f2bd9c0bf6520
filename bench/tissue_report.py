"""tissue_report.py — the Python side of bench/run_tissue_bench.sh.

    tissue_report.py meta FILE.h5        per-module step time from /meta/modules (key=value lines)
    tissue_report.py compare A.h5 B.h5   /fields/* and /analysis/* bit for bit (exit 1 if they differ)
    tissue_report.py report LOGS_DIR     the Markdown report from the benchmark's logs

Bytes per cell-step (STREAM counting, bytes the code names, each element
once per step; derivation in run_tissue_bench.sh's header):
colman2013 392, gap_junction 28 + 4 k (k the mean degree), activation 32.
"""
import glob
import os
import re
import statistics
import sys

# bench_report sits beside this script: Python puts a script's directory first on sys.path
from bench_report import cardem, kv

B_IONIC = 392          # colman2013: 21 states r+w 336, I_stim/I_gap/I_sac 24, Vm/Cai/dVdt 24, cells[k] 8
B_ACT = 32             # activation: cells[k] 8, Vm 8, V_prev r+w 16
T_STEPS_SCENE = 200000  # E.yaml: 4000 ms at 0.02 ms
SNAP_EVERY_MS_SCENE = 1.0


def b_gap(k):
    """gap_junction: cells[i] 8, offsets 4, V[c] 8, I_gap 8, k neighbour indices of 4 B."""
    return 28 + 4 * k


def meta(path):
    import h5py
    with h5py.File(path, "r") as f:
        g = f["/meta/modules"]
        for name in g:
            a = g[name].attrs
            print(f"module.{name}.ns_per_cell_step={float(a['ns_per_cell_step'])!r}")
            print(f"module.{name}.step_wall_s={float(a['step_wall_s'])!r}")
            print(f"module.{name}.n_cells={int(a['n_cells'])}")


def compare(pa, pb):
    import h5py
    import numpy as np
    ok = True
    with h5py.File(pa, "r") as fa, h5py.File(pb, "r") as fb:
        names = []
        for top in ("fields", "analysis"):
            if top in fa:
                fa[top].visititems(lambda n, o, top=top: names.append(f"/{top}/{n}")
                                   if isinstance(o, h5py.Dataset) else None)
        if "/fields/Vm" not in names:
            print("compare: /fields/Vm missing in", pa)
            ok = False
        for n in names:
            a = fa[n][()]
            if n not in fb:
                print(f"dataset={n} identical=0 (missing in {pb})")
                ok = False
                continue
            b = fb[n][()]
            same = a.shape == b.shape and a.dtype == b.dtype and a.tobytes() == b.tobytes()
            ok &= same
            diff = ""
            if not same and a.shape == b.shape:
                d = np.abs(a.astype(float) - b.astype(float))
                diff = f" max_abs_diff={np.nanmax(d):.3g} n_diff={int(np.count_nonzero(a != b))}"
            print(f"dataset={n} identical={int(same)} shape={'x'.join(map(str, a.shape))} dtype={a.dtype}{diff}")
            if n == "/fields/Vm":
                act = float(np.mean(a[-1] > -20.0)) if a.ndim == 2 else float("nan")
                print(f"vm_final_fraction_above_-20mV={act:.3f}")
    print(f"all_identical={int(ok)}")
    return 0 if ok else 1


def run_log(path):
    r = cardem(path)
    d = kv(path)
    pt = re.search(r"process_times real=([0-9.]+) user=([0-9.]+) sys=([0-9.]+)", open(path).read())
    r["user"], r["sys"] = float(pt.group(2)), float(pt.group(3))
    r["rss_kb"] = int(d["max_rss_kb"])
    r["idle"] = int(d.get("idle_before_run", -1))
    r["loadavg"] = d.get("loadavg", "?")
    r["modules"] = {}
    for k, v in d.items():
        m = re.match(r"module\.(.+)\.(ns_per_cell_step|step_wall_s|n_cells)$", k)
        if m:
            r["modules"].setdefault(m.group(1), {})[m.group(2)] = float(v)
    if "h5_bytes" in d:
        r["h5_bytes"] = int(d["h5_bytes"])
    return r


def cpu_ns(r, setup_cpu):
    """CPU time per cell-step (all threads summed), setup's CPU time removed."""
    return 1e9 * (r["user"] + r["sys"] - setup_cpu) / (r["steps"] * r["cells"])


def med(xs):
    return statistics.median(xs)


def report(logs):
    m = kv(os.path.join(logs, "machine.txt"))
    quick = m.get("quick") == "1"
    P = print
    # membw
    bw = {}
    for line in open(os.path.join(logs, "membw_dram.log")):
        if line.startswith("membw:"):
            f = dict(x.split("=") for x in line.split()[1:])
            bw[(f["kernel"], int(f["threads"]))] = (float(f["best_GBps"]), float(f["mean_GBps"]), float(f["array_MiB"]))
    # setup
    checks = []
    deg = n_bonds = None
    for p in sorted(glob.glob(os.path.join(logs, "check_r*.log"))):
        s = open(p).read()
        d = kv(p)
        pt = re.search(r"process_times real=([0-9.]+) user=([0-9.]+) sys=([0-9.]+)", s)
        checks.append(dict(wall=float(pt.group(1)), user=float(pt.group(2)), sys=float(pt.group(3)),
                           rss_kb=int(d["max_rss_kb"]), idle=int(d.get("idle_before_run", -1))))
        mm = re.search(r"neighbours \(bonding rule\): mean ([0-9.]+)", s)
        if mm:
            deg = float(mm.group(1))
        mb = re.search(r"(\d+) bonds", s)
        if mb:
            n_bonds = int(mb.group(1))
    k = deg if deg else 5.648
    B_GAP = b_gap(k)
    B_ALL = B_IONIC + B_GAP + B_ACT

    runs = {}
    for p in sorted(glob.glob(os.path.join(logs, "run_*x*_t*_r*.log"))):
        mm = re.search(r"run_(\d+)x(\d+)_t(\d)_r(\d+)\.log$", p)
        nx, ny, T, r = (int(x) for x in mm.groups())
        runs.setdefault((nx, ny, T), []).append(run_log(p))
    snaps = [run_log(p) for p in sorted(glob.glob(os.path.join(logs, "snap_*x*_t1_r*.log")))]
    sizes = sorted({(nx, ny) for nx, ny, _ in runs}, key=lambda s: s[0] * s[1])
    full = sizes[-1]
    ns = {key: [1e9 / r["rate"] for r in rs] for key, rs in runs.items()}

    P("## Tissue benchmark (E.yaml, electrical only): run of " + m["date"] +
      (" (QUICK SMOKE RUN, not for the record)" if quick else ""))
    P()
    if quick:
        P("Quick: the largest size stands for the full one (setup, snapshots, projection), and the bandwidth is "
          "membw on 32 MiB arrays (cache-sized), not DRAM-sized: the bounds and projections are not the machine's.")
        P()
    P(f"Machine: {m['model']}, {m['cpus']} CPUs, L2 {int(m['LEVEL2_CACHE_SIZE'])//1024} KiB, "
      f"L3 {int(m['LEVEL3_CACHE_SIZE'])/1048576:.0f} MiB (as reported by the guest); Linux {m['kernel']}, "
      f"gcc {m['gcc']} {m['cflags']}; source {m['git']}, module sources sha256 {m.get('module_src_sha', '?')}, "
      f"E.yaml sha256 {m.get('pipeline_sha', '?')}; OMP_WAIT_POLICY {m.get('omp_wait_policy', '?')}.")
    allruns = [r for rs in runs.values() for r in rs] + snaps
    idles = [r["idle"] for r in allruns]
    P(f"Load: CPU idle {m.get('idle_before', '?')} % before, {m.get('idle_after', '?')} % after "
      f"(load average {m.get('loadavg_before', '?')} -> {m.get('loadavg_after', '?')}); idle just before "
      f"the {len(allruns)} timed runs: min {min(idles)} %, median {med(idles):g} %, max {max(idles)} %; "
      f"CPU use (user+sys)/(wall x threads) of the runs: "
      f"{min(r['cpu_use'] for r in allruns):.2f}-{max(r['cpu_use'] for r in allruns):.2f}.")
    steps = allruns[0]["steps"]
    P(f"Each timed run: {steps} steps of 0.02 ms ({allruns[0]['t_ms']:g} ms: S1 at 1 ms), "
      f"{m.get('repeats')} repeats per size and thread count, median reported and every run listed; ns / cell-step is "
      "cardem's stepping time (summary line, setup and file closing excluded) / (steps x cells).")
    P()
    # 1. throughput at full size, per module
    P(f"### Throughput at {full[0]} x {full[1]} = {full[0]*full[1]:,} cells")
    P()
    setup_cpu = med([c["user"] + c["sys"] for c in checks]) if checks else 0.0
    P("CPU ns / cell-step x threads = (user + sys of the process - user + sys of `cardem check`, "
      f"{setup_cpu:.2f} s) / (steps x cells): on 1 thread the cost the step would have on an idle core "
      "(time spent waiting for the CPU is not counted); on 2 threads it also counts OpenMP workers spinning "
      "at the barriers, so it is an upper bound of the work.")
    P()
    P("| threads | cell-steps/s | ns / cell-step | speed-up | runs, ns / cell-step | CPU use | "
      "CPU ns / cell-step x threads |")
    P("|---:|---:|---:|---:|---|---|---:|")
    for T in (1, 2):
        key = (*full, T)
        if key not in runs:
            continue
        rate = med([r["rate"] for r in runs[key]])
        sp = rate / med([r["rate"] for r in runs[(*full, 1)]])
        use = ", ".join(f"{r['cpu_use']:.2f}" for r in runs[key])
        P(f"| {T} | {rate:.3g} | {1e9/rate:.0f} | {sp:.2f} | {', '.join(f'{x:.0f}' for x in ns[key])} | {use} | "
          f"{med([cpu_ns(r, setup_cpu) for r in runs[key]]):.0f} |")
    P()
    P("Per module (median over the repeats of /meta/modules/<instance> ns_per_cell_step, step_wall_s; "
      "bytes per cell-step as counted in run_tissue_bench.sh):")
    P()
    mods = sorted(runs[(*full, 1)][0]["modules"])
    P("| module | bytes / cell-step | " + " | ".join(f"{T} thr ns / cell-step | {T} thr step s | {T} thr share"
                                               for T in (1, 2)) + " |")
    P("|---|---:|" + "---:|---:|---:|" * 2)
    Bm = {"ionic:colman2013": B_IONIC, "coupling:gap_junction": B_GAP, "analysis:activation": B_ACT,
          "mechanics:static_grid": 0}
    for mod in mods:
        cells = []
        for T in (1, 2):
            rs = runs.get((*full, T), [])
            if not rs:
                continue
            nsm = med([r["modules"][mod]["ns_per_cell_step"] for r in rs])
            ws = med([r["modules"][mod]["step_wall_s"] for r in rs])
            tot = med([sum(x["step_wall_s"] for x in r["modules"].values()) for r in rs])
            cells.append(f"{nsm:.3g} | {ws:.3g} | {100*ws/tot:.1f} %")
        P(f"| {mod} | {Bm.get(mod, 0):.0f} | " + " | ".join(cells) + " |")
    P()
    # 2. scaling
    P("### Cost against size")
    P()
    P("| cells | " + " | ".join(f"{T} thr ns / cell-step (runs)" for T in (1, 2)) +
      " | 1 thr ionic / coupling / activation ns | peak RSS MiB (1 thr) | peak RSS MiB (2 thr) |")
    P("|---:|---|---|---|---:|---:|")
    for sz in sizes:
        n = sz[0] * sz[1]
        cols = []
        for T in (1, 2):
            xs = ns.get((*sz, T), [])
            cols.append(f"{med(xs):.0f} ({', '.join(f'{x:.0f}' for x in xs)})" if xs else "-")
        r1 = runs[(*sz, 1)]
        split = " / ".join(f"{med([r['modules'][mm]['ns_per_cell_step'] for r in r1]):.0f}"
                           for mm in ("ionic:colman2013", "coupling:gap_junction", "analysis:activation"))
        rss = [med([r["rss_kb"] for r in runs[(*sz, T)]]) / 1024 for T in (1, 2) if (*sz, T) in runs]
        P(f"| {sz[0]} x {sz[1]} = {n:,} | " + " | ".join(cols) + f" | {split} | " +
          " | ".join(f"{x:.1f}" for x in rss) + " |")
    P()
    # 3. memory slope
    P("Bytes per cell from the peak RSS (1 thread, median over repeats), slope between sizes:")
    P()
    pts = [(sz[0] * sz[1], med([r["rss_kb"] for r in runs[(*sz, 1)]]) * 1024) for sz in sizes]
    for (n0, r0), (n1, r1) in zip(pts, pts[1:]):
        P(f"- {n0:,} -> {n1:,} cells: {(r1 - r0) / (n1 - n0):.0f} B per cell")
    if len(pts) >= 2:
        import numpy as np
        a, b = np.polyfit([p[0] for p in pts], [p[1] for p in pts], 1)
        P(f"- least squares over all sizes: {a:.0f} B per cell + {b/1048576:.1f} MiB fixed")
    P()
    # 4. setup
    if checks:
        w = [c["wall"] for c in checks]
        P(f"### Setup: `cardem check E.yaml` ({full[0]*full[1]:,} cells, {n_bonds or 0:,} bonds, mean degree {k:g})")
        P()
        P(f"Process wall {med(w):.2f} s median (runs {', '.join(f'{x:.2f}' for x in w)}; user "
          f"{med([c['user'] for c in checks]):.2f} s, sys {med([c['sys'] for c in checks]):.2f} s); peak RSS "
          f"{med([c['rss_kb'] for c in checks])/1024:.0f} MiB.")
        P()
    # snapshots (1 thread: wall and CPU time against the runs without)
    snap_cost = snap_cpu = None
    if snaps and (*full, 1) in runs:
        base = med([r["wall"] for r in runs[(*full, 1)]])
        base_cpu = med([r["user"] + r["sys"] for r in runs[(*full, 1)]])
        n_snap = snaps[0]["steps"] // 10
        ws = [r["wall"] for r in snaps]
        snap_cost = (med(ws) - base) / n_snap
        snap_cpu = (med([r["user"] + r["sys"] for r in snaps]) - base_cpu) / n_snap
        h5 = snaps[0].get("h5_bytes", 0)
        h5b = runs[(*full, 1)][0].get("h5_bytes", 0)
        P(f"### Snapshots: a Vm snapshot every 0.2 ms ({n_snap} in the window), 1 thread")
        P()
        P(f"Stepping wall {med(ws):.2f} s median (runs {', '.join(f'{x:.2f}' for x in ws)}) against {base:.2f} s "
          f"without: {1e3*snap_cost:.0f} ms per snapshot of {full[0]*full[1]:,} doubles "
          f"({full[0]*full[1]*8/1e6:.2f} MB); by process CPU time {1e3*snap_cpu:.0f} ms per snapshot. File "
          f"{h5/1e6:.1f} MB against {h5b/1e6:.1f} MB without, i.e. {(h5 - h5b)/(n_snap + 1)/1e6:.2f} MB per "
          "snapshot compressed (the file also holds the one at t = 0, outside the timed loop).")
        P()
    # 5. projection
    P("### Projection: the whole scene, 4000 ms at 0.02 ms (200,000 steps), 2 threads")
    P()
    n = full[0] * full[1]
    ns2 = med(ns[(*full, 2)]) if (*full, 2) in ns else float("nan")
    ns1 = med(ns[(*full, 1)])
    setup = med([c["wall"] for c in checks]) if checks else 0
    step_s = T_STEPS_SCENE * n * ns2 * 1e-9
    snap_s = (4000 / SNAP_EVERY_MS_SCENE) * max(snap_cost, snap_cpu) if snap_cost is not None else 0
    P(f"- stepping: 200,000 x {n:,} x {ns2:.0f} ns = {step_s:.0f} s = {step_s/3600:.2f} h "
      f"(1 thread: {T_STEPS_SCENE*n*ns1*1e-9/3600:.2f} h)")
    if snap_cost is not None:
        P(f"- Vm snapshots every 1 ms (4000, at the larger of the wall and CPU figures): {snap_s:.0f} s")
    P(f"- setup: {setup:.1f} s")
    P(f"- total: {(step_s + snap_s + setup)/3600:.2f} h on 2 threads")
    c1 = med([cpu_ns(r, setup_cpu) for r in runs[(*full, 1)]])
    P(f"- from the 1-thread CPU time instead ({c1:.0f} ns / cell-step, what an idle core would take), "
      f"with 2 threads scaling as the 100k-cell colman2013 benchmark's 1.92x: {c1/1.92:.0f} ns / cell-step, "
      f"{(T_STEPS_SCENE*n*c1/1.92e9 + snap_s + setup)/3600:.2f} h")
    P()
    if ("copy", 2) in bw:
        P("Bandwidth bound (membw copy, DRAM-sized arrays of "
          f"{bw[('copy', 1)][2]:.0f} MiB, best (mean) of the reps; STREAM counting):")
        P()
        P("| threads | copy GB/s | bytes / cell-step (ionic + coupling + activation) | bound ns / cell-step | "
          "measured ns / cell-step | ratio | bound for 200,000 steps |")
        P("|---:|---:|---:|---:|---:|---:|---:|")
        for T in (1, 2):
            g = bw[("copy", T)]
            bound = B_ALL / g[0]
            meas = med(ns[(*full, T)])
            P(f"| {T} | {g[0]:.1f} ({g[1]:.1f}) | {B_IONIC} + {B_GAP:.1f} + {B_ACT} = {B_ALL:.0f} | {bound:.1f} | "
              f"{meas:.0f} | {meas/bound:.0f} | {T_STEPS_SCENE*n*bound*1e-9/60:.1f} min |")
        P()
        gc = bw[("copy", 2)][0]
        gj = med([r["modules"]["coupling:gap_junction"]["ns_per_cell_step"] for r in runs[(*full, 2)]])
        P(f"gap_junction alone on 2 threads: {gj:.1f} ns against its own bound {B_GAP:.1f} B / {gc:.1f} GB/s = "
          f"{B_GAP/gc:.2f} ns (ratio {gj/(B_GAP/gc):.1f}).")
        P()
    cp = os.path.join(logs, "compare.txt")
    if os.path.exists(cp):
        lines = open(cp).read().split("\n")
        c1, c2 = (run_log(os.path.join(logs, f"compare_t{T}.log")) for T in (1, 2))
        P(f"### 1 against 2 threads, bit for bit (300 x 100, {m.get('compare_ms')} ms, Vm snapshot every 1 ms)")
        P()
        P("```")
        for line in lines:
            if line:
                P(line)
        P("```")
        P()
        P(f"(runs: 1 thread {1e9/c1['rate']:.0f} ns / cell-step, 2 threads {1e9/c2['rate']:.0f}; "
          f"all_identical=1 means every byte of each dataset is equal.)")


def main(argv):
    if len(argv) >= 3 and argv[1] == "meta":
        meta(argv[2])
        return 0
    if len(argv) >= 4 and argv[1] == "compare":
        return compare(argv[2], argv[3])
    if len(argv) >= 3 and argv[1] == "report":
        report(argv[2])
        return 0
    sys.exit(__doc__)


if __name__ == "__main__":
    sys.exit(main(sys.argv))
