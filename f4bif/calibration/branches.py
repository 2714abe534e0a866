"""Name equilibrium branches as the paper does (A trim, C steep spin, D flat spin, E autorotation, I inverted spin)."""

from __future__ import annotations

import numpy as np

from f4bif.results import Branch

SYMMETRIC_TOL = 1e-6        # rad, rad/s: |p|, |r|, |beta|, |phi| below this on every point -> symmetric branch
SLOW_RATE = 5.0 * np.pi / 180   # rad/s: rotating branches turn faster than this somewhere
NAMES = {"A": "symmetric (trim) branch", "C": "steep spin", "D": "flat spin", "E": "autorotation",
         "I": "inverted spin", "S": "slow turning flight (banked, near-symmetric)"}
ORDER = "ACDEIS"


def _col(b: Branch, name: str) -> np.ndarray:
    return b.states[:, list(b.state_names).index(name)]


def is_symmetric(b: Branch) -> bool:
    lat = [n for n in ("p", "r", "beta", "phi") if n in b.state_names]
    return bool(np.all(np.abs(b.states[:, [list(b.state_names).index(n) for n in lat]]) < SYMMETRIC_TOL))


def classify(b: Branch) -> str:
    """'A' for symmetric branches, 'S' for slowly turning ones (|p|, |r| < 5 deg/s); for rotating ones the kind of rotation from the median alpha
    (|alpha| <= 30 deg: autorotation E; 30-65: steep spin C; above 65: flat spin D; below -30: inverted I)."""
    if is_symmetric(b):
        return "A"
    if np.max(np.abs(b.states[:, [list(b.state_names).index(n) for n in ("p", "r")]])) < SLOW_RATE:
        return "S"
    a = float(np.degrees(np.median(_col(b, "alpha"))))
    if abs(a) <= 30.0:
        return "E"
    if a > 65.0:
        return "D"
    if a > 30.0:
        return "C"
    return "I"


def spin_sense(b: Branch) -> int:
    """+1 / -1: sign of the median yaw rate r (a branch and its mirror image have opposite senses)."""
    return int(np.sign(np.median(_col(b, "r")))) or 1


def label_branches(branches: list[Branch]) -> dict[str, list[Branch]]:
    """Set each branch's label from `classify` and group them by label."""
    groups: dict[str, list[Branch]] = {}
    for b in branches:
        b.label = classify(b)
        groups.setdefault(b.label, []).append(b)
    return groups


def alpha_range_deg(b: Branch) -> tuple[float, float]:
    a = np.degrees(_col(b, "alpha"))
    return float(a.min()), float(a.max())


def stable_alpha_runs_deg(b: Branch) -> list[tuple[float, float]]:
    """Alpha intervals (deg, point ends) of the stable runs of a branch."""
    a = np.degrees(_col(b, "alpha"))
    runs, start = [], None
    for i, s in enumerate(b.stable):
        if s and start is None:
            start = i
        if (not s or i == len(a) - 1) and start is not None:
            end = i if s else i - 1
            runs.append((float(min(a[start], a[end])), float(max(a[start], a[end]))))
            start = None
    return runs
