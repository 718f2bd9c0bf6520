# Benchmark (docs/performance.md, "courtemanche1998 throughput"): courtemanche1998 stepping 100,000 independent cells.
# Run by bench/run_crn_bench.sh; not a test. One 2 nA, 2 ms stimulus on every
# cell at t = 1 ms, so the timed steps include the upstroke and early plateau
# (V crosses the -40 mV branch of h/j and the ICaL/Irel activation).
# 20 ms = 1000 steps x 100,000 cells: ~37 s on 1 thread on the machine of
# docs/performance.md, "courtemanche1998 throughput".
description: courtemanche1998 throughput benchmark, 100k uncoupled cells
tissue: {layout: cells, count: 100000}
time: {duration_ms: 20, dt_ms: 0.02}
stages:
  ionic: {module: courtemanche1998}
stimuli:
  - {name: beat, t_ms: 1, duration_ms: 2, amplitude_nA: 2}
