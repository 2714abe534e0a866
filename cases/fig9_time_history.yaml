# Paper §6 / fig. 9: from the trim at delta_stab = -2 deg the stabilator is ramped to -18 deg (nose up)
# with a small aileron pulse as the lateral-directional trigger; delta_tv follows the fig7 schedule
# delta_tv(alpha) and, once alpha >= 25 deg (in the transition), a pitch-rate feedback q -> delta_tv
# (gain -8 deg per deg/s, i.e. opposing pitch rate) is added. The nozzle has its +-22 deg travel and a
# 60 deg/s rate limit. Thrust is held at 60 kN. The baseline is the same input without the schedule and
# without the feedback (`f4bif simulate --no-schedules --no-feedback`). The ramp rate, trigger and gain
# are not given in the paper; they were chosen here (measured outcome: the T8 rows of results/REPORT.md).
name: fig9_time_history
model: {order: 8, interpolation: cubic}
controls: {delta_stab: -2, delta_a: 0, delta_r: 0, thrust: 60000, delta_tv: 0}
start:
  trim: {alpha_guess_deg: 8}
schedules:
  - {control: delta_tv, state: alpha, table: ../results/fig7_tailor_schedule.csv}
simulate:
  t_end: 150
  sample_rate: 20
  rtol: 1.0e-8
  atol: 1.0e-10
  programs:
    - {control: delta_stab, ramp: {t0: 1, t1: 91, to: -18}}
    - {control: delta_a, pulse: {t: 1, duration: 1, amplitude: 2}}
  feedback:
    - {control: delta_tv, state: q, gain: -8, when: {state: alpha, op: ">=", value: 25}}
  actuators:
    - {control: delta_tv, min: -22, max: 22, rate: 60, tau: 0.05}
    - {control: delta_stab, min: -21, max: 9}
  plots:
    states: [alpha, beta, p, r, V, phi, delta_stab, delta_tv]
    equilibria: ../results/fig8_scheduled.h5
output:
  h5: results/fig9_time_history.h5
