# Four-case comparison, small size (studies/four_cases.py --size small;
# docs/results/tissue.md): case ER, electrical only, AF remodelling set AF3.
# A quarter-scale analogue of pipelines/tissue/ER.yaml: 300 x 100 cells of the
# study's fibre layout (100 x 16 um cells, seeded random offset per fibre,
# 9-particle clumps, bonds at gap <= 0.25 r) with D = 55 nS instead of 600, so
# that the wavelength in cells shrinks with the tissue: CV along the fibres
# 0.140 m/s (ER cells) = 0.249 x the study's 0.562, as the tissue is 0.25 x
# its size; the S1 wave then reaches the S2 band at the same time as in the
# full tissue, so an S2 time found here carries over. Same D for all four cases.
# S1 at t = 1 ms to the top 4 rows (2 nA, 2 ms); S2 to the left half of the
# lower-middle band (fibres 0-149, rows 25-49), at the time found with
# python3 -m cardem.s2_search on this pipeline (400 ms observed after S2), with the
# calibrated cell (`--t-min 100 --t-max 200 --step 10 --observe 400`, 1948 s):
# 100, 110, 120 and 121.24 ms block; 121.88, 122.5, 125 and 130 ms sustained
# spiral: 122.5 ms (a tested spiral time just above the edge) is used.
# (Reconstruction: 110, 115 block, 120 sustained; 120 was used.)
# Probes 1-5 (Vm every step): 3 the centre cell (fibre 150, row 50);
# 1 and 2 the centres of the upper-left and upper-right quarters (fibres 75
# and 225, row 75), 4 and 5 of the lower-left and lower-right quarters
# (row 25; 4 is in the S2 band). Cell index = row x 300 + fibre. Spectra use 1 and 5.
description: tissue ER, four-case comparison, small (300 x 100 cells, D = 55 nS), S1-S2
tissue: {layout: fibres, cells_x: 300, cells_y: 100, seed: 1}
time: {duration_ms: 600, dt_ms: 0.02}
populations:
  all: {all: true}
stages:
  coupling: {module: gap_junction, D_nS: 55}
  ionic: {module: colman2013, params: [ionic/colman2013/calibrated.yaml, ionic/colman2013/af3.yaml], initial_state: out/states/colman2013_af3.h5}
  mechanics: {module: static_grid}
  analysis:     # activations from S2 on (cardem.s2_search --classify), and from t = 0 (the S1 wave's CV)
    - {module: activation, t_start_ms: 122.5}
    - {module: activation, population: all}
stimuli:
  - {name: s1, t_ms: 1, duration_ms: 2, amplitude_nA: 2, region: {y_cells: [96, 100]}}
  - {name: s2, t_ms: 122.5, duration_ms: 2, amplitude_nA: 2, region: {x_cells: [0, 150], y_cells: [25, 50]}}
probes:
  - {label: '1', cell: 22575, fields: [Vm]}
  - {label: '2', cell: 22725, fields: [Vm]}
  - {label: '3', cell: 15150, fields: [Vm]}
  - {label: '4', cell: 7575, fields: [Vm]}
  - {label: '5', cell: 7725, fields: [Vm]}
output: {file: out/four/ER_small_s2.h5, flush_every_ms: 100, snapshot_every_ms: 1,
         snapshot_fields: [Vm], snapshot_precision: single}
