# F-4J-class mass, inertia and geometry (SI), and the flight condition of Lowenberg (1998).
# Mass and inertia: NASA CR-2144 (Heffley & Jewell 1972) F-4C values, as carried in the public
# AOS55/flyer-rs data/f4.yaml.
# The aerodynamic tables beside this file are a reconstruction, not the Mitchell et al. (1980) data.
name: F-4J-class (reconstruction)
mass: 17642.0            # kg (about 38,900 lb)
inertia:                 # kg m^2, body axes at the c.g.
  Ixx: 33898.0
  Iyy: 165669.0
  Izz: 189496.0
  Ixz: 2952.0
geometry:
  S: 49.239              # m^2, reference wing area (530 ft^2)
  b: 11.787              # m, span (38.67 ft)
  c: 4.889               # m, mean aerodynamic chord (16.04 ft)
nozzle:                  # thrust-vectoring nozzle (paper section 5), body axes from the c.g.
  x: -6.0                # m (6 m aft of the c.g.)
  z: 0.0                 # m (thrust line through the c.g.)
  travel_deg: 22.0       # +/- travel of delta_tv (reported, not enforced in f)
stabilator_travel_deg: [-21.0, 9.0]
condition:
  altitude_ft: 15000.0   # held constant; density from the ISA
  thrust: 60000.0        # N, default thrust
fixed_states:            # defaults for the states held by orders 7 and 5 (display units)
  V: 150.0               # m/s
  phi_deg: 0.0
  theta_deg: 0.0
sas:                     # order 10: yaw-rate washout feedback to the rudder (docs/model.md)
  yaw_rate_gain: 0.5     # rad of rudder per rad/s of washed-out yaw rate (times s)
  washout_tau: 1.0       # s
  actuator_tau: 0.05     # s
