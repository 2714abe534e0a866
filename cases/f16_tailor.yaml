name: f16_tailor
description: >
  The paper's step 4 (state-control swap) on the F-16 high-fidelity model: the stabilator split into the
  pilot's command delta_p and a scheduled increment delta_s (cases/f16_hifi_split: f16-hifi with
  delta_h = delta_p + delta_s). delta_p is fixed at -4.85 deg, short of the first bifurcation met nose-up
  along the main branch of cases/f16_hifi_elevator.yaml (a Hopf point at delta_h = -4.94 deg, alpha 9.6 deg,
  then the fold at -5.01 deg); alpha is made the free parameter from that equilibrium (alpha 9.25 deg) to
  31 deg, on the stable branch reached after the stall folds, and delta_s is solved for: the schedule
  delta_s(alpha). Thrust, aileron and rudder are those of the 500 ft/s trim of f16_hifi_elevator
  (thrust 2025.5546 lbf, delta_a -0.0271225 deg, delta_r -0.5587605 deg); the start state is the
  equilibrium at delta_p = -4.85 deg on that branch (8 digits; Newton's method refines it): a steady
  spiral, banked 73 deg at 200 m/s, as the hifi tables' asymmetry banks the aircraft away from its trim.
model:
  aircraft: f16_hifi_split
  altitude: 10000 ft
  interpolation: cubic
  params: {xcg: 0.30}
controls: {thrust: 2025.5546, delta_p: -4.85, delta_s: 0, delta_a: -0.0271225, delta_r: -0.5587605}
start:
  state: {V: 199.99971, alpha: 9.2459648, beta: -0.024005708, phi: 73.255057, theta: -21.003325, p: 4.1577439,
          q: 10.370213, r: 3.1200817}
tailor:
  state: alpha
  control: delta_s
  min: 9.2
  max: 31
  travel: 25
  grid: 0.25          # breakpoints every 0.25 deg, each an exact equilibrium of the swapped system
  margin: 0.5         # data from 0.5 deg below the start: the spline's end condition lies outside the range
  schedule_csv: results/f16_tailor_schedule.csv
continuation: {ds: 0.05, ds_max: 2.0, max_steps: 1500, detect: [LP, HB]}
output: {dir: results}
