# Brocklehurst et al. 2017 tissue case ER_bosch: electrical only, AF remodelling after Bosch et al. 1999.
# Fibre layout of section 2.3 (cells_x fibres of cells_y cells, 100 x 16 um,
# seeded random offset per fibre, 9-particle clumps, bonds at gap <= 0.25 r),
# gap junctions D = 600 nS per neighbouring pair on the static grid, cells
# from the single cell paced 100 beats at 1 Hz (scripts/make-initial-states.sh).
# S1 at t = 1 ms to the top 15 rows (2 nA, 2 ms); S2 to the left half of the lower-middle band
# (fibres 0-599, rows 100-199: tissue below it lets the broken front curl under
# it); its time is found by python3 -m cardem.s2_search.
description: tissue ER_bosch, electrical only, AF remodelling after Bosch et al. 1999
tissue: {layout: fibres, cells_x: 1200, cells_y: 400, seed: 1}
time: {duration_ms: 4000, dt_ms: 0.02}
stages:
  coupling: {module: gap_junction, D_nS: 600}
  ionic: {module: colman2013, params: [ionic/colman2013/calibrated.yaml, ionic/colman2013/bosch1999.yaml], initial_state: out/states/colman2013_bosch1999.h5}
  mechanics: {module: static_grid}
  analysis: {module: activation}
stimuli:
  - {name: s1, t_ms: 1, duration_ms: 2, amplitude_nA: 2, region: {y_cells: [385, 400]}}
  - {name: s2, t_ms: 250, duration_ms: 2, amplitude_nA: 2, region: {x_cells: [0, 600], y_cells: [100, 200]}}
# Probes 1-5 (Fig 2(d) labels; the paper does not give their places): 3 the centre
# (fibre 600, row 200), 1 and 2 the centres of the upper-left and upper-right
# quarters (fibres 300 / 900, row 300), 4 and 5 of the lower ones (row 100);
# 1 and 5 are the cells of the dominant-frequency spectra. Cell = row x 1200 + fibre.
probes:
  - {label: '1', cell: 360300, fields: [Vm], every_ms: 1}
  - {label: '2', cell: 360900, fields: [Vm], every_ms: 1}
  - {label: '3', cell: 240600, fields: [Vm], every_ms: 1}
  - {label: '4', cell: 120300, fields: [Vm], every_ms: 1}
  - {label: '5', cell: 120900, fields: [Vm], every_ms: 1}
output: {file: out/tissue/ER_bosch.h5, flush_every_ms: 100, snapshot_every_ms: 1, snapshot_fields: [Vm],
         snapshot_precision: single}
