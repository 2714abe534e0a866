# Paper §5 step 4 / fig. 7: delta_stab fixed at -8 deg, alpha made the free parameter from the trim
# (18.6 deg) to a little beyond 40 deg, delta_tv solved for: the schedule delta_tv(alpha).
name: fig7_tailor
model: {order: 8, interpolation: cubic}
controls: {delta_stab: -8, delta_a: 0, delta_r: 0, thrust: 60000, delta_tv: 0}
start:
  trim: {alpha_guess_deg: 18.6}
tailor:
  state: alpha
  control: delta_tv
  min: 18.6
  max: 42
  travel: 22
  on_travel: warn
  interpolation: cubic
  grid: 0.1           # breakpoints every 0.1 deg, each an exact equilibrium of the swapped system
  margin: 1.0         # data from 1 deg below the start: the spline end condition acts outside the range
  schedule_csv: results/fig7_tailor_schedule.csv
continuation:
  ds: 0.1
  ds_max: 0.3
  max_steps: 600
  detect: [LP, HB]
output:
  h5: results/fig7_tailor.h5
