# Benchmark (docs/performance.md, "rice2008, cell_strain and sac throughput"),
# run by bench/run_em_bench.sh; not a test.
# 100,000 independent cells at the default dt, 0.02 ms; 250 steps (5 ms).
# baseline: the test_writer driver alone (tests/modules; --module-path build/tests/modules)
description: "em benchmark, baseline: the test_writer driver alone "
tissue: {layout: cells, count: 100000}
time: {duration_ms: 5, dt_ms: 0.02}
stages:
  ionic: {module: test_writer, V0_mV: 200, tau_ms: 10000}   # cheap driver: Cai = 0.3 uM
