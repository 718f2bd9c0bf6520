#!/usr/bin/env bash
# Build with warnings as errors and run every test (ctest, both cores).
#   bash scripts/test.sh [--sanitize] [ctest options]
# --sanitize: build everything, modules included, with AddressSanitizer and
# UndefinedBehaviorSanitizer into build-asan/ and run the suite there (leaks
# reported too; modules stay mapped so that reports name their frames).
set -euo pipefail
root=$(cd "$(dirname "$0")/.." && pwd)
bash "$root/scripts/deps.sh" --test
bash "$root/scripts/build.sh"
# the paced single-cell states the tissue studies start from (out/states/, ~20 s)
[ -f "$root/out/states/colman2013_control_sac.h5" ] || (cd "$root" && bash scripts/make-initial-states.sh > /dev/null)
if [ "${1:-}" = --sanitize ]; then
  shift
  cmake -S "$root" -B "$root/build-asan" -DCMAKE_BUILD_TYPE=RelWithDebInfo -DCARDEM_WERROR=ON \
        -DCARDEM_SANITIZE=ON > /dev/null
  cmake --build "$root/build-asan" -j"$(nproc)"
  cd "$root/build-asan"
  export ASAN_OPTIONS=detect_leaks=1:abort_on_error=1 UBSAN_OPTIONS=print_stacktrace=1:halt_on_error=1
  export CARDEM_RESIDENT_MODULES=1
  exec ctest --output-on-failure -j2 "$@"
fi
cd "$root/build"
ctest --output-on-failure -j2 "$@"
