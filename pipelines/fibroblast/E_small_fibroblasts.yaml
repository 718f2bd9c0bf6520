# The small E tissue (pipelines/tissue/E_small.yaml: 300 x 100 fibres of
# colman2013 control cells, D = 600 nS, static grid) with 20 % of its cells
# MacCannell et al. 2007 fibroblasts, drawn by the seeded random selector
# (an exact share; another fraction of the same seed nests with this one).
# Fibroblasts couple to myocytes with G_mf_nS and to each other with
# G_ff_nS per pair. S1 to the myocytes of the top 8 rows (population and
# region: a 2 nA pulse is meant for 100 pF cells, not 6.3 pF fibroblasts): a
# plane wave along the fibres.
# studies/fibroblast_study.py tissue sweeps 0-40 % along and across.
description: tissue E_small with 20 % MacCannell 2007 fibroblasts (plane wave along)
tissue: {layout: fibres, cells_x: 300, cells_y: 100, seed: 1}
time: {duration_ms: 100, dt_ms: 0.02}
populations:
  fib: {random: {fraction: 0.2, seed: 11}}
  myo: {all_except: [fib]}
stages:
  coupling: {module: gap_junction, D_nS: 600, G_mf_nS: 4, G_ff_nS: 4}
  ionic:
    - {module: colman2013, population: myo, params: [ionic/colman2013/control.yaml],
       initial_state: out/states/colman2013_control.h5}
    - {module: fibroblast_maccannell2007, population: fib}
  mechanics: {module: static_grid}
  analysis: {module: activation}
stimuli:
  - {name: s1, t_ms: 1, duration_ms: 2, amplitude_nA: 2, region: {y_cells: [92, 100]}, population: myo}
output: {file: out/fib/E_small_fibroblasts.h5, flush_every_ms: 100, snapshot_every_ms: 5, snapshot_fields: [Vm, fibroblast]}
