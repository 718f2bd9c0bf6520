# Reduced tissue for measuring the DEM's shortcuts (multi-rate, mass scaling;
# studies/dem_shortcut_study.py, docs/performance.md): case M (colman2013
# control + SAC + rice2008 human atrial + dem) on a strip of 8 fibres of the
# full height (400 cells, 4 cm), so the mechanics has the full tissue's
# length along the fibres, where inertia matters most (an elastic wave takes
# L sqrt(rho / E) to cross it). The SAC reads the fibre's stretch
# (strain_source: fibre), so that the DEM's motion reaches the electrics and
# the shortcuts' error shows in I_sac and activation times.
# Reference: real mass, every step, DEM step 0.02 / 24 ms (below the damped
# critical step 1.0 us).
description: tissue M strip (8 x 400), reference for the DEM shortcut study
tissue: {layout: fibres, cells_x: 8, cells_y: 400, seed: 1}
time: {duration_ms: 300, dt_ms: 0.02}
stages:
  coupling: {module: gap_junction, D_nS: 600}
  ionic: {module: colman2013, params: [ionic/colman2013/calibrated.yaml, ionic/colman2013/control.yaml], initial_state: out/states/colman2013_control_sac.h5}
  sac: {module: sac, initial_state: out/states/colman2013_control_sac.h5}
  myofilament: {module: rice2008, params: [myofilament/rice2008/rat.yaml, myofilament/rice2008/human_atrial.yaml],
                mode: isotonic, release: at_start, F_afterload: 0.06293346, SL0: 1.9 um,
                initial_state: out/states/colman2013_control_sac.h5}
  mechanics: {module: dem, substeps: 24, SL_ref_um: 2.2, SL_rest_um: 1.9, strain_source: fibre}
  analysis: {module: activation}
stimuli:
  - {name: s1, t_ms: 1, duration_ms: 2, amplitude_nA: 2, region: {y_cells: [385, 400]}}
output: {file: out/tissue/M_strip.h5, flush_every_ms: 100, snapshot_every_ms: 1,
         snapshot_fields: [Vm, y, strain, fibre_strain, I_sac, SL]}
