# Benchmark (docs/performance.md, "rice2008, cell_strain and sac throughput"),
# run by bench/run_em_bench.sh; not a test.
# 100,000 independent cells at the default dt, 0.02 ms; 250 steps (5 ms).
# the whole M cell: colman2013 + sac + rice2008 + cell_strain (same stimulus)
description: "em benchmark, the whole M cell: colman2013 + sac + rice2008 + cell_strain (same stimulus)"
tissue: {layout: cells, count: 100000}
time: {duration_ms: 5, dt_ms: 0.02}
stages:
  ionic: {module: colman2013}
  sac: {module: sac}
  myofilament: {module: rice2008, params: [myofilament/rice2008/rat.yaml, myofilament/rice2008/human_atrial.yaml],
                mode: isotonic, release: at_start, F_afterload: 0.06293346, SL0: 1.9 um}
  mechanics: {module: cell_strain}
stimuli:
  - {name: beat, t_ms: 1, duration_ms: 2, amplitude_nA: 2}
