# A half-size analogue of case ER (pipelines/tissue/ER.yaml) for spiral work
# that fits a session: 600 x 200 cells (a quarter of the cells) with D = 150 nS
# (a quarter of the paper's 600), so that the wavelength in cells scales with
# the tissue: measured CV along the fibres 0.254 m/s against 0.56 at 600 nS
# (ratio 0.45, the geometry's 0.5). Not the study's tissue: a test bed for the
# S2 search and the spiral analysis; the study's runs use ER.yaml.
# Fibre layout of section 2.3 (cells_x fibres of cells_y cells, 100 x 16 um,
# seeded random offset per fibre, 9-particle clumps, bonds at gap <= 0.25 r),
# gap junctions (here 150 nS) per neighbouring pair on the static grid, cells
# from the single cell paced 100 beats at 1 Hz (scripts/make-initial-states.sh).
# S1 at t = 1 ms to the top 10 rows (2 nA, 2 ms); S2 to the left half of the lower-middle band
# (fibres 0-299, rows 50-99: tissue below it lets the broken front curl under
# it); its time is found by python3 -m cardem.s2_search.
description: tissue ER, half-size analogue (600 x 200 cells, D = 150 nS), for spiral tests
tissue: {layout: fibres, cells_x: 600, cells_y: 200, seed: 1}
time: {duration_ms: 1000, dt_ms: 0.02}
stages:
  coupling: {module: gap_junction, D_nS: 150}
  ionic: {module: colman2013, params: [ionic/colman2013/calibrated.yaml, ionic/colman2013/af3.yaml], initial_state: out/states/colman2013_af3.h5}
  mechanics: {module: static_grid}
  analysis: {module: activation}
stimuli:
  - {name: s1, t_ms: 1, duration_ms: 2, amplitude_nA: 2, region: {y_cells: [190, 200]}}
  - {name: s2, t_ms: 250, duration_ms: 2, amplitude_nA: 2, region: {x_cells: [0, 300], y_cells: [50, 100]}}
output: {file: out/tissue/ER_half.h5, flush_every_ms: 100, snapshot_every_ms: 5, snapshot_fields: [Vm],
         snapshot_precision: single}
