#!/usr/bin/env bash
# run_em_bench.sh — benchmark (not a test; docs/performance.md, "rice2008,
# cell_strain and sac throughput"): ns per cell-step
# of rice2008, cell_strain and sac for 100,000 cells at dt = 0.02 ms, 1 and
# 2 threads, next to the ionic model of the same cell (colman2013).
#
#   bench/run_em_bench.sh [--repeats R] [--wait-idle S] [--quick] [--no-build]
#
#   --repeats R    timed runs per pipeline and thread count (default 3;
#                  the best is used)
#   --wait-idle S  before each run wait up to S s for >= 95 % idle CPUs
#   --quick        smoke run (ctest em_bench_quick; not for the record):
#                  0.2 ms of simulated time, 1 repeat; ~15 s
#   --no-build     do not run cmake --build (use the binaries as built)
#
# A module cannot be timed alone through cardem, so each cost is the
# difference of two whole runs (bench/pipelines/em_*.yaml, 250 steps of
# 0.02 ms): rice2008 = em_drv_rice - em_drv, where em_drv is the test
# module test_writer (an exact exponential membrane that writes Vm and
# Cai, a few ns per cell), cell_strain = em_drv_rice_strain - em_drv_rice,
# sac = em_drv_rice_strain_sac - em_drv_rice_strain. colman2013 is timed
# alone (em_colman, a 2 nA / 2 ms stimulus at 1 ms as in crn_100k) and the
# whole M cell as em_full. Each run's ns / cell-step is the whole cycle's
# wall time (cardem's summary, start-up excluded) / (steps x cells).
# Machine helpers are shared with run_crn_bench.sh (bench_lib.sh,
# bench_report.py). Results: Markdown on stdout and in
# <build>/bench/em_bench.md; logs in <build>/bench/em_bench_logs/.
set -euo pipefail

REPEATS=3
WAIT_IDLE=0
QUICK=0
BUILD_IT=1
while [ $# -gt 0 ]; do
    case "$1" in
    --repeats) REPEATS=$2; shift 2 ;;
    --wait-idle) WAIT_IDLE=$2; shift 2 ;;
    --quick) QUICK=1; shift ;;
    --no-build) BUILD_IT=0; shift ;;
    -h | --help) sed -n '2,/^set -euo/p' "$0" | sed '$d'; exit 0 ;;
    *) echo "run_em_bench.sh: unknown option '$1' (try --help)" >&2; exit 2 ;;
    esac
done

SRC=$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)
BUILD=${CARDEM_BUILD:-$SRC/build}
PY=/usr/bin/python3
if [ "$BUILD_IT" = 1 ]; then
    [ -f "$BUILD/CMakeCache.txt" ] || cmake -S "$SRC" -B "$BUILD" >&2
    cmake --build "$BUILD" --target cardem colman2013 rice2008 sac cell_strain testmod_test_writer -j2 >&2
fi
LOGS=$BUILD/bench/em_bench_logs
mkdir -p "$LOGS"
rm -f "$LOGS"/*.log "$LOGS"/*.txt
# shellcheck source=bench/bench_lib.sh
. "$SRC/bench/bench_lib.sh"
bench_machine_info "$LOGS/machine.txt" \
    "module_src_sha=$(cat "$SRC"/modules/myofilament/*.[ch] "$SRC"/modules/sac/*.c "$SRC"/modules/dem/*.c \
        "$SRC"/modules/ionic/*.[ch] | sha256sum | cut -c1-12)"
echo "idle_before=$(wait_idle)" >>"$LOGS/machine.txt"
SETS=()
if [ "$QUICK" = 1 ]; then
    SETS=(--set time.duration_ms=0.2)
    REPEATS=1
fi

PIPES=(em_drv em_drv_rice em_drv_rice_strain em_drv_rice_strain_sac em_colman em_full)
for T in 1 2; do
    for r in $(seq 1 "$REPEATS"); do
        # Interleaved (every pipeline once per repeat), so that a busy
        # moment of the machine spoils one repeat of each, not one pipeline.
        for p in "${PIPES[@]}"; do
            echo "run_em_bench: $p --threads $T (run $r of $REPEATS; CPUs $(wait_idle) % idle)..." >&2
            bench_timed_run "$LOGS/${p}_t${T}_r${r}.log" run "$SRC/bench/pipelines/$p.yaml" --threads "$T" \
                --quiet --module-path "$BUILD/tests/modules" "${SETS[@]}"
        done
    done
done
echo "idle_after=$(idle_pct)" >>"$LOGS/machine.txt"

OUT=$BUILD/bench/em_bench.md
$PY - "$LOGS" "$SRC/bench" "$QUICK" "$REPEATS" <<'PYEOF' | tee "$OUT"
import glob, os, sys
sys.path.insert(0, sys.argv[2])
from bench_report import kv, cardem

logs, quick, repeats = sys.argv[1], sys.argv[3] == "1", int(sys.argv[4])
m = kv(os.path.join(logs, "machine.txt"))
PIPES = ["em_drv", "em_drv_rice", "em_drv_rice_strain", "em_drv_rice_strain_sac", "em_colman", "em_full"]
runs = {(p, T): [cardem(f) for f in sorted(glob.glob(os.path.join(logs, f"{p}_t{T}_r*.log")))]
        for p in PIPES for T in (1, 2)}
best = {k: min(1e9 / r["rate"] for r in v) for k, v in runs.items()}  # ns / cell-step
P = print
P("## rice2008, cell_strain and sac throughput: run of " + m["date"] +
  (" (QUICK SMOKE RUN, not for the record)" if quick else ""))
P()
P(f"Machine: {m['model']}, {m['cpus']} CPUs, {m['mhz']} MHz nominal; Linux {m['kernel']}, gcc {m['gcc']} "
  f"{m['cflags']}; source {m['git']}, module sources sha256 {m['module_src_sha']}. CPU idle before: "
  f"{m.get('idle_before', '?')} %, after: {m.get('idle_after', '?')} %.")
r = runs["em_drv", 1][0]
P()
P(f"Workload: {r['cells']} cells, {r['steps']} steps of 0.02 ms; best of {repeats} run(s) per pipeline and "
  "thread count. Module cost = difference of two pipelines' ns per cell-step.")
P()
P("| what | pipelines | 1 thread ns / cell-step | 2 threads ns / cell-step | speed-up |")
P("|---|---|---:|---:|---:|")
rows = [("driver (test_writer) alone", "em_drv", None),
        ("rice2008", "em_drv_rice", "em_drv"),
        ("cell_strain", "em_drv_rice_strain", "em_drv_rice"),
        ("sac", "em_drv_rice_strain_sac", "em_drv_rice_strain"),
        ("colman2013 alone", "em_colman", None),
        ("whole M cell (colman2013 + sac + rice2008 + cell_strain)", "em_full", None)]
for name, a, b in rows:
    v = [best[a, T] - (best[b, T] if b else 0.0) for T in (1, 2)]
    P(f"| {name} | {a}{' - ' + b if b else ''} | {v[0]:.1f} | {v[1]:.1f} | "
      f"{v[0] / v[1] if v[1] > 0 else float('nan'):.2f} |")
rice = [best["em_drv_rice", T] - best["em_drv", T] for T in (1, 2)]
ion = [best["em_colman", T] for T in (1, 2)]
P()
P("rice2008 / colman2013 per cell-step: %.2f (1 thread), %.2f (2 threads)." %
  (rice[0] / ion[0], rice[1] / ion[1]))
P()
P("All runs (ns / cell-step; CPU use = (user + sys) / (wall x threads), below ~0.95: shared CPUs):")
P()
P("| pipeline | threads | runs: ns / cell-step (CPU use) |")
P("|---|---:|---|")
for p in PIPES:
    for T in (1, 2):
        P(f"| {p} | {T} | " + ", ".join(f"{1e9 / x['rate']:.1f} ({x['cpu_use']:.2f})" for x in runs[p, T]) + " |")
PYEOF
