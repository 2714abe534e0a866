"""Draft knot lists (alpha in degrees, value per radian) of the 24 reconstructed F-4J-class coefficients."""

from __future__ import annotations

# Version of the reconstruction written into every CSV header. Bump when a knot changes.
VERSION = "0.7-draft"

# Each curve: list of (alpha_deg, value). Interpolated shape-preservingly (PCHIP) between knots,
# then sampled every 2 deg from -90 to 110 deg into the CSV tables. Values per radian of deflection or
# of the non-dimensional rate (p b/2V, q c/2V, r b/2V, alpha_dot c/2V); static terms dimensionless.
# Sources of each shape: docs/reconstruction.md.
KNOTS: dict[str, list[tuple[float, float]]] = {
    # ---- lift (wind axes) --------------------------------------------------------------------------
    "CL_0": [(-90, 0), (-80, -0.2), (-70, -0.4), (-60, -0.57), (-50, -0.7), (-40, -0.8), (-30, -0.83),
             (-20, -0.75), (-10, -0.42), (-5, -0.17), (0, 0.08), (5, 0.33), (10, 0.58), (15, 0.8),
             (20, 0.97), (25, 1.07), (30, 1.12), (35, 1.12), (40, 1.08), (45, 1.02), (50, 0.94), (55, 0.85),
             (60, 0.75), (70, 0.52), (80, 0.27), (90, 0), (100, -0.25), (110, -0.45)],
    "CL_de": [(-90, 0.05), (-60, 0.12), (-40, 0.25), (-20, 0.36), (0, 0.4), (20, 0.38), (30, 0.33),
              (40, 0.25), (50, 0.18), (60, 0.12), (90, 0.05), (110, 0.03)],
    "CL_q": [(-90, 1), (-40, 2.5), (-20, 3.5), (0, 4), (20, 4), (40, 2.5), (60, 1.5), (90, 1), (110, 1)],
    # ---- drag (wind axes) --------------------------------------------------------------------------
    "CD_0": [(-90, 1.92), (-80, 1.9), (-70, 1.85), (-60, 1.75), (-50, 1.55), (-40, 1.25), (-30, 0.85),
             (-20, 0.4), (-10, 0.12), (-5, 0.05), (0, 0.03), (5, 0.05), (10, 0.12), (15, 0.25), (20, 0.45),
             (25, 0.72), (30, 1), (35, 1.22), (40, 1.42), (45, 1.58), (50, 1.72), (60, 1.9), (70, 2),
             (80, 2.05), (90, 2.06), (100, 2.02), (110, 1.92)],
    "CD_de": [(-90, -0.08), (-60, -0.18), (-40, -0.2), (-20, -0.12), (0, 0), (20, 0.15), (40, 0.25),
              (60, 0.2), (90, 0.1), (110, 0.06)],
    # ---- side force (body axes) --------------------------------------------------------------------
    "CY_beta": [(-90, -0.45), (-60, -0.55), (-30, -0.68), (0, -0.7), (20, -0.75), (40, -0.7), (60, -0.6),
                (90, -0.45), (110, -0.4)],
    "CY_da": [(-90, 0), (-40, -0.005), (0, -0.015), (20, -0.015), (40, -0.008), (60, 0), (110, 0)],
    "CY_dr": [(-90, 0.01), (-50, 0.03), (-20, 0.1), (0, 0.12), (25, 0.11), (40, 0.06), (55, 0.02),
              (70, 0.01), (110, 0)],
    "CY_p": [(-90, 0), (-40, -0.05), (-20, -0.05), (0, 0.05), (20, 0.15), (40, 0.1), (60, 0.03), (90, 0),
             (110, 0)],
    "CY_r": [(-90, 0.05), (-60, 0.15), (-30, 0.4), (0, 0.6), (20, 0.55), (40, 0.4), (60, 0.2), (90, 0.05),
             (110, 0.03)],
    # ---- rolling moment (body axes) ----------------------------------------------------------------
    # Cl_beta at beta = 0; the beta dependence of the 2-D table is CL_BETA_GROWTH below.
    "Cl_beta": [(-90, 0.04), (-60, 0.1), (-40, 0.15), (-25, 0.12), (-10, 0.03), (0, -0.15), (5, -0.5),
                (10, -0.88), (15, -0.8), (20, -1.1), (25, -1.1), (30, -0.95), (40, -0.7), (50, -0.55),
                (60, -0.42), (70, -0.3), (90, -0.18), (110, -0.12)],
    "Cl_da": [(-90, 0), (-60, 0.005), (-30, 0.025), (0, 0.045), (20, 0.035), (35, 0.015), (60, 0.005),
              (90, 0), (110, 0)],
    "Cl_dr": [(-90, 0), (-50, 0.002), (-20, 0.008), (0, 0.01), (25, 0.008), (50, 0.002), (70, 0), (110, 0)],
    "Cl_p": [(-90, -0.18), (-70, -0.18), (-55, -0.15), (-40, -0.15), (-20, -0.12), (-10, -0.32), (0, -0.35),
             (10, -0.3), (15, -0.18), (20, -0.02), (25, 0.08), (30, 0.08), (35, 0.04), (40, -0.05),
             (45, -0.15), (50, -0.22), (60, 0.05), (70, 0.03), (90, -0.02), (110, -0.1)],
    "Cl_r": [(-90, 0), (-55, -0.05), (-30, -0.15), (-20, -0.1), (-10, -0.02), (0, 0.05), (10, 0.12),
             (20, 0.25), (30, 0.3), (40, 0.2), (50, 0.05), (60, -0.05), (90, -0.05), (110, -0.03)],
    # ---- pitching moment (body axes) ---------------------------------------------------------------
    "Cm_0": [(-90, 0.44), (-70, 0.42), (-55, 0.39), (-40, 0.34), (-30, 0.3), (-20, 0.25), (-10, 0.18),
             (0, 0.1), (10, 0), (15, -0.058), (20, -0.093), (25, -0.15), (30, -0.23), (35, -0.245),
             (40, -0.26), (45, -0.32), (50, -0.36), (55, -0.4), (60, -0.42), (70, -0.46), (80, -0.5),
             (90, -0.53), (100, -0.54), (110, -0.53)],
    "Cm_de": [(-90, -0.12), (-70, -0.17), (-50, -0.3), (-30, -0.5), (-10, -0.62), (0, -0.62), (10, -0.62),
              (20, -0.6), (25, -0.46), (30, -0.41), (40, -0.4), (50, -0.34), (60, -0.27), (70, -0.2),
              (90, -0.13), (110, -0.1)],
    "Cm_q": [(-90, -4), (-60, -5), (-30, -6), (0, -6), (20, -7), (40, -8), (60, -6), (90, -4), (110, -4)],
    "Cm_adot": [(-90, -0.5), (-40, -1), (0, -2), (20, -2), (40, -1), (90, -0.5), (110, -0.5)],
    # ---- yawing moment (body axes) -----------------------------------------------------------------
    "Cn_beta": [(-90, -0.02), (-70, -0.04), (-55, -0.05), (-40, -0.02), (-30, 0.03), (-20, 0.08),
                (-10, 0.11), (0, 0.12), (10, 0.11), (15, 0.07), (20, 0), (25, -0.06), (30, -0.07),
                (35, -0.03), (40, 0.04), (45, 0.08), (50, 0.05), (55, -0.01), (60, -0.04), (70, -0.05),
                (80, -0.04), (90, -0.02), (100, 0), (110, 0.01)],
    "Cn_da": [(-90, 0), (-50, -0.01), (-20, -0.004), (0, 0.002), (15, 0), (20, -0.006), (40, -0.02),
              (55, -0.025), (70, -0.015), (90, -0.005), (110, 0)],
    "Cn_dr": [(-90, -0.003), (-50, -0.02), (-25, -0.06), (0, -0.074), (25, -0.07), (40, -0.04), (55, -0.01),
              (70, -0.003), (110, -0.003)],
    "Cn_p": [(-90, 0), (-55, -0.02), (-30, 0.02), (-10, 0), (0, -0.01), (10, -0.03), (20, -0.06),
             (30, -0.04), (40, 0.02), (50, 0.04), (60, 0.02), (90, 0), (110, 0)],
    "Cn_r": [(-90, -0.02), (-70, 0.04), (-60, 0.05), (-55, 0), (-50, -0.06), (-40, -0.12), (-30, -0.25),
             (-20, -0.3), (-10, -0.3), (0, -0.3), (10, -0.32), (20, -0.35), (30, -0.35), (40, -0.3),
             (50, -0.15), (55, -0.05), (60, 0.05), (70, 0.1), (80, -0.04), (90, -0.08), (110, -0.05)],
}

# Growth of the dihedral effect with sideslip: Cl_beta(alpha, beta) = Cl_beta(alpha) * (1 + K(alpha) s(beta)),
# s(beta) = (beta/BETA_REF)^2 / (1 + (beta/BETA_REF)^2), even in beta.
# K < 0: the dihedral effect saturates at large |beta|; below K = -8/9 the rolling moment Cl_beta*beta peaks
# (K = -0.95: at |beta| = 1.13 BETA_REF_DEG) and falls to a minimum at 3.96 BETA_REF_DEG.
# BETA_REF_DEG was 10 up to reconstruction 0.9, 7 from 1.0 (fit 7, docs/reconstruction.md).
BETA_REF_DEG = 7.0
CL_BETA_GROWTH: list[tuple[float, float]] = [(-90, 0.0), (-20, 0.0), (0, 0.0), (10, -0.2), (20, -0.5),
                                             (30, -0.5), (40, -0.3), (60, 0.0), (110, 0.0)]

# Increments in a second variable: a coefficient X becomes the 2-D table
#     X(alpha, s) = X0(alpha) + D(alpha) g(s)
# with X0 its curve in KNOTS (for Cl_beta its beta-dependent form above), D a knot curve in alpha (same
# units as X) and g a dimensionless shape in s, both PCHIP through their knots, sampled on ALPHA_GRID_DEG x
# `grid`. Each entry, keyed by the coefficient:
#     "variable": "beta" | "delta_stab" | "phat" | "rhat"   (the table's second variable)
#     "grid":     the s values of the table's columns (deg for beta and delta_stab, the rate itself for
#                 phat and rhat), strictly increasing, covering the interval the table loader asks for
#     "D":        [(alpha_deg, value), ...] covering -90 ... 110 deg
#     "g":        [(s, value), ...] covering the grid
# An entry keyed "<coefficient>.<variable>" (e.g. "Cl_p.beta") is instead the increment table
# `<coefficient>.<variable>.csv`, D(alpha) g(s) with s that variable, which the model adds to the
# coefficient's table (one table in alpha and one second variable): X(alpha, s1, s2) = X(alpha, s1) +
# D(alpha) g(s2). Its "variable" may be left out (the key names it) and must differ from the second variable
# of the coefficient's own table; its curves are "<coefficient>.<variable>.D" and "<coefficient>.<variable>.g".
# The fitted values (fitted_knots.json) address the curves as "<coefficient>.D" and "<coefficient>.g".


def _even(half: list[tuple[float, float]]) -> list[tuple[float, float]]:
    """Knots of an even shape g(s) = g(-s) from its half s >= 0 (which starts at s = 0)."""
    return [(-s, v) for s, v in reversed(half[1:])] + half


# Rate-nonlinear moments of the spin (rotary-balance character; docs/reconstruction.md "Reconstruction 2.0:
# the spin region"). Each g is even with g(0) = 0, so the symmetric branches (phat = rhat = 0) keep the 1-D
# rate derivatives exactly; each grid is the knot list of its g, so the sampled tables are exactly even.
# Cn_r(alpha, rhat): over alpha 40-65 deg the yawing moment propels the rotation at moderate spin rates
# (g > 0 for |rhat| < 0.12) and damping returns at high rates (g < 0); the same from the stall (16-38 deg, the
# departure into the spin of the fig. 9 baseline, docs/reconstruction.md); the damping's return at high rates
# over 65-90 deg makes the flat spin's alpha depend on its spin rate, hence on delta_stab.
_CN_R_G = _even([(0.0, 0.0), (0.015, 0.1875), (0.03, 0.5), (0.045, 0.8125), (0.06, 1.0), (0.075, 0.9025),
                 (0.09, 0.7), (0.105, 0.3667), (0.12, 0.0), (0.14, -0.3323), (0.16, -0.6), (0.18, -0.8221),
                 (0.2, -1.0), (0.225, -1.1775), (0.25, -1.3), (0.3, -1.4268), (0.35, -1.5), (0.42, -1.5656),
                 (0.5, -1.6), (0.7, -1.6), (1.0, -1.6)])
# Cl_p(alpha, phat): over alpha 42-52 deg the stalled wing's roll damping is lost (autorotative rolling
# moment) once the roll component of the spin exceeds |phat| = 0.04.
_CL_P_G = _even([(0.0, 0.0), (0.02, 0.0), (0.035, 0.0), (0.045, 0.1), (0.055, 0.35), (0.065, 0.65), (0.075, 0.88),
                 (0.085, 0.98), (0.1, 1.0), (0.12, 1.0), (0.15, 1.0), (0.2, 1.0), (0.3, 1.0), (0.5, 1.0),
                 (1.0, 1.0)])
INCREMENTS_2D: dict[str, dict] = {
    "Cn_r": {
        "variable": "rhat",
        "grid": [s for s, _ in _CN_R_G],
        "D": [(-90, 0.0), (14, 0.0), (16, 0.2), (18, 0.7), (20, 1.3), (22, 1.7), (26, 1.8), (30, 1.5), (34, 1.0),
              (38, 0.6), (40, 0.5), (44, 0.6), (48, 0.36), (52, 0.2), (56, 0.2), (60, 0.25), (65, 0.13), (70, 0.17),
              (75, 0.17), (90, 0.11), (110, 0.0)],
        "g": _CN_R_G,
    },
    "Cl_p": {
        "variable": "phat",
        "grid": [s for s, _ in _CL_P_G],
        "D": [(-90, 0.0), (35, 0.0), (38, 0.09), (40, 0.17), (42, 0.23), (46, 0.22), (48, 0.18), (50, 0.1),
              (52, 0.05), (56, 0.0), (110, 0.0)],
        "g": _CL_P_G,
    },
}

# What each coefficient multiplies (the CSV `multiplies` header); units are "1" (static) or "1/rad".
MULTIPLIES: dict[str, str] = {
    "CL_0": "-", "CD_0": "-", "Cm_0": "-",
    "CL_de": "delta_stab", "CD_de": "delta_stab", "Cm_de": "delta_stab",
    "CL_q": "q c/2V", "Cm_q": "q c/2V", "Cm_adot": "alpha_dot c/2V",
    "CY_beta": "beta", "Cl_beta": "beta", "Cn_beta": "beta",
    "CY_da": "delta_a", "Cl_da": "delta_a", "Cn_da": "delta_a",
    "CY_dr": "delta_r", "Cl_dr": "delta_r", "Cn_dr": "delta_r",
    "CY_p": "p b/2V", "Cl_p": "p b/2V", "Cn_p": "p b/2V",
    "CY_r": "r b/2V", "Cl_r": "r b/2V", "Cn_r": "r b/2V",
}
UNITS: dict[str, str] = {n: ("1" if m == "-" else "1/rad") for n, m in MULTIPLIES.items()}

NAMES: tuple[str, ...] = tuple(KNOTS)
