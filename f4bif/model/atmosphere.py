"""International Standard Atmosphere (troposphere, 1976 US Standard constants): density at a geometric altitude."""

from __future__ import annotations

G0 = 9.80665            # m/s^2, standard gravity (also the model's constant g)
R_AIR = 287.05287       # J/(kg K), specific gas constant of dry air
T0 = 288.15             # K, sea-level temperature
P0 = 101325.0           # Pa, sea-level pressure
LAPSE = 0.0065          # K/m, tropospheric lapse rate
R_EARTH = 6356766.0     # m, effective Earth radius for geopotential height
TROPOPAUSE = 11000.0    # m, geopotential
FT = 0.3048             # m per foot


def geopotential_height(h_geometric: float) -> float:
    """Geopotential height H = r0 h / (r0 + h) in metres."""
    return R_EARTH * h_geometric / (R_EARTH + h_geometric)


def isa(h_geometric: float) -> tuple[float, float, float]:
    """(temperature K, pressure Pa, density kg/m^3) at a geometric altitude in the troposphere."""
    h = float(h_geometric)
    H = geopotential_height(h)
    if not (-5000.0 <= H <= TROPOPAUSE):
        raise ValueError(f"altitude {h} m is outside the troposphere model (-5 km ... 11 km geopotential)")
    T = T0 - LAPSE * H
    p = P0 * (T / T0) ** (G0 / (R_AIR * LAPSE))
    return T, p, p / (R_AIR * T)


def density(h_geometric: float) -> float:
    """ISA air density in kg/m^3 at a geometric altitude in metres (0.7711 at 15,000 ft)."""
    return isa(h_geometric)[2]

