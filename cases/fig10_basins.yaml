# Paper §6 / fig. 10, the question it leaves open: with the delta_tv(alpha) schedule of fig7_tailor on, how
# large is the basin of the new high-alpha branch against the steep spin next to it? The samples lie in the
# plane through both attractors: the straight line in all eight states from the high-alpha equilibrium of
# branch A (s = 0) to the steep spin C (s = 1; branch 3 of fig10_scheduled_all, labelled C there), and p
# offset from that line. At delta_stab = -19.8 deg both are stable (C is stable under the schedule for
# delta_stab -20.3 ... -19.5 deg, REPORT T7). 60 s per trajectory, judged over the last 10 s, so that nearly
# every sample has settled.
name: fig10_basins
model: {order: 8, interpolation: cubic}
controls: {delta_stab: -19.8, delta_a: 0, delta_r: 0, thrust: 60000, delta_tv: 0}
schedules:
  - {control: delta_tv, state: alpha, table: ../results/fig7_tailor_schedule.csv}
basins:
  results: ../results/fig10_scheduled_all.h5
  attractors:
    - {branch: "0", near: {alpha: 45}, label: "A high alpha"}
    - {branch: "3", near: {alpha: 48.5}, label: "C steep spin"}
    - {branch: "3m", near: {alpha: 48.5}, label: "C' steep spin (mirror)"}
  segment: {from: "A high alpha", to: "C steep spin", s: [-0.25, 1.25, 13], offset: {p: [-30, 30, 7]}}
  t_end: 60
  tail: 10
  chunk: 16
  plot: {title: "scheduled F-4, delta_stab = -19.8 deg: basins in the plane through A and C"}
output:
  h5: results/fig10_basins.h5
