"""Engines of an aircraft definition: thrust as a direct control, or the Stevens & Lewis engine (thrust
tables over altitude and Mach, throttle-to-power gearing, first-order power lag). Complex-step safe:
branches are chosen on real parts, values keep their imaginary parts."""

from __future__ import annotations

import numpy as np

from f4bif.aircraft.definition import Definition


def _re(x) -> float:
    return float(np.real(x))


class Engine:
    """Thrust (N, along +x body through the c.g.), commanded power and power-lag rate of a definition."""

    def __init__(self, d: Definition):
        self.spec = d.engine
        self.model = d.engine.model
        self.control = d.engine.control
        self.has_lag = self.model == "stevens-lewis"
        if self.has_lag:
            self.t_idle, self.t_mil, self.t_max = (d.tables[d.engine.tables[k]]
                                                   for k in ("idle", "military", "maximum"))

    def commanded_power(self, throttle):
        """Percent of the S&L power scale (MIL = `lag.military`, MAX = 100) for a throttle 0 ... 1."""
        g = self.spec.gearing
        if _re(throttle) <= g["break"]:
            return g["slope_low"] * throttle
        return g["slope_high"] * throttle + g["offset_high"]

    def _rtau(self, dp):
        lag = self.spec.lag
        if _re(dp) <= lag["rtau_dp1"]:
            return lag["rtau_near"] + 0.0 * dp
        if _re(dp) >= lag["rtau_dp2"]:
            return lag["rtau_far"] + 0.0 * dp
        return lag["rtau_intercept"] + lag["rtau_slope"] * dp

    def power_rate(self, power, throttle):
        """d power / dt (percent per s) of the lag towards the commanded power."""
        lag = self.spec.lag
        mil = lag["military"]
        pc = self.commanded_power(throttle)
        if _re(pc) >= mil:
            if _re(power) >= mil:
                p2, k = pc, lag["rate"]
            else:
                p2 = lag["target_above"]
                k = self._rtau(p2 - power)
        else:
            if _re(power) >= mil:
                p2, k = lag["target_below"], lag["rate"]
            else:
                p2 = pc
                k = self._rtau(pc - power)
        return k * (p2 - power)

    def thrust(self, power, h, mach, controls: dict):
        """Thrust in N: the direct control, or the S&L tables at (h, mach) blended by power (percent)."""
        if not self.has_lag:
            return controls[self.control]
        mil = self.spec.lag["military"]
        idle = self.t_idle(h, mach)
        tmil = self.t_mil(h, mach)
        if _re(power) < mil:
            return idle + (tmil - idle) * power / mil
        tmax = self.t_max(h, mach)
        return tmil + (tmax - tmil) * (power - mil) / (100.0 - mil)
