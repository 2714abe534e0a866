name: f16_scheduled
description: >
  The paper's step 5 on the F-16 high-fidelity model: the delta_s(alpha) schedule of cases/f16_tailor.yaml
  switched on (delta_s = 0 below its start, alpha 9.25 deg), equilibria continued nose-up in the pilot's
  stabilator command delta_p from the wings-level trim at 500 ft/s, 10,000 ft (where delta_s = 0, so the
  trim is f16_hifi_elevator's).
model:
  aircraft: f16_hifi_split
  altitude: 10000 ft
  interpolation: cubic
  params: {xcg: 0.30}
start:
  trim: {speed: 500 ft/s, gamma: 0}
free_parameter: {name: delta_p, min: -25, max: 25}
schedules:
  - {control: delta_s, state: alpha, table: ../results/f16_tailor_schedule.csv}
continuation:
  ds: 0.05
  ds_max: 1.0
  max_steps: 400
  direction: backward
output:
  dir: results
  plots:
    - {x: delta_p, y: alpha}
