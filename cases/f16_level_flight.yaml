name: f16_level_flight
description: >
  F-16 low-fidelity model: wings-level trims at sea level, xcg 0.35, continued in the airspeed with the
  throttle, alpha and the elevator as unknowns (Stevens & Lewis Table 3.6-2 conditions); power held at its
  commanded value as in the book's trims. Run by `make f16` (f4bif.figures.f16_study).
model:
  aircraft: f16-lofi
  altitude: 0 ft
  params: {xcg: 0.35}
start:
  trim: {speed: 502 ft/s, gamma: 0}
output: {dir: results}
