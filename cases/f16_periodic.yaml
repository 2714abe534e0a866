name: f16_periodic
description: >
  F-16 low-fidelity model: limit cycles from the Hopf point of the elevator continuation near alpha 37 deg
  (the second Hopf point along the main branch of cases/f16_elevator.yaml, whose result it reads).
model:
  aircraft: f16-lofi
  altitude: 10000 ft
  params: {xcg: 0.35}
  power: lag
start:
  trim: {speed: 500 ft/s, gamma: 0}
free_parameter: {name: delta_e, min: -25, max: 25}
periodic:
  equilibria: ../results/f16_elevator.h5
  branch: "0"
  hopf: 1
  ntst: 20
  ncol: 4
  ds: 0.01
  ds_max: 0.1
  max_steps: 25
  amplitude_plots: [alpha, q, V]
  portraits: [{x: alpha, y: q}]
output: {dir: results}
