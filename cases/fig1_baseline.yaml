# Paper fig. 1 (and the data of figs 4-6): every equilibrium branch of the baseline model, 8th order,
# T = 60 kN, delta_a = delta_r = delta_tv = 0, free delta_stab over its travel. Branch A (trim) is
# continued from a low-alpha trim; discovery finds the rotating branches (spins C, D, the inverted spin,
# autorotation E) and their mirror images. Labels are assigned by f4bif/figures/fig1_baseline.py from
# the computed states, so they do not depend on the order of discovery.
name: fig1_baseline
model: {order: 8, interpolation: cubic}
controls: {delta_stab: -2, delta_a: 0, delta_r: 0, thrust: 60000, delta_tv: 0}
free_parameter: {name: delta_stab, min: -21, max: 9}
start:
  trim: {alpha_guess_deg: 8, guess: {V: 120}}
continuation:
  ds: 0.02
  ds_max: 0.5
  max_steps: 1500
  detect: [LP, HB, BP]
  discover: true
  discovery:
    n_seeds: 160
    n_par: 5
    seed: 0
    bounds: {p: [-300, 300], q: [-100, 100], r: [-250, 250], V: [20, 320]}
  eigenvectors: true
  sensitivities: false     # fig6 recomputes branch A with sensitivities on (figures/fig6_sensitivity.py)
  labels: {"0": A}
output:
  h5: results/fig1_baseline.h5
  plots:
    - {x: delta_stab, y: alpha}
    - {x: delta_stab, y: p}
