# The F-4J-class reconstruction (the model of the case files, f4bif/model) in the f4bif aircraft format:
# the same 24 tables, read from the files the built-in model reads (f4bif/data/f4j/*.csv, one copy), the
# same numbers (f4bif/data/f4j/aircraft.yaml; tests/test_f4_declarative.py checks both against each other)
# and the same equations: wind-axis drag and lift, Cm_adot times alpha-dot from the alpha equation, ideal
# thrust vectoring 6 m aft of the c.g., orders 5, 7, 8 and 10 (docs/model.md).
format: f4bif-aircraft/1
name: f4
title: F-4J-class reconstruction (Lowenberg 1998 model, reconstructed tables)
provenance: >
  f4bif's reconstruction of an F-4J-class data set, calibrated to Lowenberg (1998); not the Mitchell,
  Johnston & Myers (1980) tables (docs/model.md). Mass and inertia: NASA CR-2144 (Heffley & Jewell 1972)
  F-4C values. Tables: f4bif/data/f4j (shared with the built-in F-4 model).

mass: 17642 kg
gravity: 9.80665 m/s^2
inertia: {Ixx: 33898 kg*m^2, Iyy: 165669 kg*m^2, Izz: 189496 kg*m^2, Ixz: 2952 kg*m^2}
geometry: {S: 49.239 m^2, b: 11.787 m, cbar: 4.889 m}
atmosphere: isa
cg: {reference: 0, parameter: xcg, default: 0}   # the tables are about the model's c.g.
parameters:                # the yaw damper of order 10 (docs/model.md)
  yaw_rate_gain: 0.5       # s: rad of rudder per rad/s of washed-out yaw rate
  washout_tau: 1.0         # s
  actuator_tau: 0.05       # s
condition: {altitude: 15000 ft, speed: 150 m/s}

controls:
  delta_stab: {unit: deg, travel: [-21, 9], role: pitch}    # stabilator, negative nose up
  delta_a:    {unit: deg, travel: [-30, 30], role: roll}
  delta_r:    {unit: deg, travel: [-30, 30], role: yaw}
  thrust:     {unit: N, travel: [0, 160000], default: 60000}
  delta_tv:   {unit: deg, travel: [-22, 22]}                # thrust-vectoring nozzle, positive nose up

# thrust a direct control, its line turned by delta_tv in the x-z plane at the nozzle 6 m aft
engine: {model: thrust, control: thrust, nozzle: {x: -6 m, z: 0 m, deflection: delta_tv}}

# natural cubic splines in alpha (and beta for Cl_beta), no extrapolation: alpha -90 ... 110 deg,
# beta -30 ... 30 deg. Each entry has the axes of its CSV (tests/test_f4_declarative.py checks it): a
# table in alpha and a second variable (columns beta_deg=, delta_stab_deg=, phat= or rhat=) is written
# like Cl_beta, e.g. `Cn_r: {file: ..., layout: wide, axes: {alpha: deg, delta_stab: deg}, ...}` or
# `axes: {alpha: deg, rhat: 1}`; its term in `aerodynamics` stays as it is.
tables:
  CL_0: {file: ../../f4j/CL_0.csv, axes: {alpha: deg}, interpolation: cubic}
  CL_de: {file: ../../f4j/CL_de.csv, axes: {alpha: deg}, interpolation: cubic}
  CL_q: {file: ../../f4j/CL_q.csv, axes: {alpha: deg}, interpolation: cubic}
  CD_0: {file: ../../f4j/CD_0.csv, axes: {alpha: deg}, interpolation: cubic}
  CD_de: {file: ../../f4j/CD_de.csv, axes: {alpha: deg}, interpolation: cubic}
  CY_beta: {file: ../../f4j/CY_beta.csv, axes: {alpha: deg}, interpolation: cubic}
  CY_da: {file: ../../f4j/CY_da.csv, axes: {alpha: deg}, interpolation: cubic}
  CY_dr: {file: ../../f4j/CY_dr.csv, axes: {alpha: deg}, interpolation: cubic}
  CY_p: {file: ../../f4j/CY_p.csv, axes: {alpha: deg}, interpolation: cubic}
  CY_r: {file: ../../f4j/CY_r.csv, axes: {alpha: deg}, interpolation: cubic}
  Cl_beta: {file: ../../f4j/Cl_beta.csv, layout: wide, axes: {alpha: deg, beta: deg}, interpolation: cubic}
  Cl_da: {file: ../../f4j/Cl_da.csv, axes: {alpha: deg}, interpolation: cubic}
  Cl_dr: {file: ../../f4j/Cl_dr.csv, axes: {alpha: deg}, interpolation: cubic}
  Cl_p: {file: ../../f4j/Cl_p.csv, layout: wide, axes: {alpha: deg, phat: "1"}, interpolation: cubic}
  Cl_r: {file: ../../f4j/Cl_r.csv, axes: {alpha: deg}, interpolation: cubic}
  Cm_0: {file: ../../f4j/Cm_0.csv, axes: {alpha: deg}, interpolation: cubic}
  Cm_de: {file: ../../f4j/Cm_de.csv, axes: {alpha: deg}, interpolation: cubic}
  Cm_q: {file: ../../f4j/Cm_q.csv, axes: {alpha: deg}, interpolation: cubic}
  Cm_adot: {file: ../../f4j/Cm_adot.csv, axes: {alpha: deg}, interpolation: cubic}
  Cn_beta: {file: ../../f4j/Cn_beta.csv, axes: {alpha: deg}, interpolation: cubic}
  Cn_da: {file: ../../f4j/Cn_da.csv, axes: {alpha: deg}, interpolation: cubic}
  Cn_dr: {file: ../../f4j/Cn_dr.csv, axes: {alpha: deg}, interpolation: cubic}
  Cn_p: {file: ../../f4j/Cn_p.csv, axes: {alpha: deg}, interpolation: cubic}
  Cn_r: {file: ../../f4j/Cn_r.csv, layout: wide, axes: {alpha: deg, rhat: "1"}, interpolation: cubic}

aerodynamics:
  axes: wind               # CD along the airspeed, CL normal to it in the plane of symmetry, CY body y
  coefficients:
    CL: [CL_0, {table: CL_de, times: [delta_stab]}, {table: CL_q, times: [qhat]}]
    CD: [CD_0, {table: CD_de, times: [delta_stab]}]
    CY: [{table: CY_beta, times: [beta]}, {table: CY_da, times: [delta_a]}, {table: CY_dr, times: [delta_r]},
         {table: CY_p, times: [phat]}, {table: CY_r, times: [rhat]}]
    Cl: [{table: Cl_beta, times: [beta]}, {table: Cl_da, times: [delta_a]}, {table: Cl_dr, times: [delta_r]},
         {table: Cl_p, times: [phat]}, {table: Cl_r, times: [rhat]}]
    Cm: [Cm_0, {table: Cm_de, times: [delta_stab]}, {table: Cm_q, times: [qhat]},
         {table: Cm_adot, times: [alphadot_hat]}]
    Cn: [{table: Cn_beta, times: [beta]}, {table: Cn_da, times: [delta_a]}, {table: Cn_dr, times: [delta_r]},
         {table: Cn_p, times: [phat]}, {table: Cn_r, times: [rhat]}]

# order 10: yaw-rate washout to the rudder through a first-order actuator
states:
  r_washout:               # w' = (r - w)/washout_tau
    unit: rad/s
    mirror: true
    lag: {tau: washout_tau, input: [{times: [r/1rad/s]}]}
  delta_r_act:             # rudder position: (delta_r + K (r - w) - delta_r_act)/actuator_tau
    unit: rad
    mirror: true
    replaces: delta_r
    lag:
      tau: actuator_tau
      input:
        - {times: [delta_r]}
        - {times: [yaw_rate_gain, r/1rad/s]}
        - {constant: -1, times: [yaw_rate_gain, r_washout/1rad/s]}

orders:
  8: {states: [p, q, r, alpha, beta, V, phi, theta]}
  7: {states: [p, q, r, alpha, beta, phi, theta], held: {V: 150 m/s}}
  5: {states: [p, q, r, alpha, beta], held: {V: 150 m/s, phi: 0 deg, theta: 0 deg}}
  10: {states: [p, q, r, alpha, beta, V, phi, theta, r_washout, delta_r_act]}
