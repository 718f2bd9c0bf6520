# Four-case comparison, small size (studies/four_cases.py --size small;
# docs/results/tissue.md): case MR, electro-mechanical, AF remodelling set AF3.
# A quarter-scale analogue of pipelines/tissue/MR.yaml: 300 x 100 cells of the
# study's fibre layout (100 x 16 um cells, seeded random offset per fibre,
# 9-particle clumps, bonds at gap <= 0.25 r) with D = 55 nS instead of 600, so
# that the wavelength in cells shrinks with the tissue: CV along the fibres
# 0.140 m/s (ER cells) = 0.249 x the study's 0.562, as the tissue is 0.25 x
# its size; the S1 wave then reaches the S2 band at the same time as in the
# full tissue, so an S2 time found here carries over. Same D for all four cases.
# S1 at t = 1 ms to the top 4 rows (2 nA, 2 ms); S2 to the left half of the
# lower-middle band (fibres 0-149, rows 25-49), at the time found with
# With the calibrated cell (`cardem.s2_search ... --t-min 150 --t-max 200 --step 10 --observe 400 --jobs 2`,
# 648 s): 150 and 160 ms sustained spiral; 145 ms blocked in the four-case run (6 % of the S2 cells
# activated): 150 ms is used. Before (reconstruction):
# python3 -m cardem.s2_search on this pipeline (600 ms trials from t = 0): 120 ms (ER's) block,
# 145 ms sustained spiral, 155 ms single wave; the SAC lengthens the AP in this tissue (APD90 at
# probe 1: 99 ms, ER 82 ms), which moves the window later. Earliest spiral in (120, 145] ms.
# Probes 1-5 (Vm every step, and SL): 3 the centre cell (fibre 150, row 50);
# 1 and 2 the centres of the upper-left and upper-right quarters (fibres 75
# and 225, row 75), 4 and 5 of the lower-left and lower-right quarters
# (row 25; 4 is in the S2 band). Cell index = row x 300 + fibre. Spectra use 1 and 5.
# Mechanics: the DEM at the coarse setting of docs/performance.md (mass x 10^4,
# every 50 steps, 11 substeps): with strain_source cell the electrics are
# bit-identical to the real-mass DEM (ctest dem_electrics) at near E's cost,
# but positions and fibre_strain are not the tissue's (the real-mass DEM:
# every_steps 10, substeps 216, mass_scale 1, ~20 x the cost).
description: tissue MR, four-case comparison, small (300 x 100 cells, D = 55 nS), S1-S2
tissue: {layout: fibres, cells_x: 300, cells_y: 100, seed: 1}
time: {duration_ms: 600, dt_ms: 0.02}
populations:
  all: {all: true}
stages:
  coupling: {module: gap_junction, D_nS: 55}
  ionic: {module: colman2013, params: [ionic/colman2013/calibrated.yaml, ionic/colman2013/af3.yaml], initial_state: out/states/colman2013_af3_sac.h5}
  sac: {module: sac, initial_state: out/states/colman2013_af3_sac.h5}
  myofilament: {module: rice2008, params: [myofilament/rice2008/rat.yaml, myofilament/rice2008/human_atrial.yaml],
                mode: isotonic, release: at_start, F_afterload: 0.06293346, SL0: 1.9 um,
                initial_state: out/states/colman2013_af3_sac.h5}
  mechanics: {module: dem, every_steps: 50, substeps: 11, mass_scale: 10000, SL_ref_um: 2.2, SL_rest_um: 1.9}
  analysis:     # activations from S2 on (cardem.s2_search --classify), and from t = 0 (the S1 wave's CV)
    - {module: activation, t_start_ms: 150}
    - {module: activation, population: all}
stimuli:
  - {name: s1, t_ms: 1, duration_ms: 2, amplitude_nA: 2, region: {y_cells: [96, 100]}}
  - {name: s2, t_ms: 150, duration_ms: 2, amplitude_nA: 2, region: {x_cells: [0, 150], y_cells: [25, 50]}}
probes:
  - {label: '1', cell: 22575, fields: [Vm, SL]}
  - {label: '2', cell: 22725, fields: [Vm, SL]}
  - {label: '3', cell: 15150, fields: [Vm, SL]}
  - {label: '4', cell: 7575, fields: [Vm, SL]}
  - {label: '5', cell: 7725, fields: [Vm, SL]}
output: {file: out/four/MR_small_s2.h5, flush_every_ms: 100, snapshot_every_ms: 1,
         snapshot_fields: [Vm, strain, fibre_strain], snapshot_precision: single}
