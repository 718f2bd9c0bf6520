#!/usr/bin/env bash
# run_bond_kernel_bench.sh — the DEM bond kernel alone against LAMMPS's
# harmonic bonds, in one sitting (docs/performance.md, "The bond kernel"): bench/dem_kernel_bench
# (the kernel on M.yaml's tissue, 1200 x 400 cells, 6.86 M bonds, 1 and 2
# OpenMP threads) and bench/dem_vs_lammps.py --lammps-only (a harmonic
# network of as many bonds, 1 and 2 MPI ranks), interleaved R times, with
# the CPUs' idle % before each run; optionally a second kernel executable
# (--baseline EXE, e.g. one built from an older commit) in the same rounds.
#
#   bench/run_bond_kernel_bench.sh [--repeats R] [--steps N] [--lammps-steps N]
#                                  [--cells-x NX --cells-y NY] [--baseline EXE]
#                                  [--no-lammps] [--no-build] [--quick]
#
#   --repeats R       rounds (default 2)
#   --steps N         DEM steps per kernel run (default 40)
#   --lammps-steps N  LAMMPS steps per run (default 200)
#   --quick           120 x 40 cells, 20 steps, 1 round, 20 LAMMPS steps
#                     (ctest dem_bench_kernel_quick runs --quick --no-build,
#                     so that the script cannot rot); LAMMPS skipped with a
#                     note when lmp is missing; ~10 s
#   --no-build        use build/bench/dem_kernel_bench as it is
#
# Prints one line per run and a summary: medians of bond-steps/s and the
# ratio kernel / LAMMPS (loop time) on 1 thread / rank and on 2, also in
# <build>/bench/bond_kernel_bench.md. Build directory: $CARDEM_BUILD, else
# <source>/build (the bench target is built).
set -euo pipefail
R=2 STEPS=40 LSTEPS=200 NX=1200 NY=400 BASE= LAMMPS=1 BUILD_IT=1 QUICK=0
while [ $# -gt 0 ]; do
    case "$1" in
    --repeats) R=$2; shift 2 ;;
    --steps) STEPS=$2; shift 2 ;;
    --lammps-steps) LSTEPS=$2; shift 2 ;;
    --cells-x) NX=$2; shift 2 ;;
    --cells-y) NY=$2; shift 2 ;;
    --baseline) BASE=$2; shift 2 ;;
    --no-lammps) LAMMPS=0; shift ;;
    --no-build) BUILD_IT=0; shift ;;
    --quick) NX=120 NY=40 STEPS=20 R=1 LSTEPS=20 QUICK=1; shift ;;
    -h | --help) sed -n '2,/^set -euo/p' "$0" | sed '$d'; exit 0 ;;
    *) echo "run_bond_kernel_bench.sh: unknown option '$1' (try --help)" >&2; exit 2 ;;
    esac
done
SRC=$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)
BUILD=${CARDEM_BUILD:-$SRC/build}
# shellcheck source=bench/bench_lib.sh
. "$SRC/bench/bench_lib.sh"
[ "$BUILD_IT" = 0 ] || cmake --build "$BUILD" --target dem_kernel_bench >/dev/null
KB=$BUILD/bench/dem_kernel_bench
[ "$LAMMPS" = 0 ] || bench_lammps_ok || LAMMPS=0
LOG=$(mktemp -d)
trap 'rm -rf "$LOG"' EXIT
OUT=$BUILD/bench/bond_kernel_bench.md
rm -f "$OUT"
{
# the LAMMPS network with the bond count closest to the tissue's
NB=$("$KB" "$NX" "$NY" 0 0 1 | sed -n 's/.*bonds \([0-9]*\),.*/\1/p')
N=$(/usr/bin/python3 -c "
import math; nb=$NB; n=max(3,round((4+math.sqrt(16+12*(nb-1)))/6))
print(min(range(n-2,n+3), key=lambda m: abs(3*m*m-4*m+1-nb)))")
echo "# tissue $NX x $NY: $NB bonds; LAMMPS network $N x $N: $((3 * N * N - 4 * N + 1)) bonds"
echo "# load before: $(cut -d' ' -f1-3 /proc/loadavg); $(lscpu | sed -n 's/^Model name: *//p'), $(nproc) CPUs"
for r in $(seq 1 "$R"); do
    for exe in "$KB" ${BASE:+"$BASE"}; do
        tag=kernel
        [ "$exe" = "$KB" ] || tag=baseline
        idle=$(idle_pct)
        "$exe" "$NX" "$NY" "$STEPS" 1 | sed -n 's/^threads \([12]\) repeat 1: .*, \([0-9.e+]*\) bond-steps\/s.*/\1 \2/p' |
            while read -r th bps; do echo "run $r $tag threads=$th idle=$idle bond_steps_per_s=$bps"; done
    done
    if [ "$LAMMPS" = 1 ]; then
        idle=$(idle_pct)
        /usr/bin/python3 "$SRC/bench/dem_vs_lammps.py" --lammps-only --nx "$N" --ny "$N" --steps "$LSTEPS" --np 1,2 2>&1 |
            sed -n 's/^dem_vs_lammps: np=\([0-9]*\) .*bonds=\([0-9]*\) steps=\([0-9]*\) loop_s=\([0-9.e+-]*\) bond_min_s=\([0-9.e+-]*\) .*/\1 \2 \3 \4 \5/p' |
            while read -r np nb st loop bond; do
                echo "run $r lammps threads=$np idle=$idle bond_steps_per_s=$(/usr/bin/python3 -c "print('%.4g' % ($nb*$st/$loop))") bond_section_bond_steps_per_s=$(/usr/bin/python3 -c "print('%.4g' % ($nb*$st/$bond))")"
            done
    fi
done | tee "$LOG/runs"
/usr/bin/python3 - "$LOG/runs" <<'PY'
import re, statistics, sys
runs = {}
for line in open(sys.argv[1]):
    m = re.match(r"run \d+ (\w+) threads=(\d) idle=(\d+) bond_steps_per_s=([0-9.e+]+)", line)
    if m:
        runs.setdefault((m[1], int(m[2])), []).append(float(m[4]))
print("\n| bond-steps/s (median) | 1 thread/rank | 2 threads/ranks |\n|---|---|---|")
for tag in ("kernel", "baseline", "lammps"):
    if any(k[0] == tag for k in runs):
        print("| %s | %s |" % (tag, " | ".join("%.3g" % statistics.median(runs[(tag, t)]) if (tag, t) in runs else "-"
                                              for t in (1, 2))))
for tag in ("kernel", "baseline"):
    if (tag, 1) in runs and ("lammps", 1) in runs:
        print("| %s / LAMMPS | %s |" % (tag, " | ".join("%.2f" % (statistics.median(runs[(tag, t)]) / statistics.median(runs[("lammps", t)]))
                                                      for t in (1, 2) if (tag, t) in runs and ("lammps", t) in runs)))
PY
} | tee "$LOG/out.md"
mv "$LOG/out.md" "$OUT"
