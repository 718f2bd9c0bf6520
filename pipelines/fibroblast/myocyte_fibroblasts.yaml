# One colman2013 control myocyte (cell 0) with n = 2 MacCannell et al. 2007
# active fibroblasts attached to it (cells 1, 2): layout `cells` with explicit
# edges, so static_grid publishes the star 0-1, 0-2 and gap_junction couples
# each fibroblast to the myocyte with G_mf_nS (the two fibroblasts are not
# joined). The myocyte starts from its 1 Hz paced state and is paced at 1 Hz
# (2 nA, 2 ms); the fibroblasts start at rest (V0 -49.6 mV). More or fewer
# fibroblasts: change count and edges (studies/fibroblast_study.py sweeps
# n = 0..4 and G_mf). The state file is made by scripts/make-initial-states.sh.
description: one colman2013 myocyte coupled to two MacCannell 2007 fibroblasts, paced at 1 Hz
tissue: {layout: cells, count: 3, edges: [[0, 1], [0, 2]]}
time: {duration_ms: 5000, dt_ms: 0.02}
populations:
  myocyte: {cells: [0]}
  fibroblasts: {all_except: [myocyte]}
stages:
  coupling: {module: gap_junction, D_nS: 600, G_mf_nS: 2, G_ff_nS: 2}
  ionic:
    - {module: colman2013, population: myocyte, params: [ionic/colman2013/control.yaml],
       initial_state: out/states/colman2013_control.h5}
    - {module: fibroblast_maccannell2007, population: fibroblasts}
  mechanics: {module: static_grid}
  analysis: {module: apd, population: myocyte, t_start_ms: 3000}
stimuli:
  - {name: pacing, start_ms: 10, period_ms: 1000, count: 5, duration_ms: 2, amplitude_nA: 2, population: myocyte}
probes:
  - {label: myocyte, cell: 0, fields: [Vm, I_gap], every_ms: 0.1}
  - {label: fibroblast, cell: 1, fields: [Vm, I_gap], every_ms: 0.1}
output: {file: out/fib/myocyte_fibroblasts.h5}
