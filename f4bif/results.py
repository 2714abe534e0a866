"""Result types shared by every engine: point labels, special points, equilibrium and periodic branches."""

from __future__ import annotations

import enum
from dataclasses import dataclass, field
from typing import Any

import numpy as np


class PointType(str, enum.Enum):
    """Labels of special points, spelled as AUTO-07p and MatCont spell them."""

    EP = "EP"    # end point of a branch
    LP = "LP"    # fold (limit point) of equilibria
    HB = "HB"    # Hopf bifurcation
    BP = "BP"    # branch point (e.g. symmetry-breaking pitchfork)
    LPC = "LPC"  # fold of cycles
    PD = "PD"    # period doubling (flip)
    NS = "NS"    # Neimark-Sacker / torus
    CP = "CP"    # cusp (codim 2)
    BT = "BT"    # Bogdanov-Takens (codim 2)
    ZH = "ZH"    # zero-Hopf / fold-Hopf (codim 2)
    GH = "GH"    # generalised Hopf / Bautin (codim 2)
    HH = "HH"    # double Hopf (codim 2)
    UZ = "UZ"    # user point: a user-given parameter value or a zero of a user function (AUTO-07p's UZR)
    # codimension-2 points on curves of cycle bifurcations (MatCont's names)
    R1 = "R1"      # 1:1 resonance (NS angle 0; on an LPC curve: a third multiplier at +1)
    R2 = "R2"      # 1:2 resonance (NS angle pi; on a PD curve: a second multiplier at -1)
    R3 = "R3"      # 1:3 resonance (NS angle 2 pi / 3)
    R4 = "R4"      # 1:4 resonance (NS angle pi / 2)
    LPPD = "LPPD"  # fold-flip
    LPNS = "LPNS"  # fold-Neimark-Sacker
    PDNS = "PDNS"  # flip-Neimark-Sacker
    NSNS = "NSNS"  # double Neimark-Sacker
    CPC = "CPC"    # cusp of cycles (on an LPC curve: the fold's normal-form coefficient b vanishes)
    GPD = "GPD"    # generalised period doubling (on a PD curve: the flip's cubic coefficient c vanishes)
    CH = "CH"      # Chenciner (on an NS curve: the real part of the NS coefficient d vanishes)


class PointStatus(str, enum.Enum):
    LOCATED = "located"        # solved to tolerance
    BRACKETED = "bracketed"    # test function changed sign; location failed


@dataclass
class SpecialPoint:
    """One special point on a branch.

    `parameter` and `state` are in internal units (radians, rad/s, SI).
    `data` holds type-specific values: frequency (rad/s), lyapunov, period (s),
    multipliers, eigenvalues, ... (internal units).
    """

    type: PointType
    index: int                       # index of the branch point just before (or at) the special point
    parameter: dict[str, float]      # free parameter(s): name -> value
    state: np.ndarray                # located state
    status: PointStatus = PointStatus.LOCATED
    bracket: tuple[float, float] | None = None   # arclength interval that bracketed it
    tolerance: float | None = None               # residual / test-function tolerance reached
    data: dict[str, Any] = field(default_factory=dict)


class _Along:
    """What every branch (of equilibria or of orbits) says of itself: its size and its parameter's scale."""

    parameter: np.ndarray
    options: dict[str, Any]

    @property
    def n_points(self) -> int:
        return int(self.parameter.shape[0])

    @property
    def scale(self) -> float:
        """Factor between the continued parameter and the control applied (the paper's k in k * delta_stab)."""
        return float(self.options.get("scale", 1.0)) if isinstance(self.options, dict) else 1.0


@dataclass
class Branch(_Along):
    """A one-parameter branch of equilibria (or a curve of an augmented system).

    Per-point arrays have the number of points N as first dimension.
    """

    id: str
    parameter_name: str
    state_names: tuple[str, ...]
    parameter: np.ndarray            # (N,) free parameter, internal units
    states: np.ndarray               # (N, n)
    arclength: np.ndarray            # (N,)
    eigenvalues: np.ndarray | None = None     # (N, n) complex, ordered consistently along the branch
    stable: np.ndarray | None = None          # (N,) bool
    n_unstable: np.ndarray | None = None      # (N,) int: eigenvalues with Re > 0
    eigenvectors: np.ndarray | None = None    # (N, n, n) complex, column j belongs to eigenvalue j
    sensitivities: np.ndarray | None = None   # (N, n, m) complex d lambda_i / d p_j
    sensitivity_names: tuple[str, ...] = ()   # names of the m parameters of `sensitivities`
    extra: dict[str, np.ndarray] = field(default_factory=dict)  # other per-point arrays (e.g. 2nd parameter)
    special_points: list[SpecialPoint] = field(default_factory=list)
    kind: str = "equilibrium"        # equilibrium | LP curve | HB curve | placement | schedule ...
    label: str | None = None         # e.g. 'A'..'E' as in the paper
    stop_reason: str = ""
    options: dict[str, Any] = field(default_factory=dict)


@dataclass
class PeriodicBranch(_Along):
    """A family of periodic orbits continued in one parameter."""

    id: str
    parameter_name: str
    state_names: tuple[str, ...]
    parameter: np.ndarray            # (N,)
    period: np.ndarray               # (N,) s
    arclength: np.ndarray            # (N,)
    mesh: np.ndarray                 # (N, M) normalised time in [0, 1] of the profile points
    profiles: np.ndarray             # (N, M, n) states along each orbit
    state_max: np.ndarray            # (N, n)
    state_min: np.ndarray            # (N, n)
    multipliers: np.ndarray          # (N, n) complex Floquet multipliers
    stable: np.ndarray               # (N,) bool
    trivial_multiplier_error: np.ndarray   # (N,) |mu_trivial - 1|
    special_points: list[SpecialPoint] = field(default_factory=list)
    source: str = ""                 # e.g. 'A:HB0' -- where the family started
    label: str | None = None
    stop_reason: str = ""
    options: dict[str, Any] = field(default_factory=dict)


# kind of a `CycleCurve` -> the bifurcation it continues (LPC, PD, NS; T: orbits of a fixed period)
CURVE_KINDS = {"LPC curve": "LPC", "PD curve": "PD", "NS curve": "NS", "fixed-period curve": "T"}


@dataclass
class CycleCurve:
    """A curve of cycle bifurcations (or of orbits of one period) in two parameters; internal units.

    Per point: `pa`, `pb` (the two free parameters `parameter_names`), `period`, `theta` (the NS angle:
    multipliers e^{+-i theta}; NaN on other curves), `arclength`, `multipliers` (trivial first, then by
    decreasing modulus), `state_max`, `state_min`, `mesh` (node times) and `profiles` (node values;
    NaN-padded where the mesh had fewer nodes). `kind` is "LPC curve", "PD curve", "NS curve" or
    "fixed-period curve" (`CURVE_KINDS`).
    """

    id: str
    kind: str
    parameter_names: tuple[str, str]
    state_names: tuple[str, ...]
    pa: np.ndarray
    pb: np.ndarray
    period: np.ndarray
    theta: np.ndarray
    arclength: np.ndarray
    multipliers: np.ndarray
    state_max: np.ndarray
    state_min: np.ndarray
    mesh: np.ndarray
    profiles: np.ndarray
    special_points: list = field(default_factory=list)
    stop_reason: str = ""
    options: dict = field(default_factory=dict)
    label: str | None = None
    source: str = ""                 # where the curve started, e.g. 'fig2.h5:LAB 2 (NS of P0)'
    n_unstable: np.ndarray | None = None   # (N,) int: multipliers outside the unit circle besides the
                                           # trivial one and the curve's own (where computed)

    @property
    def n_points(self) -> int:
        return int(self.pa.shape[0])

    def l2_norm(self) -> np.ndarray:
        """AUTO-07p's L2 norm of each orbit, sqrt(int_0^1 |u|^2 dt), by the trapezoid rule on its nodes
        (internal units; the NaN padding of a shorter mesh left out)."""
        mesh, prof = np.asarray(self.mesh, float), np.asarray(self.profiles, float)
        out = np.full(mesh.shape[0], np.nan)
        for k in range(mesh.shape[0]):
            ok = np.isfinite(mesh[k])
            t, sq = mesh[k][ok], np.sum(prof[k][ok] ** 2, axis=1)
            if t.size > 1:
                out[k] = np.sqrt(np.sum(0.5 * (sq[1:] + sq[:-1]) * np.diff(t)))
        return out
