# Brocklehurst et al. 2017 tissue case M: electro-mechanical, control.
# The study's tissue (1200 x 400 cells, 4.32 million particles, as E/ER) with
# colman2013 + SAC + rice2008 human atrial, cells from the paced single cell
# M (stretched to SL 2.2 um, 100 beats at 1 Hz; scripts/make-initial-states.sh),
# the DEM as mechanics. The layout is the paced diastolic state (SL_ref_um 2.2:
# force-free at t = 0); `strain` = SL / 1.9 - 1 as in the single cell, so the SAC
# sees the cell's stretch as in pipelines/single_cell/M.yaml. S1 and S2 as in
# E/ER (S2 time: python3 -m cardem.s2_search). Mechanics: the implicit DEM step of
# 1 ms (generalized-alpha, rho_inf 0.5; docs/models/dem.md, "The implicit
# step"), chosen on the error front of docs/performance.md ("Implicit
# mechanics"): on the 300 x 100 tissue (this tissue at a quarter of its size)
# 0.15 % in positions and 0.27 % in fibre strain against the explicit
# real-mass DEM. The explicit reference in one line:
#   --set 'stages.mechanics={module: dem, every_steps: 10, substeps: 188, SL_ref_um: 2.2, SL_rest_um: 1.9}'.
description: tissue M, electro-mechanical, control
tissue: {layout: fibres, cells_x: 1200, cells_y: 400, seed: 1}
time: {duration_ms: 4000, dt_ms: 0.02}
stages:
  coupling: {module: gap_junction, D_nS: 600}
  ionic: {module: colman2013, params: [ionic/colman2013/calibrated.yaml, ionic/colman2013/control.yaml], initial_state: out/states/colman2013_control_sac.h5}
  sac: {module: sac, initial_state: out/states/colman2013_control_sac.h5}
  myofilament: {module: rice2008, params: [myofilament/rice2008/rat.yaml, myofilament/rice2008/human_atrial.yaml],
                mode: isotonic, release: at_start, F_afterload: 0.06293346, SL0: 1.9 um,
                initial_state: out/states/colman2013_control_sac.h5}
  mechanics: {module: dem, scheme: implicit, every_steps: 50, substeps: 1, rho_inf: 0.5, SL_ref_um: 2.2, SL_rest_um: 1.9}
  analysis: {module: activation}
stimuli:
  - {name: s1, t_ms: 1, duration_ms: 2, amplitude_nA: 2, region: {y_cells: [385, 400]}}
  - {name: s2, t_ms: 250, duration_ms: 2, amplitude_nA: 2, region: {x_cells: [0, 600], y_cells: [100, 200]}}
# Probes 1-5 (Fig 2(d) labels; the paper does not give their places): 3 the centre
# (fibre 600, row 200), 1 and 2 the centres of the upper-left and upper-right
# quarters (fibres 300 / 900, row 300), 4 and 5 of the lower ones (row 100);
# 1 and 5 are the cells of the dominant-frequency spectra. Cell = row x 1200 + fibre.
probes:
  - {label: '1', cell: 360300, fields: [Vm, SL, fibre_strain], every_ms: 1}
  - {label: '2', cell: 360900, fields: [Vm, SL, fibre_strain], every_ms: 1}
  - {label: '3', cell: 240600, fields: [Vm, SL, fibre_strain], every_ms: 1}
  - {label: '4', cell: 120300, fields: [Vm, SL, fibre_strain], every_ms: 1}
  - {label: '5', cell: 120900, fields: [Vm, SL, fibre_strain], every_ms: 1}
output: {file: out/tissue/M.h5, flush_every_ms: 100, snapshot_every_ms: 1,
         snapshot_fields: [Vm, x, y, fibre_strain], snapshot_precision: single}
