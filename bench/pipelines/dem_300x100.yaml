# The reduced electro-mechanical tissue of the mechanics error study
# (docs/performance.md, "Implicit mechanics: work against
# error"): pipelines/tissue/M.yaml's cells, models and stimulus on 300 x 100
# cells (300 fibres of 100 cells, 4.8 mm x 1 cm), the S1 plane wave from
# the top 15 rows and the contraction it brings, 500 ms. Mechanics: the
# explicit real-mass DEM at every electrical step (the reference); the study
# overrides stages.mechanics with --set.
description: reduced M tissue for the mechanics error study (S1, 500 ms)
tissue: {layout: fibres, cells_x: 300, cells_y: 100, seed: 1}
time: {duration_ms: 500, dt_ms: 0.02}
stages:
  coupling: {module: gap_junction, D_nS: 600}
  ionic: {module: colman2013, params: [ionic/colman2013/calibrated.yaml, ionic/colman2013/control.yaml], initial_state: out/states/colman2013_control_sac.h5}
  sac: {module: sac, initial_state: out/states/colman2013_control_sac.h5}
  myofilament: {module: rice2008, params: [myofilament/rice2008/rat.yaml, myofilament/rice2008/human_atrial.yaml],
                mode: isotonic, release: at_start, F_afterload: 0.06293346, SL0: 1.9 um,
                initial_state: out/states/colman2013_control_sac.h5}
  mechanics: {module: dem, every_steps: 1, substeps: 20, SL_ref_um: 2.2, SL_rest_um: 1.9}
  analysis: {module: activation}
stimuli:
  - {name: s1, t_ms: 1, duration_ms: 2, amplitude_nA: 2, region: {y_cells: [85, 100]}}
probes:
  - {label: top, cell: 25650, fields: [Vm, SL, fibre_strain, x, y], every_ms: 1}
  - {label: centre, cell: 15150, fields: [Vm, SL, fibre_strain, x, y], every_ms: 1}
  - {label: bottom, cell: 1650, fields: [Vm, SL, fibre_strain, x, y], every_ms: 1}
output: {file: out/dem_study/ref.h5, flush_every_ms: 100, snapshot_every_ms: 5,
         snapshot_fields: [Vm, x, y, fibre_strain], snapshot_precision: double}
