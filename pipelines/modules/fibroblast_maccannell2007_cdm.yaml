# Default scene of fibroblast_maccannell2007_cdm (the MacCannell et al. 2007
# fibroblast generated from modules/ionic/cdm/fibroblast_maccannell2007.cdm)
# for the conformance suite: a colman2013 myocyte (cell 0, paced once) with
# two generated fibroblasts attached (cells 1, 2; gap_junction G_mf 2 nS) and
# one given a 20 pA, 300 ms pulse (cell 3).
description: conformance scene of fibroblast_maccannell2007_cdm
tissue: {layout: cells, count: 4, edges: [[0, 1], [0, 2]]}
time: {duration_ms: 1000, dt_ms: 0.02}
populations:
  myocyte: {cells: [0]}
  free: {all_except: [myocyte]}
stages:
  coupling: {module: gap_junction, D_nS: 600, G_mf_nS: 2, G_ff_nS: 2}
  ionic:
    - {module: colman2013, population: myocyte}
    - {module: fibroblast_maccannell2007_cdm, population: free}
  mechanics: {module: static_grid}
stimuli:
  - {name: pace, t_ms: 10, duration_ms: 2, amplitude_nA: 2, region: {cells: [0]}}
  - {name: pulse, t_ms: 100, duration_ms: 300, amplitude_nA: 0.02, region: {cells: [3]}}
probes:
  - {label: myocyte, cell: 0, fields: [Vm, I_gap], states: all}
  - {label: attached, cell: 1, fields: [Vm, I_gap], states: all}
  - {label: pulsed, cell: 3, fields: [Vm], states: all}
output: {file: out/conformance_fibroblast_maccannell2007_cdm.h5}
