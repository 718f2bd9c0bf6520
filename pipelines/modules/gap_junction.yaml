# Default scene of gap_junction for the conformance suite: a 20 x 24 fibre tissue of
# CRN cells coupled by gap junctions (600 nS) on the static grid, a plane
# wave started at the top rows, activation times recorded.
description: conformance scene of gap_junction
tissue: {layout: fibres, cells_x: 20, cells_y: 24, seed: 7}
time: {duration_ms: 40, dt_ms: 0.02}
stages:
  coupling: {module: gap_junction, D_nS: 600}
  ionic: {module: courtemanche1998}
  mechanics: {module: static_grid}
  analysis: {module: activation}
stimuli:
  - {name: s1, t_ms: 1, duration_ms: 2, amplitude_nA: 2, region: {y_cells: [18, 24]}}
probes:
  - {label: bottom, cell: 10, fields: [Vm, I_gap, I_stim], states: all}
output: {file: out/conformance_gap_junction.h5}
