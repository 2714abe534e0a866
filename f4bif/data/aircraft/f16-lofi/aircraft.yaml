# F-16 low-fidelity model: the Stevens & Lewis tables (after NASA TP-1538) in the f4bif aircraft format.
# Numbers only; the build-up below is the one the tables' own headers describe (docs/f16.md).
format: f4bif-aircraft/1
name: f16-lofi
title: F-16 low-fidelity model (Stevens & Lewis tables, after NASA TP-1538)
provenance: >
  Table values of the F-16 model in Stevens, Lewis & Johnson, Aircraft Control and Simulation (3rd ed., Wiley
  2015), which derives it from NASA TP-1538 (Nguyen et al., 1979). Taken from public transcriptions and
  cross-checked cell by cell (sources and every disagreement: docs/f16.md); numbers only, no code or text of
  the book. Mass: the weight the book's check cases actually use (20,490.446 lbf, m = 636.94 slug).

weight: 20490.446 lbf
gravity: 32.17 ft/s^2
inertia: {Ixx: 9496 slug*ft^2, Iyy: 55814 slug*ft^2, Izz: 63100 slug*ft^2, Ixz: 982 slug*ft^2}
geometry: {S: 300 ft^2, b: 30 ft, cbar: 11.32 ft}
atmosphere: stevens-lewis-f16
cg:
  reference: 0.35        # moment reference of every table, fraction of cbar, positive aft
  parameter: xcg         # the c.g. position (fraction of cbar, positive aft) is this parameter
  default: 0.35          # S&L nominal
condition: {altitude: 0 ft, speed: 502 ft/s}

controls:
  throttle: {unit: "1", travel: [0, 1], default: 0}
  delta_e:  {unit: deg, travel: [-25, 25], rate: 60 deg/s, role: pitch}    # elevator, + trailing edge down
  delta_a:  {unit: deg, travel: [-21.5, 21.5], rate: 80 deg/s, role: roll}  # aileron, + gives left roll
  delta_r:  {unit: deg, travel: [-30, 30], rate: 120 deg/s, role: yaw}     # rudder, + gives nose left

engine:
  model: stevens-lewis
  control: throttle
  thrust: {idle: T_idle, military: T_mil, maximum: T_max}
  gearing: {break: 0.77, slope_low: 64.94, slope_high: 217.38, offset_high: -117.38}
  lag: {rate: 5 1/s, military: 50, target_above: 60, target_below: 40,
        rtau_dp1: 25, rtau_dp2: 50, rtau_near: 1.0, rtau_far: 0.1, rtau_slope: -0.036, rtau_intercept: 1.9}
  angular_momentum: 160 slug*ft^2/s

# Book interpolation: linear in each axis, extrapolating linearly from the end intervals.
tables:
  CX:  {file: CX.csv, axes: {alpha: deg, delta_e: deg}, interpolation: linear, extrapolate: linear,
        provenance: "S&L CX(alpha, de) (NASA TP-1538 via Stevens & Lewis); sources A-F agree"}
  CZ0: {file: CZ.csv, axes: {alpha: deg}, interpolation: linear, extrapolate: linear,
        provenance: "S&L CZ(alpha); alpha 5 and 20 as in A, C, D, E, F (B differs)"}
  CM:  {file: CM.csv, axes: {alpha: deg, delta_e: deg}, interpolation: linear, extrapolate: linear,
        provenance: "S&L CM(alpha, de); sources agree"}
  Cl0: {file: Cl.csv, axes: {alpha: deg, abs(beta): deg}, interpolation: linear, extrapolate: linear,
        provenance: "S&L rolling moment CL(alpha, |beta|), book variant (sources A, E, F); see Cl0_morelli"}
  Cl0_morelli: {file: Cl_variant_morelli.csv, axes: {alpha: deg, abs(beta): deg}, interpolation: linear,
        extrapolate: linear, provenance: "Morelli/DAVE-ML/AeroBench variant of Cl0 (B, C, D); not used"}
  Cn0: {file: Cn.csv, axes: {alpha: deg, abs(beta): deg}, interpolation: linear, extrapolate: linear,
        provenance: "S&L CN(alpha, |beta|); sources agree"}
  DLDA: {file: DLDA.csv, axes: {alpha: deg, beta: deg}, interpolation: linear, extrapolate: linear,
        provenance: "S&L DLDA(alpha, beta); sources agree"}
  DLDR: {file: DLDR.csv, axes: {alpha: deg, beta: deg}, interpolation: linear, extrapolate: linear,
        provenance: "S&L DLDR(alpha, beta); cell (30, -10) = -0.002 (A, B, E, F; C, D have 0)"}
  DNDA: {file: DNDA.csv, axes: {alpha: deg, beta: deg}, interpolation: linear, extrapolate: linear,
        provenance: "S&L DNDA(alpha, beta); cell (35, -20) = 0.016 (B, C, D, E; A, F have 0.015), uncertain"}
  DNDR: {file: DNDR.csv, axes: {alpha: deg, beta: deg}, interpolation: linear, extrapolate: linear,
        provenance: "S&L DNDR(alpha, beta); sources agree"}
  CXq: {file: damping.csv, column: CXq, axes: {alpha: deg}, interpolation: linear, extrapolate: linear,
        provenance: "S&L damping D(1); CXq(-5) = -0.110 (E has +0.110)"}
  CYr: {file: damping.csv, column: CYr, axes: {alpha: deg}, interpolation: linear, extrapolate: linear,
        provenance: "S&L damping D(2)"}
  CYp: {file: damping.csv, column: CYp, axes: {alpha: deg}, interpolation: linear, extrapolate: linear,
        provenance: "S&L damping D(3); CYp(45) = -0.227, Morelli correction of the print's -2.27"}
  CZq: {file: damping.csv, column: CZq, axes: {alpha: deg}, interpolation: linear, extrapolate: linear,
        provenance: "S&L damping D(4)"}
  Clr: {file: damping.csv, column: Clr, axes: {alpha: deg}, interpolation: linear, extrapolate: linear,
        provenance: "S&L damping D(5)"}
  Clp: {file: damping.csv, column: Clp, axes: {alpha: deg}, interpolation: linear, extrapolate: linear,
        provenance: "S&L damping D(6)"}
  Cmq: {file: damping.csv, column: Cmq, axes: {alpha: deg}, interpolation: linear, extrapolate: linear,
        provenance: "S&L damping D(7); Cmq(-5) = -5.40, Morelli correction of the print's -0.540"}
  Cnr: {file: damping.csv, column: Cnr, axes: {alpha: deg}, interpolation: linear, extrapolate: linear,
        provenance: "S&L damping D(8)"}
  Cnp: {file: damping.csv, column: Cnp, axes: {alpha: deg}, interpolation: linear, extrapolate: linear,
        provenance: "S&L damping D(9)"}
  # engine: altitude index held in the last interval above 50,000 ft and Mach above 1 (the book code);
  # below h = 0 or M = 0 the tables are not defined and a lookup is refused.
  T_idle: {file: thrust.csv, column: idle_lbf, axes: {h: ft, mach: "1"}, unit: lbf, interpolation: linear,
        extrapolate: above, provenance: "S&L idle thrust; (10000 ft, M 0.6) = -710 (A, D, F; B has -170)"}
  T_mil: {file: thrust.csv, column: mil_lbf, axes: {h: ft, mach: "1"}, unit: lbf, interpolation: linear,
        extrapolate: above, provenance: "S&L military thrust; sources agree"}
  T_max: {file: thrust.csv, column: max_lbf, axes: {h: ft, mach: "1"}, unit: lbf, interpolation: linear,
        extrapolate: above, provenance: "S&L maximum thrust; three cells as A, B (D differs)"}

aerodynamics:
  axes: body
  coefficients:
    CX:
      - CX
      - {table: CXq, times: [qhat]}
    CY:
      - {constant: -0.02, times: [beta/1deg]}
      - {constant: 0.021, times: [delta_a/20deg]}
      - {constant: 0.086, times: [delta_r/30deg]}
      - {table: CYr, times: [rhat]}
      - {table: CYp, times: [phat]}
    CZ:
      - CZ0
      - {table: CZ0, constant: -1, times: [beta/57.3deg, beta/57.3deg]}
      - {constant: -0.19, times: [delta_e/25deg]}
      - {table: CZq, times: [qhat]}
    Cl:
      - {table: Cl0, times: [sign(beta)]}
      - {table: DLDA, times: [delta_a/20deg]}
      - {table: DLDR, times: [delta_r/30deg]}
      - {table: Clr, times: [rhat]}
      - {table: Clp, times: [phat]}
    Cm:
      - CM
      - {table: Cmq, times: [qhat]}
    Cn:
      - {table: Cn0, times: [sign(beta)]}
      - {table: DNDA, times: [delta_a/20deg]}
      - {table: DNDR, times: [delta_r/30deg]}
      - {table: Cnr, times: [rhat]}
      - {table: Cnp, times: [phat]}

# The rounded constants of the book's code (used only with constants=rounded, e.g. `f4bif rhs --constants
# rounded`): they differ from the exact inertia values by up to 3e-4 (relative) and reproduce the published
# check values to more digits. The default model uses the exact inertia and mass above.
rounded_constants:
  inverse_mass: 1.57e-3 1/slug
  c1: -0.770
  c2: 0.02755
  c3: 1.055e-4 1/slug/ft^2
  c4: 1.642e-6 1/slug/ft^2
  c5: 0.9604
  c6: 1.759e-2
  c7: 1.792e-5 1/slug/ft^2
  c8: -0.7336
  c9: 1.587e-5 1/slug/ft^2
