# Paper fig. 3: the equilibria with the free parameter k*delta_stab, k = 4 (an artificial augmentation of
# pitch-control power only), 8th order, T = 60 kN, delta_a = delta_r = delta_tv = 0. The parameter p runs
# over the stabilator travel -21 ... 9 deg and the control applied is 4 p (-84 ... 36 deg). The symmetric
# branch reaches alpha ~ 60 deg; the paper finds it stable for 40 <= alpha <= 53 deg (target T4) and every
# other high-alpha branch unstable.
name: fig3_high_alpha
model: {order: 8, interpolation: cubic}
controls: {delta_stab: -2, delta_a: 0, delta_r: 0, thrust: 60000, delta_tv: 0}
free_parameter: {name: delta_stab, min: -21, max: 9, scale: 4}
start:
  trim: {alpha_guess_deg: 8, guess: {V: 120}}
continuation:
  ds: 0.02
  ds_max: 0.2
  max_steps: 2000
  detect: [LP, HB, BP]
  discover: true
  discovery:
    n_seeds: 96
    n_par: 5
    seed: 0
    bounds: {p: [-300, 300], q: [-100, 100], r: [-250, 250], V: [20, 320]}
  labels: {"0": A}
output:
  h5: results/fig3_high_alpha.h5
  plots:
    - {x: delta_stab, y: alpha}
    - {x: delta_stab, y: p}
