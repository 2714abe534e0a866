# Paper §6 / fig. 9: from the trim at delta_stab = -2 deg the stabilator is ramped to -18 deg (nose up)
# with a small aileron pulse as the lateral-directional trigger; delta_tv follows the fig7 schedule
# delta_tv(alpha) and a pitch-rate feedback q -> delta_tv is added. The nozzle has its +-22 deg travel and
# a 60 deg/s rate limit. Thrust is held at 60 kN. The baseline is the same input without the schedule and
# without the feedback (`f4bif simulate --no-schedules --no-feedback`). The ramp rate, trigger and gain
# are not given in the paper; they were chosen here by measuring T8a-e over variants (the outcome: the
# T8 rows of results/REPORT.md).
#
# Why these values (the high-alpha trims of this model are steep dives, gamma about -42 deg at
# delta_stab = -18 deg against +7 deg at the start, so most of the alpha rise is the flight path
# falling at nearly constant pitch attitude; the overshoot is the nose coming down late):
# - ramp over 240 s (0.067 deg/s): the paper asks for delta_stab to be (nearly) fixed while
#   18.6 < alpha < 40 deg; a slow ramp moves it only about 1 deg during the fast traverse. A hold at
#   -8 or -9 deg in a piecewise-linear table was worse here (alpha peaks 90-109 deg: the trim at the
#   top of the new branch is weakly attracting), and so were faster ramps (with the feedback below:
#   90 s: 16 deg overshoot, 180 s: 11 deg, 240 s: 8 deg, 300 s: 7.5 deg; with the former -8 deg per
#   deg/s from alpha 25 deg: 60 s: 31 deg, 90 s: 22 deg, 240 s: 13 deg).
# - feedback gain -16 deg per deg/s (delta_tv positive = nose up, so the law opposes q), engaged and
#   latched at alpha >= 19 deg, i.e. as the scheduled region (alpha >= 18.6 deg) is entered. Engaging
#   it after the transition (alpha >= 35 or 40 deg) was worse than no feedback at all (25-31 deg
#   against 25 deg without): by then the motion is the nose-down rotation back to the trim, which the
#   law opposes. A positive gain loses the high-alpha trim (final alpha about 29 deg). Gains -12 ...
#   -32 give 7-9 deg (the larger settle more slowly). Switching the law off above alpha 50 deg (a
#   second, unlatched law) gave 3.8 deg and an unlatched law for alpha <= 50 deg 3.2 deg; not adopted:
#   they fit the law to the measure, and unlatched thresholds near the trim chatter (runs stopped at
#   the switch limit). The 150 s after the ramp let the slow high-alpha oscillation settle so the
#   final alpha is the trim's (47.7 deg, spread 0.02 deg over the last 10 s).
# - the aileron pulse comes at t = 100 s, as delta_stab passes -8.6 deg, just beyond the wing-rock Hopf
#   point (-8.5 deg): a trigger given at t = 1 s has decayed long before the Hopf point is reached with
#   this slow ramp (with the lateral tables as recalibrated after commit 99116fe, the baseline then
#   showed no wing rock at all in 391 s). The scheduled run gets the same pulse early in its
#   transition (alpha about 20 deg); its outcome does not change (overshoot 7.8 deg either way).
# - the baseline (schedule and feedback off) spins only if its wing rock turns into a spin; with the
#   lateral tables of commit 99116fe it grew to |p| ~ 350 deg/s, |beta| ~ 26 deg and stayed a roll
#   oscillation for 90-300 s ramps, 150-300 s runs and 2-10 deg aileron pulses or doublets (that model's
#   wing-rock cycle has no torus bifurcation up to -21 deg, T2b). With the lateral tables under
#   recalibration after that commit the wing rock departed into a roll-yaw motion at alpha about 24 deg
#   (mean |r| 7-23 deg/s over the last 10 s, the same in 450 and 600 s runs), below the 30 deg a spin
#   needs. The outcome: rows T8d and T8e.
name: fig9_time_history
model: {order: 8, interpolation: cubic}
controls: {delta_stab: -2, delta_a: 0, delta_r: 0, thrust: 60000, delta_tv: 0}
start:
  trim: {alpha_guess_deg: 8}
schedules:
  - {control: delta_tv, state: alpha, table: ../results/fig7_tailor_schedule.csv}
simulate:
  t_end: 391
  sample_rate: 20
  rtol: 1.0e-8
  atol: 1.0e-10
  programs:
    - {control: delta_stab, ramp: {t0: 1, t1: 241, to: -18}}
    - {control: delta_a, pulse: {t: 100, duration: 1, amplitude: 2}}
  feedback:
    - {control: delta_tv, state: q, gain: -16, when: {state: alpha, op: ">=", value: 19, latch: true}}
  actuators:
    - {control: delta_tv, min: -22, max: 22, rate: 60, tau: 0.05}
    - {control: delta_stab, min: -21, max: 9}
  plots:
    states: [alpha, beta, p, r, V, phi, delta_stab, delta_tv]
    equilibria: ../results/fig8_scheduled.h5
output:
  h5: results/fig9_time_history.h5
