name: f16_tailor_simulate
description: >
  The paper's step 6 on the F-16 high-fidelity model: from the equilibrium at delta_p = -4.85 deg where the
  schedule of cases/f16_tailor.yaml starts (the start state of that case, 8 digits), the pilot's command is
  stepped to -5.5 deg, 0.65 deg past the fold at -5.01 deg where the baseline's branch ends. With the
  delta_s(alpha) schedule on and (`run_simulate_pair`) without it; thrust, aileron and rudder held.
model:
  aircraft: f16_hifi_split
  altitude: 10000 ft
  interpolation: cubic
  params: {xcg: 0.30}
controls: {thrust: 2025.5546, delta_p: -5.5, delta_s: 0, delta_a: -0.0271225, delta_r: -0.5587605}
start:
  state: {V: 199.99971, alpha: 9.2459648, beta: -0.024005708, phi: 73.255057, theta: -21.003325, p: 4.1577439,
          q: 10.370213, r: 3.1200817}
schedules:
  - {control: delta_s, state: alpha, table: ../results/f16_tailor_schedule.csv}
simulate:
  t_end: 240
  method: RK45
  rtol: 1.0e-7
  atol: 1.0e-9
  sample_rate: 10
  plots: {states: [alpha, q, V, phi, p, r]}
output: {dir: results}
