"""dem_report.py — the Python side of bench/run_dem_bench.sh.

    dem_report.py compare A.h5 B.h5   /fields/x and /fields/y bit for bit (exit 1 if they differ)
    dem_report.py report LOGS_DIR     the Markdown report from the benchmark's logs (explicit,
                                      implicit, static_grid runs, LAMMPS)

The DEM kernel's own memory accounting (docs/models/dem.md): 40 B per bond
(explicit scheme, fused pass; 64 with the implicit one), 44 B per particle,
193 B per body. The dem module adds, resident, per cell:
L_cur, r_cur, d_ref (24 B), flag (1), the graph's offsets (4) and its
neighbour list (4 B per neighbour), and two fields the host allocates and
static_grid does not publish, fibre_strain and degree (16); per bond
broken_d (8 B, calloc: zero pages, not resident until a bond breaks).
"""
import glob
import os
import re
import statistics
import sys

# bench_report sits beside this script: Python puts a script's directory first on sys.path
from bench_report import kv
from tissue_report import run_log as tissue_run_log

B_BOND, B_PARTICLE, B_BODY = 40, 44, 193  # explicit, fused pass: rec (24 B per bond) stays zero pages
MODULE_PER_CELL = 24 + 1 + 4 + 16  # + 4 B per neighbour
SCENE_MS = 4000.0  # M.yaml's duration

MODULE_LINE = re.compile(r"cardem: (\S+:\S+): ([0-9.eE+-]+) s in step, ([0-9.eE+-]+) ns per cell-step")
IMPLICIT_LINE = re.compile(r"implicit: (\d+) steps, (\d+) Newton corrections \(([0-9.]+) per step, at most (\d+)\), "
                           r"(\d+) factorizations \(([0-9.eE+-]+) entries\), (\d+) PCG iterations; wall s: "
                           r"ordering ([0-9.eE+-]+), assemble ([0-9.eE+-]+), factor ([0-9.eE+-]+), solve ([0-9.eE+-]+), residual ([0-9.eE+-]+)")
DEM_LINE = re.compile(r"DEM: (\d+) clumps, (\d+) bonds;.*critical step ([0-9.eE+-]+) ms \((\w+), cell (\d+)\), (?:\w+ )?"
                      r"DEM step ([0-9.eE+-]+) ms, every (\d+) electrical step")
SCHEME = {"dem": "explicit", "imp": "implicit", "static": "static_grid"}


def med(xs):
    return statistics.median(xs) if xs else float("nan")


def compare(pa, pb):
    import h5py
    import numpy as np
    ok = True
    with h5py.File(pa, "r") as fa, h5py.File(pb, "r") as fb:
        t = fa["/fields/time_ms"][()]
        print(f"snapshots_ms={','.join(f'{x:g}' for x in t)}")
        for n in ("/fields/x", "/fields/y"):
            if n not in fa or n not in fb:
                print(f"dataset={n} identical=0 (missing)")
                ok = False
                continue
            a, b = fa[n][()], fb[n][()]
            same = a.shape == b.shape and a.dtype == b.dtype and a.tobytes() == b.tobytes()
            ok &= same
            diff = ""
            if not same and a.shape == b.shape:
                d = np.abs(a.astype(float) - b.astype(float))
                diff = f" max_abs_diff={np.nanmax(d):.3g} n_diff={int(np.count_nonzero(a != b))}"
            moved = float(np.max(np.abs(a[-1] - a[0]))) if a.ndim == 2 and len(a) > 1 else float("nan")
            print(f"dataset={n} identical={int(same)} shape={'x'.join(map(str, a.shape))} dtype={a.dtype} "
                  f"max_abs_change_from_t0_um={moved:.3g}{diff}")
    print(f"all_identical={int(ok)}")
    return 0 if ok else 1


def rss_stepping(path, wall):
    """Median VmRSS (kB) of the samples in the last `wall` s of sampling (the
    stepping; setup comes before it), and how many samples that was; none
    when the stepping lasted less than 3 sampling periods (0.6 s)."""
    try:
        pts = [tuple(float(x) for x in line.split()) for line in open(path) if len(line.split()) == 2]
    except FileNotFoundError:
        return float("nan"), 0
    if not pts or wall < 0.6:
        return float("nan"), 0
    t_end = pts[-1][0]
    inside = [kb for t, kb in pts if t >= t_end - wall]
    return (med(inside) if inside else float("nan")), len(inside)


def run_log(path):
    """tissue_report.run_log's summary, process times, peak RSS and idle %,
    with the per-module split from the --verbose lines, the DEM's info line
    and the RSS while stepping."""
    s = open(path).read()
    r = tissue_run_log(path)
    r["modules"] = {m.group(1): dict(step_s=float(m.group(2)), ns=float(m.group(3)))
                    for m in MODULE_LINE.finditer(s)}
    dm = DEM_LINE.search(s)
    if dm:
        r["dem"] = dict(clumps=int(dm.group(1)), bonds=int(dm.group(2)), crit_ms=float(dm.group(3)),
                        crit_kind=dm.group(4), h_ms=float(dm.group(6)), every=int(dm.group(7)))
    im = IMPLICIT_LINE.search(s)
    if im:
        r["implicit"] = dict(zip(("steps", "newton", "per_step", "max", "factorizations", "nnz", "pcg", "ordering_s", "assemble_s",
                                  "factor_s", "solve_s", "residual_s"),
                                 (float(x) for x in im.groups())))
    r["rss_step_kb"], r["rss_samples"] = rss_stepping(path + ".rss", r["wall"])
    return r


def check_log(path):
    s = open(path).read()
    d = kv(path)
    pt = re.search(r"process_times real=([0-9.]+) user=([0-9.]+) sys=([0-9.]+)", s)
    c = dict(wall=float(pt.group(1)), user=float(pt.group(2)), sys=float(pt.group(3)),
             rss_kb=int(d["max_rss_kb"]), idle=int(d.get("idle_before_run", -1)))
    mm = re.search(r"clumps: (\d+) particles per cell.*?, (\d+) particles; (\d+) bonds", s)
    if mm:
        c["ppc"], c["particles"], c["bonds"] = (int(x) for x in mm.groups())
    mm = re.search(r"ok \((\d+) cells", s)
    if mm:
        c["cells"] = int(mm.group(1))
    mm = re.search(r"neighbours \(bonding rule\): mean ([0-9.]+)", s)
    if mm:
        c["degree"] = float(mm.group(1))
    dm = DEM_LINE.search(s)
    if dm:
        c["dem_bonds"] = int(dm.group(2))
    return c


def lammps_runs(path):
    runs, net = [], None
    if not os.path.exists(path):
        return runs, net
    for line in open(path):
        if line.startswith("dem_vs_lammps: np="):
            f = dict(x.split("=", 1) for x in line.split()[1:])
            runs.append({k: (int(v) if k in ("np", "atoms", "bonds", "steps", "peak_rss_kib") else float(v))
                         for k, v in f.items()})
        elif line.startswith("network:"):
            net = line.strip()
    return runs, net


def fmt_list(xs, f="{:.2f}"):
    return ", ".join(f.format(x) for x in xs)


def mechanics(runs, nc, nb, dem):
    """The explicit and the implicit scheme side by side: ms of mechanics per
    wall second of the dem module's step, its ns per (electrical) cell-step,
    and the implicit scheme's own counts and times."""
    P = print
    if ("imp", 1) not in runs:
        return
    P("### Mechanics: explicit against implicit")
    P()
    P("Mechanics simulated = mechanics steps in the run (floor(electrical steps / every_steps)) x every_steps x dt; "
      "time = the mechanics:dem module's step time; ns per cell-step = that time / (electrical steps x cells). "
      "Explicit DEM steps replaced = the mechanics ms / the explicit DEM step: x bonds / time is the bond-steps/s "
      "the explicit kernel would need to keep up.")
    P()
    P("| scheme | threads | mechanics step ms | mechanics steps in the run | mechanics ms | dem step s (runs) | "
      "ms of mechanics / wall s | ns / cell-step | M.yaml's 4000 ms of mechanics at this rate | "
      "explicit bond-steps replaced / s |")
    P("|---|---:|---:|---:|---:|---|---:|---:|---:|---:|")
    rate = {}
    for kind in ("dem", "imp"):
        for T in (1, 2):
            rs = runs.get((kind, T))
            if not rs:
                continue
            r0 = rs[0]
            d = r0["dem"]
            dt = r0["t_ms"] / r0["steps"]
            n_mech = r0["steps"] // d["every"]
            mech_ms = n_mech * d["every"] * dt
            s = [r["modules"]["mechanics:dem"]["step_s"] for r in rs]
            rate[kind, T] = mech_ms / med(s)
            P(f"| {SCHEME[kind]} | {T} | {d['every'] * dt:g} ({round(d['every'] * dt / d['h_ms'])} DEM step(s) of "
              f"{d['h_ms']:.4g} ms) | {n_mech} | {mech_ms:g} | {med(s):.3g} ({fmt_list(s, '{:.3g}')}) | "
              f"{rate[kind, T]:.4g} | {1e9 * med(s) / (r0['steps'] * nc):.4g} | "
              f"{4000.0 / rate[kind, T] / 3600:.2f} h | {nb * rate[kind, T] / dem['h_ms']:.4g} |")
    P()
    P("implicit / explicit, ms of mechanics per wall second: " +
      ", ".join(f"{rate['imp', T] / rate['dem', T]:.3g} ({T} thread{'s' if T > 1 else ''})"
                for T in (1, 2) if ("imp", T) in rate and ("dem", T) in rate) + ".")
    P()
    P("Implicit scheme (cardem --verbose, the dem module's closing line; medians over the repeats): the factor is "
      "made on the first step and kept for refactor_every steps, so a short run carries a whole factorization; "
      "the last column leaves the factorizations out (the rate of the steps that reuse a factor).")
    P()
    P("| threads | steps | Newton corrections per step (most) | factorizations (entries) | ordering s | assemble s | "
      "factor s | solve s | residual s | rest of the step s | ms of mechanics / wall s without the ordering and "
      "factorizations |")
    P("|---:|---:|---|---|---:|---:|---:|---:|---:|---:|---:|")
    for T in (1, 2):
        rs = [r for r in runs.get(("imp", T), []) if "implicit" in r]
        if not rs:
            continue
        def q(k):
            return med([r["implicit"][k] for r in rs])
        s = med([r["modules"]["mechanics:dem"]["step_s"] for r in rs])
        r0 = rs[0]
        mech_ms = r0["steps"] // r0["dem"]["every"] * r0["dem"]["every"] * r0["t_ms"] / r0["steps"]
        fac = q("ordering_s") + q("factor_s")
        rest = s - q("assemble_s") - fac - q("solve_s") - q("residual_s")
        P(f"| {T} | {q('steps'):g} | {q('per_step'):.2f} ({q('max'):g}) | {q('factorizations'):g} "
          f"({q('nnz'):.3g}) | {q('ordering_s'):.3g} | {q('assemble_s'):.3g} | {q('factor_s'):.3g} | "
          f"{q('solve_s'):.3g} | {q('residual_s'):.3g} | {rest:.3g} | {mech_ms / (s - fac):.4g} |")
    P()


def report(logs):
    m = kv(os.path.join(logs, "machine.txt"))
    quick = m.get("quick") == "1"
    P = print
    checks = [check_log(p) for p in sorted(glob.glob(os.path.join(logs, "check_dem_r*.log")))]
    cstat = check_log(os.path.join(logs, "check_static.log"))
    runs = {}
    for p in sorted(glob.glob(os.path.join(logs, "run_*_t*_r*.log"))):
        mm = re.search(r"run_(dem|imp|static)_t(\d)_r(\d+)\.log$", p)
        runs.setdefault((mm.group(1), int(mm.group(2))), []).append(run_log(p))
    d1 = runs[("dem", 1)]
    dem = d1[0]["dem"]
    c0 = checks[0]
    nc, npart, nb = c0["cells"], c0["particles"], dem["bonds"]
    k_deg = c0.get("degree", 5.6)
    dt = d1[0]["t_ms"] / d1[0]["steps"]
    substeps = round(dt * dem["every"] / dem["h_ms"])
    steps = d1[0]["steps"]
    # the mechanics runs on the electrical steps that end on a multiple of
    # every_steps (modules/dem/dem.c, dem_step_op)
    dem_steps = steps // dem["every"] * substeps
    if dem_steps == 0:
        sys.exit(f"dem_report.py: the explicit runs' {steps} electrical steps hold no mechanics step (every_steps "
                 f"{dem['every']}): raise --steps")

    P(f"## DEM benchmark (M.yaml, electro-mechanical, mechanics dem): run of {m['date']}" +
      (" (QUICK SMOKE RUN, not for the record)" if quick else ""))
    P()
    P(f"Machine: {m['model']}, {m['cpus']} CPUs, L2 {int(m['LEVEL2_CACHE_SIZE'])//1024} KiB, "
      f"L3 {int(m['LEVEL3_CACHE_SIZE'])/1048576:.0f} MiB (as reported by the guest); Linux {m['kernel']}, "
      f"gcc {m['gcc']} {m['cflags']}; source {m['git']}, dem sources sha256 {m.get('module_src_sha', '?')}, "
      f"M.yaml sha256 {m.get('pipeline_sha', '?')}; OMP_WAIT_POLICY {m.get('omp_wait_policy', '?')}.")
    allruns = [r for rs in runs.values() for r in rs]
    idles = [r["idle"] for r in allruns] + [c["idle"] for c in checks + [cstat]]
    P(f"Load: CPU idle {m.get('idle_before', '?')} % before, {m.get('idle_after', '?')} % after "
      f"(load average {m.get('loadavg_before', '?')} -> {m.get('loadavg_after', '?')}); idle just before "
      f"the {len(idles)} timed cardem runs: min {min(idles)} %, median {med(idles):g} %, max {max(idles)} %"
      + (f", before LAMMPS {m['idle_before_lammps']} %" if "idle_before_lammps" in m else "") +
      f"; CPU use (user+sys)/(wall x threads) of the runs: "
      f"{min(r['cpu_use'] for r in allruns):.2f}-{max(r['cpu_use'] for r in allruns):.2f}.")
    P()
    P(f"Scene: {m['cells_x']} x {m['cells_y']} = {nc:,} cells, {npart:,} particles ({c0['ppc']} per cell), "
      f"{nb:,} bonds (mean cell degree {k_deg:g}); DEM step {dem['h_ms']:g} ms = dt {dt:g} ms x every_steps "
      f"{dem['every']} / substeps {substeps} (critical step {dem['crit_ms']:g} ms, {dem['crit_kind']}). "
      f"Each explicit run: {steps} electrical steps ({d1[0]['t_ms']:g} ms) = {dem_steps} DEM steps"
      + (f"; each implicit run (`{m.get('implicit_sets', '?')}`): {runs[('imp', 1)][0]['steps']} electrical steps "
         f"({runs[('imp', 1)][0]['t_ms']:g} ms)" if ("imp", 1) in runs else "; no implicit runs")
      + f"; {m.get('repeats')} repeat(s) per scheme and thread count (median reported, every run listed), x and y "
      "written at t = 0 and at the end; initial state " + m.get("initial_state", "?")
      + (f"; extra settings: `{m['user_sets']}`" if m.get("user_sets") else "") + ".")
    P()

    # ---- setup
    P("### Setup")
    P()
    P("| | process wall s | user s | sys s | peak RSS MiB |")
    P("|---|---|---:|---:|---:|")
    P(f"| `cardem check M.yaml` | {med([c['wall'] for c in checks]):.2f} ({fmt_list([c['wall'] for c in checks])}) | "
      f"{med([c['user'] for c in checks]):.2f} | {med([c['sys'] for c in checks]):.2f} | "
      f"{med([c['rss_kb'] for c in checks])/1024:.0f} |")
    P(f"| `cardem check` with static_grid | {cstat['wall']:.2f} | {cstat['user']:.2f} | {cstat['sys']:.2f} | "
      f"{cstat['rss_kb']/1024:.0f} |")
    for (kind, T), rs in sorted(runs.items()):
        su = [r["process_wall"] - r["wall"] for r in rs]
        P(f"| `cardem run`, {SCHEME[kind]}, {T} thread{'s' if T > 1 else ''}: process wall - stepping wall | "
          f"{med(su):.2f} ({fmt_list(su)}) | | | {med([r['rss_kb'] for r in rs])/1024:.0f} |")
    P()
    P("The run's setup figure also holds the HDF5 output's opening and closing and the two x, y snapshots.")
    P()

    # ---- throughput
    P("### Throughput of the whole run")
    P()
    P("| run | threads | stepping wall s (runs) | ms of tissue / s (stepping) | ms of tissue / s (process) | "
      "cell-steps/s | speed-up | CPU use | M.yaml's 4000 ms at this rate |")
    P("|---|---:|---|---:|---:|---:|---:|---|---:|")
    base = med([r["wall"] for r in d1])
    for (kind, T), rs in sorted(runs.items()):
        w = [r["wall"] for r in rs]
        rate = rs[0]["t_ms"] / med(w)
        h = SCENE_MS / rate / 3600
        P(f"| {SCHEME[kind]} | {T} | {med(w):.3g} ({fmt_list(w, '{:.3g}')}) | {rate:.4g} | "
          f"{rs[0]['t_ms'] / med([r['process_wall'] for r in rs]):.4g} | {med([r['rate'] for r in rs]):.3g} | "
          f"{f'{base / med(w):.2f}' if kind == 'dem' else '-'} | {fmt_list([r['cpu_use'] for r in rs])} | "
          f"{h:.1f} h |")
    P()
    P("Per module (cardem --verbose: wall s in its step calls over the run, ns per cell-step; median over repeats):")
    P()
    mods = list(d1[0]["modules"])
    keys = [("dem", 1), ("dem", 2), ("imp", 1), ("imp", 2), ("static", 1)]
    keys = [k for k in keys if k in runs]
    P("| module | " + " | ".join(f"{SCHEME[kind]} {T} thr: s / ns per cell-step / share" for kind, T in keys) + " |")
    P("|---|" + "---:|" * len(keys))
    for mod in mods + [x for x in runs.get(("static", 1), [{}])[0].get("modules", {}) if x not in mods]:
        cells = []
        for key in keys:
            rs = runs[key]
            if mod not in rs[0]["modules"]:
                cells.append("-")
                continue
            s = med([r["modules"][mod]["step_s"] for r in rs])
            tot = med([sum(x["step_s"] for x in r["modules"].values()) for r in rs])
            cells.append(f"{s:.3g} / {med([r['modules'][mod]['ns'] for r in rs]):.4g} / {100 * s / tot:.1f} %")
        P(f"| {mod} | " + " | ".join(cells) + " |")
    P()

    # ---- DEM
    P("### DEM module: bond-steps per second")
    P()
    P(f"Explicit scheme. bond-steps = {nb:,} bonds x {dem_steps} DEM steps (floor({steps} / every_steps {dem['every']}) x "
      f"substeps {substeps}); time = the mechanics:dem module's step time (it includes the per-step clump "
      "shape update from SL and the field writes, besides the kernel's dem_step).")
    P()
    P("| threads | dem step s (runs) | bond-steps/s | ns / bond-step | ns / particle-step | speed-up |")
    P("|---:|---|---:|---:|---:|---:|")
    bsps = {}
    for T in (1, 2):
        rs = runs.get(("dem", T))
        if not rs:
            continue
        s = [r["modules"]["mechanics:dem"]["step_s"] for r in rs]
        bsps[T] = nb * dem_steps / med(s)
        P(f"| {T} | {med(s):.3g} ({fmt_list(s, '{:.3g}')}) | {bsps[T]:.4g} | {1e9 / bsps[T]:.2f} | "
          f"{1e9 * med(s) / (npart * dem_steps):.2f} | {bsps[T] / bsps[1]:.2f} |")
    P()

    # ---- explicit against implicit
    mechanics(runs, nc, nb, dem)

    # ---- memory
    P("### Memory: dem against static_grid")
    P()
    P("Peak RSS (/usr/bin/time %M) and RSS while stepping (median of /proc VmRSS samples, every 0.2 s, in the "
      "last stepping-wall seconds of the process; n/a when the stepping lasted under 0.6 s):")
    P()
    P("| run | peak RSS MiB | RSS while stepping MiB (samples) |")
    P("|---|---:|---:|")

    def rss_step(rs):
        xs = [r["rss_step_kb"] for r in rs if r["rss_samples"]]
        return med(xs) if xs else float("nan"), sum(r["rss_samples"] for r in rs)
    rows = {}
    for key in keys:
        rs = runs[key]
        pk = med([r["rss_kb"] for r in rs])
        st, ns_ = rss_step(rs)
        rows[key] = (pk, st)
        P(f"| run, {SCHEME[key[0]]}, {key[1]} thr | {pk/1024:.1f} | " + (f"{st/1024:.1f} ({ns_})" if ns_ else "n/a") + " |")
    P(f"| check, dem | {med([c['rss_kb'] for c in checks])/1024:.1f} | |")
    P(f"| check, static_grid | {cstat['rss_kb']/1024:.1f} | |")
    P()
    kern = B_BOND * nb + B_PARTICLE * npart + B_BODY * nc
    modb = (MODULE_PER_CELL + 4 * k_deg) * nc
    P(f"Expected resident difference: the kernel's own accounting {B_BOND} x {nb:,} bonds + {B_PARTICLE} x "
      f"{npart:,} particles + {B_BODY} x {nc:,} bodies = {kern/1e6:.1f} MB ({kern/1048576:.1f} MiB, "
      f"{kern/nc:.0f} B per cell), and the dem module's own arrays, {MODULE_PER_CELL} + 4 x {k_deg:g} B per cell "
      f"= {modb/1e6:.1f} MB (L_cur, r_cur, d_ref, flag, the graph, the fields fibre_strain and degree; broken_d, "
      f"8 B per bond, stays zero pages while no bond breaks): {(kern + modb)/1e6:.1f} MB in all.")
    P()
    P("| difference dem (explicit) - static_grid, 1 thread | MB | B per cell | B per bond (all of it) | "
      f"B per bond beyond {B_PARTICLE} B/particle + {B_BODY} B/body + module | measured - expected MB |")
    P("|---|---:|---:|---:|---:|---:|")
    diffs = {}
    if ("static", 1) in rows:
        st_static = rows[("static", 1)][1]
        if st_static != st_static:  # too short to sample: no DEM transients there, its peak is its level
            st_static = rows[("static", 1)][0]
        for i, what, other in ((0, "peak RSS", rows[("static", 1)][0]), (1, "RSS while stepping", st_static)):
            dd = (rows[("dem", 1)][i] - other) * 1024
            if dd != dd:
                P(f"| {what} | n/a | | | | |")
                continue
            diffs[what] = dd
            P(f"| {what} | {dd/1e6:.1f} | {dd/nc:.0f} | {dd/nb:.1f} | "
              f"{(dd - B_PARTICLE * npart - B_BODY * nc - modb)/nb:.1f} | {(dd - kern - modb)/1e6:+.1f} |")
        if rows[("static", 1)][1] != rows[("static", 1)][1]:
            P()
            P("(The static_grid run stepped too briefly to be sampled; its peak stands for its stepping level.)")
    P()
    pk1, st1 = rows[("dem", 1)]
    trans = 8 * nb + (8 + 32 + 4) * nc
    P("Peak - stepping RSS of the dem run: " + (f"{(pk1 - st1) * 1024 / 1e6:+.1f} MB" if st1 == st1 else "n/a") +
      f". Setup transients of the dem module and kernel, freed before the first step: the graph build's "
      f"list (8 B per bond) and counts (8 B per cell), the critical-step sums (32 B per cell), the CSR "
      f"fill (4 B per cell): {trans/1e6:.1f} MB here. Allocated but never written, hence not resident: the "
      f"kernel's power-of-two capacities ({1 << max(nb - 1, 1).bit_length():,} bonds for {nb:,}), the "
      "graph's worst-case 8 B per bond (4 B per neighbour written), broken_d. What the kernel's accounting "
      "leaves out is the dem module's own per-cell arrays above (the tissue's particles and bond list belong to "
      "the core and are in both runs); anything beyond is no live array of the kernel or the module: the "
      "allocator's page rounding, chunk headers and the free blocks it keeps, or a transient the peak caught.")
    P()

    # ---- bits
    for kind in ("dem", "imp"):
        cp = os.path.join(logs, f"compare_{kind}.txt")
        if not os.path.exists(cp):
            continue
        P(f"### 1 against 2 threads, bit for bit, {SCHEME[kind]} ({m['cells_x']} x {m['cells_y']}, "
          f"{runs[(kind, 1)][0]['steps']} steps, x and y in double at t = 0 and at the last step)")
        P()
        P("```")
        for line in open(cp).read().split("\n"):
            if line:
                P(line)
        P("```")
        P()

    # ---- LAMMPS
    lr, net = lammps_runs(os.path.join(logs, "lammps.txt"))
    if lr:
        ver = "?"
        logsd = os.path.join(logs, "lammps_logs")
        for p in sorted(glob.glob(os.path.join(logsd, "log.*.lammps"))):
            ver = open(p).readline().strip()
            break
        a0 = lr[0]
        P(f"### LAMMPS: harmonic-bond network with about as many bonds ({ver})")
        P()
        P(f"bench/dem_vs_lammps.py --lammps-only: {net[len('network: '):] if net else ''}; units lj, atom_style "
          "bond, bond_style harmonic, pair_style zero (no pair forces), fix nve + enforce2d, no dumps. "
          f"{a0['atoms']:,} atoms against the tissue's {npart:,} particles and {nc:,} bodies; "
          f"{a0['bonds']:,} bonds against {nb:,} ({100 * (a0['bonds'] / nb - 1):+.2f} %). "
          "bond-steps/s from the Loop time (the whole step: bonds, integration, communication) and from the "
          "Bond section alone (mean over ranks; the ranks run at the same time).")
        P()
        P("| ranks | loop s (runs) | bond-steps/s (loop) | ns / bond-step (loop) | Bond s (min/avg/max) | "
          "bond-steps/s (Bond) | read_data s | process wall s | memory per rank MB | peak RSS MiB (largest rank) |")
        P("|---:|---|---:|---:|---|---:|---:|---:|---:|---:|")
        lam = {}
        for npr in sorted({x["np"] for x in lr}):
            rs = [x for x in lr if x["np"] == npr]
            loop = med([x["loop_s"] for x in rs])
            bnd = med([x["bond_avg_s"] for x in rs])
            bs_loop, bs_bond = a0["bonds"] * a0["steps"] / loop, a0["bonds"] * a0["steps"] / bnd
            lam[npr] = (bs_loop, bs_bond, med([x["peak_rss_kib"] for x in rs]), med([x["mem_mb_rank_avg"] for x in rs]))
            P(f"| {npr} | {loop:.3g} ({fmt_list([x['loop_s'] for x in rs], '{:.3g}')}) | {bs_loop:.4g} | "
              f"{1e9 / bs_loop:.2f} | {med([x['bond_min_s'] for x in rs]):.3g} / {bnd:.3g} / "
              f"{med([x['bond_max_s'] for x in rs]):.3g} | {bs_bond:.4g} | {med([x['read_data_s'] for x in rs]):.2f} | "
              f"{med([x['wall_s'] for x in rs]):.2f} | {lam[npr][3]:.0f} | {lam[npr][2]/1024:.0f} |")
        P()
        P("Ratio cardem dem module / LAMMPS, bond-steps/s (T threads against T ranks; below 1: cardem is slower):")
        P()
        P("| threads = ranks | cardem dem bond-steps/s | LAMMPS (loop) | ratio to loop | LAMMPS (Bond) | "
          "ratio to Bond |")
        P("|---:|---:|---:|---:|---:|---:|")
        for T in sorted(set(bsps) & set(lam)):
            P(f"| {T} | {bsps[T]:.4g} | {lam[T][0]:.4g} | {bsps[T] / lam[T][0]:.3f} | {lam[T][1]:.4g} | "
              f"{bsps[T] / lam[T][1]:.3f} |")
        P()
        if 1 in lam:
            dd = diffs.get("RSS while stepping", diffs.get("peak RSS", float("nan")))
            P(f"Memory: LAMMPS on 1 rank, peak RSS of the whole process {lam[1][2] * 1024 / a0['bonds']:.0f} B per "
              f"bond ({lam[1][2] * 1024 / a0['atoms']:.0f} B per atom), its own accounting (\"Per MPI rank memory "
              f"allocation\") {lam[1][3] * 1e6 / a0['bonds']:.0f} B per bond; the DEM (dem - static_grid run, "
              f"bodies and particles included) {dd / nb:.0f} B per bond of the tissue, its kernel's accounting "
              f"{kern / nb:.0f} B.")
            P()
        P("The two do different work per bond: the kernel evaluates PFC's linear contact bond (contact point, "
          "normal and shear springs, two dashpots, forces and torques on two rigid 9-disc clumps, gathered per "
          "body in bond order for bit-identical results), LAMMPS one central harmonic force between two point "
          "atoms (newton_bond on: each bond once, force scattered to both atoms).")


def main(argv):
    if len(argv) >= 4 and argv[1] == "compare":
        return compare(argv[2], argv[3])
    if len(argv) >= 3 and argv[1] == "report":
        report(argv[2])
        return 0
    print(__doc__)
    return 2


if __name__ == "__main__":
    sys.exit(main(sys.argv))
