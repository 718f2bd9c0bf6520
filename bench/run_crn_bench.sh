#!/usr/bin/env bash
# run_crn_bench.sh — ionic throughput benchmark (not a test; docs/performance.md,
# "courtemanche1998 throughput" and "colman2013 throughput"): a CRN-family module
# stepping 100,000 independent cells at dt = 0.02 ms on 1 and 2 threads,
# against the memory-bandwidth bound measured on the same machine in the
# same run.
#
#   bench/run_crn_bench.sh [--model M] [--scheme S] [--rates direct|table]
#                          [--repeats R] [--quick] [--no-perf] [--no-beat]
#                          [--wait-idle S] [--no-build]
#
#   --model M    courtemanche1998 (default; bench/pipelines/crn_100k.yaml) or
#                colman2013 (bench/pipelines/colman_100k.yaml)
#   --scheme S   the module's `scheme` parameter (default: the module's own
#                default, rush_larsen for courtemanche1998, rl2 for colman2013)
#   --rates R    the module's `rates` parameter (default: the module's own,
#                direct for courtemanche1998, table for colman2013)
#   --repeats R  timed cardem runs per thread count (default 2; best is used)
#   --quick      smoke run (ctest crn_bench_quick; numbers not for the
#                record): 2 ms of simulated time, 1 repeat, no perf, no
#                whole beat, membw on 32 MiB arrays (2 reps) instead of the
#                DRAM-sized ones (6 GB, ~25 s), mathbench 1 rep; ~15 s
#   --no-perf    skip the perf profile
#   --no-beat    skip the whole-beat run (1,000 cells, 1000 ms, 1 thread)
#   --wait-idle S  before each timed step, wait up to S seconds (default 0)
#                for the CPUs to be >= 95 % idle; the machine has 2 cores and
#                anything else running spoils the numbers
#   --no-build   do not run cmake --build (use the binaries as built)
#
# Build directory: $CARDEM_BUILD, else <source>/build; configured if it has
# no CMakeCache.txt, then `cmake --build --target bench` (membw, mathbench,
# cardem, the ionic modules). Results: a Markdown report on stdout and in
# <build>/bench/<model>-<scheme>-<rates>_bench.md; raw logs in
# <build>/bench/<model>-<scheme>-<rates>_bench_logs/.
# All arithmetic is done by /usr/bin/python3 from the raw logs.
#
# Bytes per cell-step (from modules/ionic/crn_family_module.c,
# crn_family_step_range): per cell k it reads cells[k] (8 B, size_t), the 21 state
# doubles y[s][k] (168 B) and the fields I_stim[c], I_gap[c], I_sac[c]
# (24 B; the core allocates every declared field, so I_gap/I_sac are bound,
# zero-filled arrays, not NULL), and writes the 21 states back in place
# (168 B) and the fields Vm[c], Cai[c] (16 B): 200 B read + 184 B written =
# 384 B, counted as STREAM counts (bytes the code names). crn_step's serial
# NaN/range pass re-reads V[k] (8 B more, usually from cache), and the
# write-allocate of Vm/Cai lines adds 16 B of DRAM reads; neither is in 384.
# colman2013 also writes its diagnostic dVdt array (8 B): 392 B.
set -euo pipefail

REPEATS=2
MODEL=courtemanche1998
SCHEME=
RATES=
QUICK=0
PERF=1
BEAT=1
WAIT_IDLE=0
BUILD_IT=1
while [ $# -gt 0 ]; do
    case "$1" in
    --repeats) REPEATS=$2; shift 2 ;;
    --model) MODEL=$2; shift 2 ;;
    --scheme) SCHEME=$2; shift 2 ;;
    --rates) RATES=$2; shift 2 ;;
    --quick) QUICK=1; shift ;;
    --no-perf) PERF=0; shift ;;
    --no-beat) BEAT=0; shift ;;
    --wait-idle) WAIT_IDLE=$2; shift 2 ;;
    --no-build) BUILD_IT=0; shift ;;
    -h | --help) sed -n '2,/^set -euo/p' "$0" | sed '$d'; exit 0 ;;
    *) echo "run_crn_bench.sh: unknown option '$1' (try --help)" >&2; exit 2 ;;
    esac
done

SRC=$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)
BUILD=${CARDEM_BUILD:-$SRC/build}
PY=/usr/bin/python3
case "$MODEL" in
courtemanche1998) PIPE=$SRC/bench/pipelines/crn_100k.yaml; BYTES=384; STATE_B=168 ;;
colman2013) PIPE=$SRC/bench/pipelines/colman_100k.yaml; BYTES=392; STATE_B=176 ;;
*) echo "run_crn_bench.sh: unknown --model '$MODEL'" >&2; exit 2 ;;
esac
RATES_EFF=$RATES
[ -n "$RATES_EFF" ] || RATES_EFF=$([ "$MODEL" = colman2013 ] && echo table || echo direct)
# Per cell-step libm calls of the kernel (crn1998_model.c, counted by hand
# and checked against the call sites; docs/performance.md): exp (V >= -40
# mV, and below: the INa h/j branch adds 5), expm1, log per evaluation, and
# the 15 Rush-Larsen exp per stage (none for euler). rl2 evaluates twice.
# With the rate table the 12 voltage-only gates cost no libm call: left are
# IK1, IKr, INaK (2), INaCa, u_inf, v_inf (and CRN's g_Kur(V)) and 3 log.
case "$MODEL" in
courtemanche1998) EXP_EVAL=30; EXP_TABLE=8 ;;  # CRN Ito/IKur: 12 exp
colman2013) EXP_EVAL=26; EXP_TABLE=7 ;;        # Maleckar Ito/IKur: 8 exp
esac
EXPM1_EVAL=7
HJ_EXTRA=5
if [ "$RATES_EFF" = table ]; then EXP_EVAL=$EXP_TABLE; EXPM1_EVAL=0; HJ_EXTRA=0; fi
SCHEME_EFF=$SCHEME
[ -n "$SCHEME_EFF" ] || SCHEME_EFF=$([ "$MODEL" = colman2013 ] && echo rl2 || echo rush_larsen)
case "$SCHEME_EFF" in
rush_larsen) EVALS=1; RL_EXP=15 ;;
euler) EVALS=1; RL_EXP=0 ;;
rl2) EVALS=2; RL_EXP=30 ;;
*) echo "run_crn_bench.sh: unknown --scheme '$SCHEME_EFF'" >&2; exit 2 ;;
esac
CALLS="$((EVALS * EXP_EVAL + RL_EXP)) $((EVALS * (EXP_EVAL + HJ_EXTRA) + RL_EXP)) $((EVALS * EXPM1_EVAL)) $((EVALS * 3))"
N_CELLS=100000

if [ "$BUILD_IT" = 1 ]; then
    [ -f "$BUILD/CMakeCache.txt" ] || cmake -S "$SRC" -B "$BUILD" >&2
    cmake --build "$BUILD" --target bench -j2 >&2
fi

CARDEM=$BUILD/bin/cardem
MODULE=$BUILD/lib/cardem/modules/$MODEL.so
TAG=$MODEL-$SCHEME_EFF-$RATES_EFF
LOGS=$BUILD/bench/${TAG}_bench_logs
mkdir -p "$LOGS"
rm -f "$LOGS"/*.log "$LOGS"/*.txt "$LOGS"/*.time

NPROC=$(nproc)
MEMBW_REPS=10
MEMBW_DRAM=()   # membw's default: arrays of 4 x L3 each
MATH_REPS=7
SETS=(--set "stages.ionic.scheme=$SCHEME_EFF" --set "stages.ionic.rates=$RATES_EFF")
if [ "$QUICK" = 1 ]; then
    MEMBW_REPS=2
    MEMBW_DRAM=(--array-mib 32)
    MATH_REPS=1
    REPEATS=1
    PERF=0
    SETS+=(--set time.duration_ms=2)
fi

# ---- machine ---------------------------------------------------------------
# shellcheck source=bench/bench_lib.sh
. "$SRC/bench/bench_lib.sh"
bench_machine_info "$LOGS/machine.txt" \
    "module_src_sha=$(cat "$SRC"/modules/ionic/*.c "$SRC"/modules/ionic/*.h 2>/dev/null | sha256sum | cut -c1-12)"
echo "idle_before=$(wait_idle)" >>"$LOGS/machine.txt"

# ---- memory bandwidth -------------------------------------------------------
# DRAM: arrays of 4 x L3 each (membw's default). In-footprint: arrays sized
# so that copy's two arrays hold as many bytes as the benchmark's working
# set (states 168 B (176 with colman2013's dVdt) + 5 fields 40 B + index
# 8 B per cell = 216 (224) B per cell).
echo "run_crn_bench: membw (DRAM-sized arrays${MEMBW_DRAM:+; quick: ${MEMBW_DRAM[*]}})..." >&2
"$BUILD/bench/membw" --reps "$MEMBW_REPS" --threads 1,2 "${MEMBW_DRAM[@]}" >"$LOGS/membw_dram.log"
FOOT_B=$((STATE_B + 48))
FOOT_MIB=$($PY -c "print(f'{$N_CELLS * $FOOT_B / 2 / 1048576:.2f}')")
echo "run_crn_bench: membw (arrays of $FOOT_MIB MiB, the benchmark's footprint)..." >&2
"$BUILD/bench/membw" --reps "$MEMBW_REPS" --threads 1,2 --array-mib "$FOOT_MIB" >"$LOGS/membw_foot.log"
echo "run_crn_bench: mathbench..." >&2
"$BUILD/bench/mathbench" --reps "$MATH_REPS" >"$LOGS/mathbench.log"

# ---- cardem -----------------------------------------------------------------
for T in 1 2; do
    for r in $(seq 1 "$REPEATS"); do
        idle=$(wait_idle)
        echo "run_crn_bench: cardem run $(basename "$PIPE") ($SCHEME_EFF) --threads $T (run $r of $REPEATS; CPUs $idle % idle)..." >&2
        bench_timed_run "$LOGS/cardem_t${T}_r${r}.log" run "$PIPE" --threads "$T" --quiet "${SETS[@]}"
    done
done
echo "idle_after=$(idle_pct)" >>"$LOGS/machine.txt"

if [ "$BEAT" = 1 ] && [ "$QUICK" = 0 ]; then
    echo "run_crn_bench: whole beat, 1,000 cells, 1000 ms, 1 thread (CPUs $(wait_idle) % idle)..." >&2
    "$CARDEM" run "$PIPE" --threads 1 --quiet --set tissue.count=1000 --set time.duration_ms=1000 \
        "${SETS[@]}" 2>"$LOGS/cardem_beat.log"
fi

# ---- static counts in the module binary (cross-check of the call counts) ----
objdump -d --no-show-raw-insn "$MODULE" | awk '
    /^[0-9a-f]+ <.*>:$/ { fn = $2 }
    fn ~ /(crn1998_(eval|step)(_k)?|advance)>/ && $2 == "call" { n[fn " call " $NF]++ }
    fn ~ /(crn1998_(eval|step)(_k)?|advance)>/ && $2 ~ /^(divsd|sqrtsd)$/ { n[fn " " $2]++ }
    END { for (k in n) print k, n[k] }' | sort >"$LOGS/static_counts.txt" || true

# ---- profile (a separate, shorter run: perf does not perturb the timed runs) -
if [ "$PERF" = 1 ] && command -v perf >/dev/null 2>&1; then
    echo "run_crn_bench: perf record (10 ms, 1 thread)..." >&2
    PMS=10
    [ "$QUICK" = 1 ] && PMS=2
    if perf record -e cpu-clock -F 999 -o "$LOGS/perf.data" -- "$CARDEM" run "$PIPE" --threads 1 --quiet \
        "${SETS[@]}" --set time.duration_ms=$PMS >"$LOGS/perf_record.txt" 2>&1; then
        perf report -i "$LOGS/perf.data" --stdio --sort dso,symbol --percent-limit 0.5 2>/dev/null |
            grep -v '^#' | grep -v '^$' >"$LOGS/perf_report.txt" || true
    fi
    perf stat -e instructions -- true >"$LOGS/perf_stat.txt" 2>&1 || true
fi

# ---- report -----------------------------------------------------------------
OUT=$BUILD/bench/${TAG}_bench.md
$PY - "$LOGS" "$N_CELLS" "$QUICK" "$REPEATS" "$SRC/bench" "$MODEL" "$SCHEME_EFF, rates $RATES_EFF" "$BYTES" "$FOOT_B" \
    $CALLS <<'EOF' | tee "$OUT"
import glob, os, re, sys
sys.path.insert(0, sys.argv[5])
from bench_report import kv, cardem

logs, n_cells, quick, repeats = sys.argv[1], int(sys.argv[2]), sys.argv[3] == "1", int(sys.argv[4])
model, scheme = sys.argv[6], sys.argv[7]
BYTES = int(sys.argv[8])  # per cell-step, STREAM counting; derivation at the top of the script
FOOT_B = int(sys.argv[9])  # working set per cell, B
n_exp_hi, n_exp_lo, n_expm1, n_log = (int(x) for x in sys.argv[10:14])

m = kv(os.path.join(logs, "machine.txt"))

def membw(path):
    r = {}
    for line in open(path):
        if line.startswith("membw:"):
            f = dict(x.split("=") for x in line.split()[1:])
            r[(f["kernel"], int(f["threads"]))] = (float(f["best_GBps"]), float(f["mean_GBps"]), float(f["array_MiB"]))
    return r

dram = membw(os.path.join(logs, "membw_dram.log"))
foot = membw(os.path.join(logs, "membw_foot.log"))
math = {}
for line in open(os.path.join(logs, "mathbench.log")):
    mm = re.match(r"mathbench: fn=(\w+) ns_per_call=([0-9.]+)", line)
    if mm:
        math[mm.group(1)] = float(mm.group(2))

runs = {T: [cardem(p) for p in sorted(glob.glob(os.path.join(logs, f"cardem_t{T}_r*.log")))] for T in (1, 2)}
best = {T: max(rs, key=lambda r: r["rate"]) for T, rs in runs.items()}

def gb(x): return f"{x:.1f}"
P = print
P(f"## {model} ({scheme}) throughput: run of " + m["date"] + (" (QUICK SMOKE RUN, not for the record)" if quick else ""))
if quick:
    P()
    P("Quick: the \"DRAM\" bandwidth below is membw on 32 MiB arrays (cache-sized), 1 repeat, no profile: "
      "the bounds and ratios are not the machine's.")
P()
P(f"Machine: {m['model']}, {m['cpus']} CPUs ({m['threads_per_core']} thread per core), "
  f"L1d {int(m['LEVEL1_DCACHE_SIZE'])//1024} KiB, L2 {int(m['LEVEL2_CACHE_SIZE'])//1024} KiB, "
  f"L3 {int(m['LEVEL3_CACHE_SIZE'])/1048576:.0f} MiB (as reported by the guest), {m['mhz']} MHz nominal; "
  f"Linux {m['kernel']}, gcc {m['gcc']} {m['cflags']}; source {m['git']}, "
  f"modules/ionic sources sha256 {m.get('module_src_sha', '?')}.")
P(f"CPU idle before the runs: {m.get('idle_before','?')} %, after the cardem runs: {m.get('idle_after','?')} % "
  "(of both CPUs, over 1 s; below ~95 % means something else was running).")
P()
r1 = best[1]
P(f"Workload: {r1['cells']} cells, {r1['steps']} steps of 0.02 ms ({r1['t_ms']:g} ms, one 2 nA / 2 ms stimulus "
  f"at 1 ms on every cell), scheme {scheme}, {repeats} run(s) per thread count, best shown. Bytes per cell-step: "
  f"{BYTES} (21 states read and written 336 B, I_stim/I_gap/I_sac read 24 B, Vm/Cai written 16 B, cell index "
  f"read 8 B{', dVdt written 8 B' if BYTES > 384 else ''}; STREAM counting, no write-allocate).")
P()
P("| threads | ns / cell-step | cell-steps/s | speed-up | bytes / cell-step | copy GB/s (DRAM) | bound ns / cell-step "
  "| ratio actual / bound |")
P("|---:|---:|---:|---:|---:|---:|---:|---:|")
for T in (1, 2):
    r = best[T]
    ns = 1e9 / r["rate"]
    bw = dram[("copy", T)][0]
    bound = BYTES / bw  # B / (GB/s) = ns
    P(f"| {T} | {ns:.0f} | {r['rate']:.3g} | {best[1]['rate'] and r['rate'] / best[1]['rate']:.2f} | {BYTES} | "
      f"{gb(bw)} | {bound:.1f} | {ns / bound:.0f} |")
P()
P("Tighter bound: copy bandwidth with arrays the size of the benchmark's working set "
  f"({n_cells} x {FOOT_B} B = {n_cells*FOOT_B/1e6:.1f} MB over copy's two arrays, i.e. {foot[('copy',1)][2]:.1f} MiB each), "
  "where the state may sit in the L3:")
P()
P("| threads | copy GB/s (footprint) | bound ns / cell-step | ratio actual / bound |")
P("|---:|---:|---:|---:|")
for T in (1, 2):
    ns = 1e9 / best[T]["rate"]
    bw = foot[("copy", T)][0]
    P(f"| {T} | {gb(bw)} | {BYTES / bw:.1f} | {ns / (BYTES / bw):.0f} |")
P()
P("Memory bandwidth (membw, best of the reps; GB = 1e9 B; copy counts 16 B and triad 24 B per element):")
P()
P("| arrays | threads | copy GB/s best (mean) | triad GB/s best (mean) |")
P("|---|---:|---:|---:|")
for name, d in (("DRAM-sized", dram), ("footprint", foot)):
    for T in (1, 2):
        c, t = d[("copy", T)], d[("triad", T)]
        P(f"| {name}, {c[2]:.1f} MiB each | {T} | {gb(c[0])} ({gb(c[1])}) | {gb(t[0])} ({gb(t[1])}) |")
P()
P("All timed runs (summary lines of cardem; process wall time includes start-up; CPU use = (user + sys) / "
  "(wall x threads), below ~0.95 means the run shared its CPUs with something else):")
P()
P("| threads | run | steps | cells | wall s | cell-steps/s | ns / cell-step | process wall s | CPU use |")
P("|---:|---:|---:|---:|---:|---:|---:|---:|---:|")
for T in (1, 2):
    for i, r in enumerate(runs[T], 1):
        P(f"| {T} | {i} | {r['steps']} | {r['cells']} | {r['wall']:.3g} | {r['rate']:.3g} | {1e9/r['rate']:.0f} | "
          f"{r['process_wall']:.2f} | {r['cpu_use']:.2f}{' (shared!)' if r['cpu_use'] < 0.95 else ''} |")
beat = os.path.join(logs, "cardem_beat.log")
if os.path.exists(beat):
    b = cardem(beat)
    P()
    P(f"Whole beat (1,000 cells, 1000 ms, 1 thread; working set in L2): {1e9/b['rate']:.0f} ns / cell-step "
      f"({b['rate']:.3g} cell-steps/s) against {1e9/best[1]['rate']:.0f} in the 100k-cell window above.")
P()
# Compute side: libm calls per cell-step, counted from crn1998_model.c (dynamic; the
# h/j branch at V = -40 mV changes the exp count) times their measured cost.
t_calls_hi = n_exp_hi * math["exp"] + n_expm1 * math["expm1"] + n_log * math["log"]
t_calls_lo = n_exp_lo * math["exp"] + n_expm1 * math["expm1"] + n_log * math["log"]
P("Compute side (mathbench, 1 thread, scalar glibc calls, ns per call): " +
  ", ".join(f"{k} {v:.2f}" for k, v in math.items()) + ".")
P(f"Per cell-step the step calls exp {n_exp_hi} times (V >= -40 mV; {n_exp_lo} below, the h/j branch), "
  f"expm1 {n_expm1}, log {n_log} (plus inlined sqrt and ~110 divisions per evaluation): libm calls alone cost {t_calls_hi:.0f}-{t_calls_lo:.0f} ns "
  f"per cell-step on one thread, {t_calls_hi/(1e9/best[1]['rate'])*100:.0f}-"
  f"{t_calls_lo/(1e9/best[1]['rate'])*100:.0f} % of the measured {1e9/best[1]['rate']:.0f} ns.")
sc = os.path.join(logs, "static_counts.txt")
if os.path.exists(sc):
    P()
    P(f"Static counts in {model}.so (call sites / instructions, objdump): " +
      "; ".join(l.strip().replace("<", "").replace(">:", "").replace(">", "") for l in open(sc)) + ".")
pr = os.path.join(logs, "perf_report.txt")
if os.path.exists(pr):
    P()
    P("Profile (perf record -e cpu-clock, 1 thread, 10 ms run; top symbols):")
    P()
    P("```")
    for line in list(open(pr))[:14]:
        P(line.rstrip())
    P("```")
ps = os.path.join(logs, "perf_stat.txt")
if os.path.exists(ps) and "not supported" in open(ps).read():
    P()
    P("Hardware counters: `perf stat -e instructions` reports <not supported> on this VM, so there is no "
      "instructions-per-cell-step figure.")
EOF
