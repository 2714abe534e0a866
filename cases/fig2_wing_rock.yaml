# Paper fig. 2: wing rock. The symmetric trim branch (8th order, T = 60 kN, delta_a = delta_r =
# delta_tv = 0, free delta_stab) loses stability at a Hopf point; its limit cycles are continued by
# orthogonal collocation to the torus (NS) bifurcation, where the paper has delta_stab = -11.8 deg.
name: fig2_wing_rock
model: {order: 8, interpolation: cubic}
controls: {delta_stab: -5, delta_a: 0, delta_r: 0, thrust: 60000, delta_tv: 0}
free_parameter: {name: delta_stab, min: -21, max: 0}
start:
  trim: {alpha_guess_deg: 15}
continuation:
  ds: 0.05
  ds_max: 1.0
  max_steps: 400
  direction: backward
  detect: [LP, HB, BP]
  labels: {"0": A, "P0": WR}
periodic:
  hopf: 0
  ntst: 50
  ncol: 4
  ds: 0.01
  ds_max: 0.2
  max_steps: 300
  adapt_mesh: 3
  detect: [LPC, PD, NS]
  stop_on: []              # continue past the torus: the unstable cycles beyond it are drawn open
  user_points: [-11.8]    # the orbit at the paper's torus value, for the report
  amplitude_plots: [alpha, beta, p]
  portraits:
    - {x: beta, y: p}
output:
  h5: results/fig2_wing_rock.h5
