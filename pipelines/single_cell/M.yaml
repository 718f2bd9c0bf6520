# Brocklehurst et al. single-cell case M: electro-mechanical, control (colman2013 RA + SAC + rice2008 human atrial).
# One beat at 1 Hz (2 nA, 2 ms at t = 0) after the 100 paced beats of
# pipelines/pace/colman2013_control_sac.yaml (stretched to SL 2.2 um by a constant
# external force, then paced); every stage starts from that state file
# (make it with scripts/make-initial-states.sh). Every step is recorded.
# Table and figure: studies/single_cell_table.py -> docs/results/single_cell.md.
description: single cell M, electro-mechanical, control (colman2013 RA + SAC + rice2008 human atrial)
tissue: {layout: cells, count: 1}
time: {duration_ms: 1000, dt_ms: 0.02}
stages:
  ionic: {module: colman2013, params: [ionic/colman2013/calibrated.yaml, ionic/colman2013/control.yaml], initial_state: out/states/colman2013_control_sac.h5}
  sac: {module: sac, initial_state: out/states/colman2013_control_sac.h5}
  myofilament: {module: rice2008, params: [myofilament/rice2008/rat.yaml, myofilament/rice2008/human_atrial.yaml],
                mode: isotonic, release: at_start, F_afterload: 0.06293346, SL0: 1.9 um,
                initial_state: out/states/colman2013_control_sac.h5}
  mechanics: {module: cell_strain}
stimuli:
  - {name: pacing, start_ms: 0, period_ms: 1000, count: 1, duration_ms: 2, amplitude_nA: 2}
probes:
  - {label: cell, cell: 0, fields: [Vm, Cai, I_sac, strain, SL, F_active, cell_length_target], states: all, every_ms: 0.02}
output: {file: out/single_cell/M.h5}
