# Default scene of courtemanche1998_cdm (generated from modules/ionic/cdm/courtemanche1998.cdm)
# for the conformance suite: four
# independent cells paced at 1 Hz (2 nA, 2 ms), one of them not stimulated.
description: conformance scene of courtemanche1998_cdm
tissue: {layout: cells, count: 4}
time: {duration_ms: 1000, dt_ms: 0.02}
stages:
  ionic: {module: courtemanche1998_cdm}
stimuli:
  - {name: pacing, start_ms: 10, period_ms: 1000, count: 1, duration_ms: 2, amplitude_nA: 2,
     region: {index_range: [0, 3]}}
probes:
  - {label: paced, cell: 0, fields: [Vm, Cai], states: all}
output: {file: out/conformance_courtemanche1998_cdm.h5}
