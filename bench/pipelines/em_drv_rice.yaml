# Benchmark (docs/performance.md, "rice2008, cell_strain and sac throughput"),
# run by bench/run_em_bench.sh; not a test.
# 100,000 independent cells at the default dt, 0.02 ms; 250 steps (5 ms).
# driver + rice2008 (human atrial, isotonic, stretching from 1.9 um): rice = this - em_drv
description: "em benchmark, driver + rice2008 (human atrial, isotonic, stretching from 1.9 um), rice = this - em_drv"
tissue: {layout: cells, count: 100000}
time: {duration_ms: 5, dt_ms: 0.02}
stages:
  ionic: {module: test_writer, V0_mV: 200, tau_ms: 10000}   # cheap driver: Cai = 0.3 uM
  myofilament: {module: rice2008, params: [myofilament/rice2008/rat.yaml, myofilament/rice2008/human_atrial.yaml],
                mode: isotonic, release: at_start, F_afterload: 0.06293346, SL0: 1.9 um}
