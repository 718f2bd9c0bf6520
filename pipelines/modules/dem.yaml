# Default scene of dem for the conformance suite: a 12 x 10 fibre tissue of
# CRN cells with SAC and the Rice myofilament (human atrial, isotonic,
# stretched from SL 1.9 um toward 2.2 um by a constant load from t = 0, as in
# pipelines/modules/sac.yaml), coupled by gap junctions over the DEM's bond
# graph; a plane wave started at the top five rows (fewer cannot excite this small tissue). The cells lengthen and the
# tissue moves, the bottom row fixed in y.
description: conformance scene of dem
tissue: {layout: fibres, cells_x: 12, cells_y: 10, seed: 3}
time: {duration_ms: 30, dt_ms: 0.02}
stages:
  coupling: {module: gap_junction, D_nS: 600}
  ionic: {module: courtemanche1998}
  sac: {module: sac}
  myofilament: {module: rice2008, params: [myofilament/rice2008/rat.yaml, myofilament/rice2008/human_atrial.yaml],
                mode: isotonic, release: at_start, F_afterload: 0.06293346, SL0: 1.9 um}
  mechanics: {module: dem, substeps: 24}
  analysis: {module: activation}
stimuli:
  - {name: s1, t_ms: 1, duration_ms: 2, amplitude_nA: 2, region: {y_cells: [5, 10]}}
probes:
  - {label: bottom, cell: 6, fields: [Vm, I_sac, strain, fibre_strain, SL, x, y], states: all}
  - {label: top, cell: 114, fields: [Vm, strain, fibre_strain, SL, x, y]}
output: {file: out/conformance_dem.h5}
