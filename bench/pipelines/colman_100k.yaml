# Benchmark (docs/performance.md, "colman2013 throughput"): colman2013 stepping 100,000 independent cells
# with its defaults (Nai/Ki clamped, scheme rl2; the bench script sets the
# scheme explicitly). Run by bench/run_crn_bench.sh --model colman2013; not a
# test. One 2 nA, 2 ms stimulus on every cell at t = 1 ms, so the timed
# steps include the upstroke and early plateau, as in crn_100k.yaml.
description: colman2013 throughput benchmark, 100k uncoupled cells
tissue: {layout: cells, count: 100000}
time: {duration_ms: 20, dt_ms: 0.02}
stages:
  ionic: {module: colman2013}
stimuli:
  - {name: beat, t_ms: 1, duration_ms: 2, amplitude_nA: 2}
