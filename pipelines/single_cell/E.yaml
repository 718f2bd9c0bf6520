# Brocklehurst et al. single-cell case E: electrical only, control (colman2013 RA).
# One beat at 1 Hz (2 nA, 2 ms at t = 0) after the 100 paced beats of
# pipelines/pace/colman2013_control.yaml (no mechanics, no SAC); make the state
# file with scripts/make-initial-states.sh. Every step is recorded.
# Table and figure: studies/single_cell_table.py -> docs/results/single_cell.md.
description: single cell E, electrical only, control (colman2013 RA)
tissue: {layout: cells, count: 1}
time: {duration_ms: 1000, dt_ms: 0.02}
stages:
  ionic: {module: colman2013, params: [ionic/colman2013/calibrated.yaml, ionic/colman2013/control.yaml], initial_state: out/states/colman2013_control.h5}
stimuli:
  - {name: pacing, start_ms: 0, period_ms: 1000, count: 1, duration_ms: 2, amplitude_nA: 2}
probes:
  - {label: cell, cell: 0, fields: [Vm, Cai], states: all, every_ms: 0.02}
output: {file: out/single_cell/E.h5}
