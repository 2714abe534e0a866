name: f16_elevator
description: >
  F-16 low-fidelity model (Stevens & Lewis tables): equilibria continued in the elevator from a
  wings-level trim at 500 ft/s, 10,000 ft, xcg 0.35, throttle and the other controls held at the trim,
  over the tables' alpha range -10 ... 45 deg; branch discovery for spins / autorotation.
model:
  aircraft: f16-lofi
  altitude: 10000 ft
  params: {xcg: 0.35}
  power: lag
start:
  trim: {speed: 500 ft/s, gamma: 0}
free_parameter: {name: delta_e, min: -25, max: 25}
continuation:
  ds: 0.05
  ds_max: 0.5
  max_steps: 1500
  discover: true
  discovery:
    n_seeds: 24
    n_par: 3
    max_branches: 6
    bounds: {alpha: [-10, 45], beta: [-20, 20], V: [60, 300], p: [-120, 120], q: [-60, 60], r: [-90, 90]}
output:
  dir: results
  plots:
    - {x: delta_e, y: alpha}
    - {x: delta_e, y: V}
