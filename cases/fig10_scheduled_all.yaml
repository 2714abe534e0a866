# Paper §6 / fig. 10: every equilibrium branch of the scheduled system (delta_tv(alpha) of fig7_tailor
# switched on), delta_stab free: the new symmetric branch, the steep and flat spins, autorotation.
name: fig10_scheduled_all
model: {order: 8, interpolation: cubic}
controls: {delta_stab: -2, delta_a: 0, delta_r: 0, thrust: 60000, delta_tv: 0}
free_parameter: {name: delta_stab, min: -21, max: 9}
start:
  trim: {alpha_guess_deg: 8}
schedules:
  - {control: delta_tv, state: alpha, table: ../results/fig7_tailor_schedule.csv}
continuation:
  ds: 0.02
  ds_max: 0.3
  max_steps: 700
  detect: [LP, HB, BP]
  discover: true
  discovery:
    n_seeds: 160
    n_par: 6
    seed: 0
    max_branches: 24
    bounds: {p: [-300, 300], q: [-100, 100], r: [-250, 250], V: [20, 320]}   # as fig1: wide enough for autorotation E
  labels: {"0": A}
output:
  h5: results/fig10_scheduled_all.h5
  plots:
    - {x: delta_stab, y: alpha}
    - {x: delta_stab, y: p}
    - {x: delta_stab, y: beta}
