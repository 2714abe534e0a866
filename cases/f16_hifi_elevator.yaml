name: f16_hifi_elevator
description: >
  F-16 high-fidelity model (NASA TP-1538 tables via the UMN F-16 simulation): equilibria continued in the
  stabilator delta_h, nose-up from the wings-level trim at 500 ft/s, 10,000 ft, xcg 0.30 (UMN default),
  thrust, aileron and rudder held at the trim's values, over the basic tables' alpha range -20 ... 90 deg
  (the leading-edge-flap tables end at 45 deg and extrapolate above it, where they are multiplied by
  d_lef = 0); natural cubic splines on every table axis (the paper's choice); the deep-stall pitching-moment
  increment off (no table in the data set, as in the UMN plant). Branch discovery for the high-alpha
  branches (deep stall, spins, autorotation). Run by `make f16` (f4bif.figures.f16_study).
model:
  aircraft: f16-hifi
  altitude: 10000 ft
  interpolation: cubic
  params: {xcg: 0.30}
start:
  trim: {speed: 500 ft/s, gamma: 0}
free_parameter: {name: delta_h, min: -24.9, max: 24.9}   # inside the table edge: branches stop at the bound
continuation:
  ds: 0.05
  ds_max: 1.0
  max_steps: 300
  direction: backward
  discover: true
  discovery:
    n_seeds: 32
    n_par: 4
    seed: 0
    max_branches: 8
    bounds: {alpha: [-20, 90], beta: [-30, 30], V: [30, 200], p: [-200, 200], q: [-60, 60], r: [-120, 120]}
output:
  dir: results
  plots:
    - {x: delta_h, y: alpha}
    - {x: delta_h, y: r}
