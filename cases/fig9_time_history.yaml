# Paper §6 / fig. 9: from the trim at delta_stab = -2 deg the stabilator goes to -18 deg (nose up) with a
# small aileron pulse as the lateral-directional trigger; delta_tv follows the fig7 schedule delta_tv(alpha)
# and, after the transition, a pitch-rate feedback q -> delta_tv is added. The nozzle has its +-22 deg travel
# and a 60 deg/s rate limit. Thrust is held at 60 kN. The baseline is the same input without the schedule
# and without the feedback (`f4bif simulate --no-schedules --no-feedback`). Above the schedule's end (alpha
# 42 deg) the nozzle is handed over from the held end value to a pitch-stiffness law (second feedback below).
# The paper gives only the end points of delta_stab; its shape, the trigger, the hand-over and the gains were
# chosen here as follows (outcome: the T8 rows of results/REPORT.md; T8b: 1.9 deg of overshoot, see below).
#
# - delta_stab: ramp -2 -> -8 deg over t = 1-91 s (1/15 deg/s), held at -8 deg, the value the schedule was
#   computed at, through the transition (paper §6: "delta_stab should be fixed while 18.6 < alpha < 40"),
#   then the same rate on to -18 deg (t = 112-262 s). With the tables of reconstruction 2.0 alpha first
#   reaches 40 deg at t = 110.7 s, hence the end of the hold at 112 s (with the 1.0 tables it was 108.2 s and
#   the hold ended at 108 s; the sensitivity figures in this comment were measured then). Not sensitive:
#   holds at -7.99 ... -8.02 deg all start the transition (alpha 40 deg at 108.8 ... 107.2 s, theta there
#   30.8 ... 31.4 deg); resuming 5 or 10 s later gives 10.7 and 10.6 deg of overshoot against 11.1. Without
#   feedback the hold lowers the overshoot from 12.4 deg (a plain ramp -2 -> -18 over t = 1-241 s) to 7.7 deg.
# - pitch-rate feedback "deployed after the transition between low and high alpha": engaged (latched) when
#   alpha first reaches 40 deg, the paper's end of the transition ("symmetric flight at alpha >= 40 deg").
#   Gain -0.5 deg per deg/s (delta_tv positive = nose up, so the law opposes q): at the trim the run ends on
#   without the hand-over (alpha 47.4 deg, V 75.4 m/s) it raises the short-period damping ratio from 0.36 to
#   0.72 (eigenvalues of the linearised closed loop -0.49+-1.27i -> -1.02+-0.97i /s); the phugoid's goes
#   from 0.61 to 0.55. Larger gains freeze the pitch attitude and hand alpha to the poorly damped flight-path
#   dynamics of these steep-dive trims: at -16 the phugoid's damping ratio is 0.18 (period 91 s).
# - hand-over above the schedule's end: for alpha >= 42 deg (not latched) delta_tv is the schedule's end
#   value (19.5 deg, held) plus -1 deg per deg of alpha above 42 deg, so the nozzle returns nose-down as
#   alpha rises past the range the schedule was computed for (the paper computes it over 18.6-40 deg and only
#   says that delta_zeta "continues slightly above" its 40 deg value). The law is zero at 42 deg, so the
#   command is continuous where it engages. Measured with the 2.0 tables (overshoot, max alpha / final alpha):
#     without it (nozzle held above 42 deg)         9.6 deg  (57.0 / 47.4)
#     alpha gain -0.5, -0.75, -1, -1.5, -2, -4       3.6, 2.5, 1.9, 1.2, 0.9, 0.5 deg (final 45.4 ... 43.1 deg)
#     gain -1 with q gain -0.25 / -1 instead of -0.5 1.5 / 2.8 deg; gain -0.75 with q -0.25 / -1: 2.0 / 3.6 deg
#   Adopted: -1 with the q gain of -0.5, peak 46.4 deg at t = 116.4 s over a final 44.5 deg (V 76.1 m/s,
#   theta 4.8 deg, delta_tv 17.0 deg). The final trim is therefore 2.9 deg below the fig. 8 branch at
#   delta_stab = -18 deg (47.4 deg there: fig. 8 holds the nozzle beyond the schedule's end). Linearised at
#   that trim (nozzle actuator left out) the short period goes from -0.49+-1.55i /s (damping ratio 0.30,
#   nozzle held) to -1.02+-1.91i (0.47) with both laws, the phugoid from 0.69 to 0.75. The alternative, a
#   stronger nose-down pitching moment above 42 deg in the tables (Cm_0 at 50 deg -0.36 -> -0.40 ... -0.44,
#   with 55-70 deg following; public fighter data are steeper still), brings the overshoot to 1.7-4.2 deg
#   without the hand-over but removes the stable stretch of the steep spin under the schedule (row T7) and
#   lowers the upper end of the stable scheduled branch (T6b 46.6-48.3 deg against 49.6): not adopted
#   (docs/reconstruction.md, "Known limitations").
# - the other measurements in this comment (hold, gain, pitch damping, actuator) were made without the
#   hand-over, most of them with the 1.0 tables (overshoot 11.1 deg at that time).
# - why the overshoot: the schedule makes the pitching moment neutral in alpha between 18.6 and 42 deg
#   (delta_tv(alpha) balances Cm at the trim speed), and the equilibria there (the vertical line of fig. 8)
#   are unstable (real eigenvalue +0.05 ... +0.2 /s: the flight path diverges at fixed pitch attitude), so
#   alpha runs up in about 17 s. On the way the nozzle's moment (thrust held: 110-120 kN m) and the
#   aerodynamic nose-down moment (proportional to V^2) cancel to within 1 %; V falls faster than along the
#   trims (77 against 80 m/s at alpha 35 deg) and the remaining ~1 kN m nose-up lifts theta from 19 to 31 deg
#   by alpha 40 deg, whereas the high-alpha trims are steep dives (at -18 deg: theta 4.9 deg, gamma -42.5
#   deg). Above the schedule's end (42 deg, nozzle held at 19.5 deg) the restoring moment at 62-70 m/s is
#   only 1-8 kN m, the nose needs ~10 s to come down 25 deg while the flight path keeps falling (gamma -10 ->
#   -43 deg), and alpha peaks at 55 deg without feedback. Pitch damping after the transition slows that
#   nose-down rotation, so every stabilising gain engaged at alpha >= 40 deg raises the overshoot:
#     gain (deg per deg/s)   0     -0.25  -0.5   -1     -2     -4     -8     -16
#     overshoot (deg)        7.7   9.4    11.1   13.8   16.1   16.9   17.1   27.4
#   (-0.5 engaged at 42, 45 or 50 deg instead: 11.2, 11.3, 11.3 deg; with the plain 240 s ramp: 12.4 deg
#   without feedback, 16.4 deg with -0.5 from 40 deg). Positive gains destabilise: +0.5 ends in an undamped
#   oscillation (alpha spread 9.8 deg over the last 10 s), +1 and +2 lose the high-alpha trim. Engaged
#   before the transition (alpha >= 19 deg, as the schedule takes over) the law instead holds the nose down
#   on the way up: -16 gives 6.4 deg with this input (with delta_stab resumed at 108 s, before alpha reaches
#   40 deg at 116.6 s) and 7.8 deg with the 240 s ramp; -0.5 gives 9.4 deg; not adopted, the paper deploys it
#   after the transition. The pitch-damping tables cannot close the gap either (model.table_scale over all
#   alpha, no feedback): Cm_adot x2, x4, x8: 6.8, 5.5, 4.6 deg; Cm_q x2, x4: 8.6, 9.9 deg.
#   Nor can the nozzle's actuator: a slower nozzle lags the schedule on the way up and lowers the overshoot
#   (lag 0.2, 0.5, 2 s: 8.9, 6.5, 5.3 deg; rate limit 2, 1 deg/s: 9.5, 5.1 deg), but the 0.05 s lag and
#   60 deg/s rate are kept, there being no data for a slower one.
# - the aileron pulse comes at t = 120 s, as delta_stab passes -8.8 deg, just beyond the wing-rock Hopf
#   point (-8.5 deg), where it grows into wing rock in the baseline (at t = 100 s, during the hold, the
#   outcome is the same: roll oscillation from t = 169.5 s against 165.7 s). In the scheduled run it comes
#   during the nose-down recovery (alpha 45.5 deg) and changes nothing (overshoot 1.9 deg either way).
# - the 150 s after the ramp let the baseline's departure develop; the scheduled run is settled (final
#   alpha 44.5 deg, spread < 0.01 deg over the last 10 s).
# - the baseline (schedule and feedback off) departs through wing rock and is not in a spin at the end of
#   the run with the present spin-region tables (rows T8d and T8e).
name: fig9_time_history
model: {order: 8, interpolation: cubic}
controls: {delta_stab: -2, delta_a: 0, delta_r: 0, thrust: 60000, delta_tv: 0}
start:
  trim: {alpha_guess_deg: 8}
schedules:
  - {control: delta_tv, state: alpha, table: ../results/fig7_tailor_schedule.csv}
simulate:
  t_end: 408
  sample_rate: 20
  rtol: 1.0e-8
  atol: 1.0e-10
  programs:
    # the two ramps add (programs of one control are summed): -2 -> -8 deg, held, then -8 -> -18 deg; two
    # ramps rather than one piecewise-linear table so that the closed loop runs as one compiled call
    - {control: delta_stab, ramp: {t0: 1, t1: 91, to: -8}}
    - {control: delta_stab, ramp: {t0: 112, t1: 262, from: 0, to: -10}}
    - {control: delta_a, pulse: {t: 120, duration: 1, amplitude: 2}}
  feedback:
    - {control: delta_tv, state: q, gain: -0.5, when: {state: alpha, op: ">=", value: 40, latch: true}}
    # the hand-over above the schedule's end (42 deg): -1 deg of nozzle per deg of alpha beyond it
    - {control: delta_tv, state: alpha, gain: -1, reference: 42,
       when: {state: alpha, op: ">=", value: 42, latch: false}}
  actuators:
    - {control: delta_tv, min: -22, max: 22, rate: 60, tau: 0.05}
    - {control: delta_stab, min: -21, max: 9}
  plots:
    states: [alpha, beta, p, r, V, phi, delta_stab, delta_tv]
    equilibria: ../results/fig8_scheduled.h5
output:
  h5: results/fig9_time_history.h5
