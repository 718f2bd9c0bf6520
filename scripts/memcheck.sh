#!/usr/bin/env bash
# Valgrind memcheck on the default scene (one CRN cell, 200 ms) and on two
# tissue scenes (E_small, 30,000 cells, 4 ms; the dem conformance scene,
# electro-mechanics on 120 clumps, 2 ms), one thread each: no memory errors
# and no definite leaks, else exit 1. ~2 min on this machine.
#   bash scripts/memcheck.sh
set -euo pipefail
root=$(cd "$(dirname "$0")/.." && pwd)
command -v valgrind > /dev/null || { echo "memcheck.sh: needs valgrind (apt-get install valgrind)" >&2; exit 2; }
bash "$root/scripts/build.sh" > /dev/null
[ -f "$root/out/states/colman2013_control.h5" ] || bash "$root/scripts/make-initial-states.sh" > /dev/null
tmp=$(mktemp -d /tmp/cardem-memcheck-XXXXXX)
trap 'rm -rf "$tmp"' EXIT
export CARDEM_RESIDENT_MODULES=1   # modules stay mapped: leaks in them are named
fail=0
check() {
  local name=$1; shift
  if (cd "$root" && valgrind --error-exitcode=9 --suppressions="$root/scripts/valgrind.supp" --leak-check=full --errors-for-leak-kinds=definite \
        --show-leak-kinds=definite -q "$root/build/bin/cardem" run "$@" --threads 1 --quiet \
        --output "$tmp/$name.h5" > "$tmp/$name.log" 2>&1); then
    echo "memcheck: $name: clean"
  else
    echo "memcheck: $name: FAILED"; sed -n '1,60p' "$tmp/$name.log"; fail=1
  fi
}
check default pipelines/cell_crn_1hz.yaml --set time.duration_ms=200
check E_small pipelines/tissue/E_small.yaml --set time.duration_ms=4
check dem pipelines/modules/dem.yaml --set time.duration_ms=2
exit $fail
