name: f16_simulate
description: >
  F-16 low-fidelity model: 20 s from the wings-level trim at 500 ft/s, 10,000 ft, with the angle of
  attack raised by 5 deg and a 10 deg/s roll rate (the short period, the phugoid and the Dutch roll).
model:
  aircraft: f16-lofi
  altitude: 10000 ft
  params: {xcg: 0.35}
start:
  trim: {speed: 500 ft/s}
simulate:
  t_end: 20
  rtol: 1.0e-7
  atol: 1.0e-9
  perturb: {alpha: 5, p: 10}
  plots: {states: [alpha, q, V, beta, p, r]}
output: {dir: results}
