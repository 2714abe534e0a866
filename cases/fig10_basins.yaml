# Paper §6 / fig. 10, the question it leaves open: with the delta_tv(alpha) schedule of fig7_tailor on, how
# large is the basin of the new high-alpha branch against the steep spin next to it? A grid over the
# alpha-p slice through the high-alpha equilibrium of branch A (the other states from it), at
# delta_stab = -19.8 deg, where that branch and the steep spin C (branch 4 of fig10_scheduled_all and its
# mirror 4m) are both stable (C is stable under the schedule for delta_stab -20.3 ... -19.4 deg, REPORT T7).
# The slice through C instead (`reference: {attractor: "C steep spin"}`) is the other view of the same
# question; its shares are in docs/basins.md.
name: fig10_basins
model: {order: 8, interpolation: cubic}
controls: {delta_stab: -19.8, delta_a: 0, delta_r: 0, thrust: 60000, delta_tv: 0}
schedules:
  - {control: delta_tv, state: alpha, table: ../results/fig7_tailor_schedule.csv}
basins:
  results: ../results/fig10_scheduled_all.h5
  attractors:
    - {branch: "0", near: {alpha: 45}, label: "A high alpha"}
    - {branch: "4", near: {alpha: 48.5}, label: "C steep spin"}
    - {branch: "4m", near: {alpha: 48.5}, label: "C' steep spin (mirror)"}
  reference: {attractor: "A high alpha"}
  grid: {alpha: [30, 70, 10], p: [-60, 60, 9]}
  t_end: 25
  tail: 8
  chunk: 16
  plot: {title: "scheduled F-4, delta_stab = -19.8 deg: basins in the alpha-p slice"}
output:
  h5: results/fig10_basins.h5
