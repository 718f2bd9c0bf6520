# A small tissue for the output layout tests (test_output_format.py):
# populations of three selector kinds, an ionic stage split in two
# instances of one module, two activation instances on all cells (keys
# analysis:activation and analysis:activation#2) and one on a population, a
# pulse train cut by the end of the run, a stimulus on a population inside
# a region, snapshots and probes.
description: output layout test tissue
tissue: {layout: fibres, cells_x: 6, cells_y: 5, seed: 2}
time: {duration_ms: 12, dt_ms: 0.02}
populations:
  patch: {x_cells: [2, 4], y_cells: [1, 3]}
  picked: {cells: [0, 1, 2, 29]}
  rest: {all_except: [patch]}
stages:
  coupling: {module: gap_junction, D_nS: 600}
  ionic:
    - {module: courtemanche1998, population: rest}
    - {module: courtemanche1998, population: patch}
  mechanics: {module: static_grid}
  analysis:
    - {module: activation}
    - {module: activation}
    - {module: activation, population: picked}
stimuli:
  - {name: s1, start_ms: 1, period_ms: 5, count: 4, duration_ms: 2, amplitude_nA: 2, region: {y_cells: [3, 5]}}
  - {name: s2, t_ms: 3, duration_ms: 1, amplitude_nA: 1, population: rest, region: {x_cells: [0, 3]}}
probes:
  - {label: corner, cell: 0, fields: [Vm], every_ms: 0.1}
  - {label: paced, cell: 23, fields: [Vm, I_stim]}
  - {label: second, cell: 7, fields: [I_stim]}
output: {file: out/output_meta_tissue.h5, snapshot_every_ms: 2, snapshot_fields: [Vm]}
