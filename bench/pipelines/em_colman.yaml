# Benchmark (docs/performance.md, "rice2008, cell_strain and sac throughput"),
# run by bench/run_em_bench.sh; not a test.
# 100,000 independent cells at the default dt, 0.02 ms; 250 steps (5 ms).
# the ionic model of the EM cell, colman2013 alone (one 2 nA, 2 ms stimulus at 1 ms)
description: "em benchmark, the ionic model of the EM cell, colman2013 alone (one 2 nA, 2 ms stimulus at 1 ms)"
tissue: {layout: cells, count: 100000}
time: {duration_ms: 5, dt_ms: 0.02}
stages:
  ionic: {module: colman2013}
stimuli:
  - {name: beat, t_ms: 1, duration_ms: 2, amplitude_nA: 2}
