#!/usr/bin/env bash
# Paced initial states of colman2013: one cell, 100 beats at 1 Hz (2 nA,
# 2 ms), final state in out/states/colman2013_<case>.h5 (pacing traces in
# out/pace/). Tissue pipelines start from them with
#   stages: {ionic: {module: colman2013, params: [...], initial_state: out/states/colman2013_af3.h5}}
# The electro-mechanical cases <case>_sac (colman2013 + sac + rice2008 +
# cell_strain, stretched to SL 2.2 um for 2 s before the 100 beats,
# pipelines/pace/colman2013_<case>_sac.yaml) hold every instance's state:
# each stage of pipelines/single_cell/M.yaml and MR.yaml names the same
# file as its initial_state.
# Usage: bash scripts/make-initial-states.sh [extra cardem options, e.g.
#        --set stimuli.0.count=3 --set time.duration_ms=3000]
# Run from the repository root (outputs are relative to it).
set -euo pipefail
root=$(cd "$(dirname "$0")/.." && pwd)
cd "$root"
[ -x build/bin/cardem ] || bash scripts/build.sh
cases=(control af3 bosch1999 control_sac af3_sac)
pids=()
for c in "${cases[@]}"; do
  build/bin/cardem run "pipelines/pace/colman2013_$c.yaml" --quiet --threads 1 "$@" &
  pids+=($!)
done
rc=0
for p in "${pids[@]}"; do wait "$p" || rc=1; done
[ $rc -eq 0 ] || { echo "make-initial-states: a pacing run failed" >&2; exit 1; }
for c in "${cases[@]}"; do echo "out/states/colman2013_$c.h5"; done
