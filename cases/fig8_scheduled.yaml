# Paper §5 step 5 / fig. 8: the delta_tv(alpha) schedule of fig7_tailor implemented in the original
# system (original below the schedule's start alpha, scheduled above), delta_stab free.
name: fig8_scheduled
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
  labels: {"0": A}
output:
  h5: results/fig8_scheduled.h5
  plots:
    - {x: delta_stab, y: alpha}
