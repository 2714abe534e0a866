name: f16_hifi_periodic
description: >
  F-16 high-fidelity model: limit cycles from the first Hopf point met nose-up along the main branch of
  cases/f16_hifi_elevator.yaml (delta_h about -4.94 deg, alpha 9.6 deg; the second Hopf point in the
  branch's point order, which runs from its nose-up end to the trim), whose result it reads.
model:
  aircraft: f16-hifi
  altitude: 10000 ft
  interpolation: cubic
  params: {xcg: 0.30}
start:
  trim: {speed: 500 ft/s, gamma: 0}
free_parameter: {name: delta_h, min: -24.9, max: 24.9}
periodic:
  equilibria: ../results/f16_hifi_elevator.h5
  branch: "0"
  hopf: 1
  ntst: 12
  ncol: 3
  ds: 0.01
  ds_max: 0.2
  max_steps: 12
  amplitude_plots: [alpha, phi, V]
  portraits: [{x: alpha, y: phi}]
output: {dir: results}
