#!/usr/bin/env bash
# run_fuzz.sh — the pipeline loader and linker, or checkpoint restore, under
# libFuzzer with ASan and UBSan, for a given time.
#
#   bench/run_fuzz.sh [--target pipeline|checkpoint] [--seconds S] [--jobs J] [--quick]
#
#   --target T    pipeline (tests/fuzz/fuzz_pipeline.c, default) or
#                 checkpoint (tests/fuzz/fuzz_checkpoint.c: edits of a valid
#                 checkpoint restored into a fresh simulation)
#   --seconds S   fuzzing time (default 1800)
#   --jobs J      parallel fuzzing processes sharing one corpus (default 1)
#   --quick       60 s
#
# Builds tests/fuzz/fuzz_pipeline and the core with clang into
# <source>/build-fuzz (-DCARDEM_FUZZ=ON -DCARDEM_SANITIZE=ON: coverage,
# ASan, UBSan); the modules it links are the gcc build's (build/, made by
# scripts/build.sh; their SIMD code uses gcc's target pragmas), loaded
# uninstrumented: the fuzzer covers the core's loader and linker. Seeds the corpus with every
# shipped pipeline and tests/fuzz/regressions/, uses the dictionary
# tests/fuzz/pipeline.dict, and prints the executions, the coverage
# (libFuzzer's cov: edges and ft: features) and the faults found. A fault
# leaves its input in build-fuzz/fuzz/TARGET/artifacts/: reproduce it with
#   build-fuzz/tests/fuzz/fuzz_TARGET ARTIFACT
# fix it, and copy the input into tests/fuzz/regressions/ (checkpoint:
# regressions/checkpoint/); ctest replays them in every build
# (fuzz_replay_pipeline, fuzz_replay_checkpoint).
set -euo pipefail
SECS=1800 JOBS=1 TARGET=pipeline
while [ $# -gt 0 ]; do
    case "$1" in
    --seconds) SECS=$2; shift 2 ;;
    --target) TARGET=$2; shift 2 ;;
    --jobs) JOBS=$2; shift 2 ;;
    --quick) SECS=60; shift ;;
    -h|--help) sed -n '2,26p' "$0" | sed 's/^# \{0,1\}//'; exit 0 ;;
    *) echo "run_fuzz.sh: unknown option '$1' (run_fuzz.sh --help)" >&2; exit 2 ;;
    esac
done
case "$SECS$JOBS" in *[!0-9]*) echo "run_fuzz.sh: --seconds and --jobs take whole numbers" >&2; exit 2 ;; esac
case "$TARGET" in pipeline|checkpoint) ;; *) echo "run_fuzz.sh: --target is pipeline or checkpoint, not '$TARGET'" >&2; exit 2 ;; esac
root=$(cd "$(dirname "$0")/.." && pwd)
b=$root/build-fuzz
command -v clang > /dev/null || { echo "run_fuzz.sh: needs clang (apt-get install clang)" >&2; exit 2; }
bash "$root/scripts/build.sh" > /dev/null
CC=clang cmake -S "$root" -B "$b" -DCMAKE_BUILD_TYPE=RelWithDebInfo -DCARDEM_FUZZ=ON -DCARDEM_SANITIZE=ON > /dev/null
cmake --build "$b" -j"$(nproc)" --target "fuzz_$TARGET" > "$b/build.log" 2>&1 || { tail -20 "$b/build.log"; exit 1; }
w=$b/fuzz/$TARGET
mkdir -p "$w/corpus" "$w/seeds" "$w/artifacts"
i=0
if [ "$TARGET" = pipeline ]; then
    seeds="$(find "$root/pipelines" -name '*.yaml') $(ls "$root"/tests/fuzz/regressions/* 2> /dev/null)"
    dict=-dict=$root/tests/fuzz/pipeline.dict
else
    seeds="$(ls "$root"/tests/fuzz/checkpoint_seeds/* "$root"/tests/fuzz/regressions/checkpoint/* 2> /dev/null)"
    dict=
fi
for f in $seeds; do
    [ -f "$f" ] && cp "$f" "$w/seeds/$((i++))_$(basename "$f")"
done
export CARDEM_MODULE_PATH=$root/build/lib/cardem/modules
export CARDEM_RESIDENT_MODULES=1
export ASAN_OPTIONS=allocator_may_return_null=1:detect_leaks=1:abort_on_error=1
export UBSAN_OPTIONS=print_stacktrace=1:halt_on_error=1
echo "run_fuzz.sh: fuzz_$TARGET for $SECS s, $JOBS job(s), $i seeds; log $w/fuzz.log"
cd "$w"
set +e
"$b/tests/fuzz/fuzz_$TARGET" -max_total_time="$SECS" -timeout=20 -rss_limit_mb=4096 -max_len=16384 \
    $dict -artifact_prefix="$w/artifacts/" -print_final_stats=1 \
    $( [ "$JOBS" -gt 1 ] && echo "-jobs=$JOBS -workers=$JOBS" ) "$w/corpus" "$w/seeds" > "$w/fuzz.log" 2>&1
rc=$?
set -e
cat "$w"/fuzz-*.log >> "$w/fuzz.log" 2> /dev/null || true
last=$(grep -E '^#[0-9]+' "$w/fuzz.log" | tail -1 || true)
execs=$(grep -h 'stat::number_of_executed_units' "$w/fuzz.log" | awk '{s += $2} END {print s + 0}')
faults=$(find "$w/artifacts" -type f | wc -l)
echo "run_fuzz.sh: exit $rc; executions $execs; last status: $last"
echo "run_fuzz.sh: corpus $(find "$w/corpus" -type f | wc -l) inputs; faults (crash, leak, timeout, oom): $faults"
find "$w/artifacts" -type f | head -20
[ "$faults" -eq 0 ] && [ "$rc" -eq 0 ]
