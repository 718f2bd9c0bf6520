#!/usr/bin/env bash
# run_modelgen_bench.sh — bench/modelgen_bench.py (a generated ionic module against its hand-written twin, in the
# same run; docs/model-format.md, "Speed"), under bash for bench/quick_test.sh. Options: see modelgen_bench.py --help.
set -euo pipefail
exec /usr/bin/python3 "$(dirname "${BASH_SOURCE[0]}")/modelgen_bench.py" "$@"
