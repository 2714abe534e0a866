"""Standard bifurcation problems, each written once as an f4bif `ODESystem` and once as AUTO-07p Fortran source."""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Callable

import numpy as np

from f4bif.continuation.system import ODESystem

_FUNC_HEAD = """SUBROUTINE FUNC(NDIM,U,ICP,PAR,IJAC,F,DFDU,DFDP)
  IMPLICIT NONE
  INTEGER, INTENT(IN) :: NDIM, ICP(*), IJAC
  DOUBLE PRECISION, INTENT(IN) :: U(NDIM), PAR(*)
  DOUBLE PRECISION, INTENT(OUT) :: F(NDIM)
  DOUBLE PRECISION, INTENT(INOUT) :: DFDU(NDIM,NDIM), DFDP(NDIM,*)
"""
_STPNT_HEAD = """SUBROUTINE STPNT(NDIM,U,PAR,T)
  IMPLICIT NONE
  INTEGER, INTENT(IN) :: NDIM
  DOUBLE PRECISION, INTENT(INOUT) :: U(NDIM),PAR(*)
  DOUBLE PRECISION, INTENT(IN) :: T
"""
_REST = """SUBROUTINE BCND
END SUBROUTINE BCND
SUBROUTINE ICND
END SUBROUTINE ICND
SUBROUTINE FOPT
END SUBROUTINE FOPT
SUBROUTINE PVLS
END SUBROUTINE PVLS
"""


def _d(v) -> str:
    """A Fortran double-precision literal, exact to the last bit."""
    return f"{float(v):.17E}".replace("E", "D")


def fortran_source(body: str, u0, par0) -> str:
    """AUTO-07p Fortran model: FUNC with `body` (F(i) from U(i), PAR(i)), STPNT setting `u0`, `par0`."""
    start = "".join(f"  PAR({i + 1})={_d(v)}\n" for i, v in enumerate(par0))
    start += "".join(f"  U({i + 1})={_d(v)}\n" for i, v in enumerate(u0))
    return (_FUNC_HEAD + body + "END SUBROUTINE FUNC\n" + _STPNT_HEAD + start + "END SUBROUTINE STPNT\n" + _REST)


@dataclass(frozen=True)
class StandardProblem:
    """An ODE with its AUTO-07p source, start point, free parameter and the AUTO constants of a run.

    `par0` holds PAR(1..len) of AUTO (f4bif's par vector is the same, 0-based). `free` is the 0-based
    index of the continuation parameter (AUTO's ICP = free + 1). `expected` lists the special-point types
    the equilibrium run must find, with analytic values where known (`exact`)."""

    name: str
    f: Callable
    n: int
    x0: np.ndarray
    par0: np.ndarray
    free: int
    body: str
    constants: dict
    expected: tuple[str, ...]
    exact: dict = field(default_factory=dict)
    state_names: tuple[str, ...] = ()
    par_names: tuple[str, ...] = ()
    window: tuple[float, float] = (-np.inf, np.inf)   # free-parameter range of both codes' runs
    runs: tuple[dict, ...] = ({},)                    # AUTO runs from STPNT (overrides, e.g. DS < 0)
    seeds: tuple[tuple, ...] = ()                     # extra (x0, par0) start points for f4bif
    periodic: dict = field(default_factory=dict)      # AUTO constants of the cycle run from the first HB
    compare_at: tuple[float, ...] = ()                # parameter values where cycles are compared
    cycle_points: tuple[str, ...] = ()                # special points of the cycle family (PD, NS, LPC)

    def start_points(self) -> list[tuple[np.ndarray, np.ndarray]]:
        """f4bif's start points: the AUTO start point, then `seeds` (points on AUTO's switched branches)."""
        return [(np.asarray(self.x0, float), np.asarray(self.par0, float))] + [
            (np.asarray(x, float), np.asarray(p, float)) for x, p in self.seeds]

    def system(self) -> ODESystem:
        return ODESystem(self.f, self.n, len(self.par0), state_names=self.state_names or (),
                         par_names=self.par_names or ())

    def source(self) -> str:
        return fortran_source(self.body, self.x0, self.par0)

    def auto_constants(self, **over) -> dict:
        c = {"NDIM": self.n, "IPS": 1, "ICP": [self.free + 1]}
        c.update(self.constants)
        lo, hi = self.window
        c["UZSTOP"] = {self.free + 1: [v for v in (lo, hi) if np.isfinite(v)]}
        c.update(over)
        return c


def _ab(x, p):
    e = np.exp(x[1])
    return np.array([-x[0] + p[0] * (1 - x[0]) * e,
                     -x[1] + p[0] * p[1] * (1 - x[0]) * e - p[2] * x[1]])


AB = StandardProblem(
    name="ab", f=_ab, n=2, x0=np.zeros(2), par0=np.array([0.0, 14.0, 2.0]), free=0,
    body="""  DOUBLE PRECISION E
  E=EXP(U(2))
  F(1)=-U(1)+PAR(1)*(1-U(1))*E
  F(2)=-U(2)+PAR(1)*PAR(2)*(1-U(1))*E-PAR(3)*U(2)
""",
    constants={"ILP": 1, "ISP": 1, "ISW": 1, "NMX": 200, "NPR": 1000, "DS": 0.01, "DSMIN": 1e-5,
               "DSMAX": 0.05},
    expected=("LP", "LP", "HB"), state_names=("u1", "u2"), par_names=("D", "B", "beta"), window=(-0.01, 0.15))


def _lorenz(x, p):
    sigma, rho, beta = p
    return np.array([sigma * (x[1] - x[0]), rho * x[0] - x[1] - x[0] * x[2], x[0] * x[1] - beta * x[2]])


_LOR_S, _LOR_B, _LOR_R0 = 10.0, 8.0 / 3.0, 10.0
_C_PLUS = np.array([np.sqrt(_LOR_B * (_LOR_R0 - 1)), np.sqrt(_LOR_B * (_LOR_R0 - 1)), _LOR_R0 - 1])
LORENZ = StandardProblem(
    # the trivial branch from rho = 0.5 crosses the convective branches C+/C- in the pitchfork BP at
    # rho = 1; they lose stability in the Hopf at rho = sigma (sigma + beta + 3) / (sigma - beta - 1).
    # AUTO switches at the BP; f4bif is also started on C+ at rho = 10.
    name="lorenz", f=_lorenz, n=3, x0=np.zeros(3), par0=np.array([_LOR_S, 0.5, _LOR_B]), free=1,
    body="""  F(1)=PAR(1)*(U(2)-U(1))
  F(2)=PAR(2)*U(1)-U(2)-U(1)*U(3)
  F(3)=U(1)*U(2)-PAR(3)*U(3)
""",
    constants={"ILP": 1, "ISP": 1, "ISW": 1, "NMX": 400, "NPR": 1000, "DS": 0.05, "DSMIN": 1e-5,
               "DSMAX": 0.5},
    expected=("BP", "HB"),
    exact={"BP": 1.0, "HB": _LOR_S * (_LOR_S + _LOR_B + 3) / (_LOR_S - _LOR_B - 1)},
    state_names=("x", "y", "z"), par_names=("sigma", "rho", "beta"), window=(0.5, 30.0),
    seeds=((_C_PLUS, np.array([_LOR_S, _LOR_R0, _LOR_B])),))


def _pp2(x, p):
    return np.array([p[1] * x[0] * (1 - x[0]) - x[0] * x[1] - p[0] * (1 - np.exp(-p[2] * x[0])),
                     -x[1] + p[3] * x[0] * x[1]])


PP2 = StandardProblem(
    # AUTO's predator-prey demo 'pp2': a transcritical branch point (predator invades), a fold and a Hopf.
    name="pp2", f=_pp2, n=2, x0=np.array([1.0, 0.0]), par0=np.array([0.0, 3.0, 5.0, 3.0]), free=0,
    body="""  F(1)=PAR(2)*U(1)*(1-U(1))-U(1)*U(2)-PAR(1)*(1-EXP(-PAR(3)*U(1)))
  F(2)=-U(2)+PAR(4)*U(1)*U(2)
""",
    constants={"ILP": 1, "ISP": 1, "ISW": 1, "NMX": 300, "NPR": 1000, "DS": 0.01, "DSMIN": 1e-5,
               "DSMAX": 0.05},
    expected=("BP", "LP", "HB"), state_names=("u1", "u2"), par_names=("p1", "p2", "p3", "p4"),
    window=(-1e-3, 1.0),
    # on the coexistence branch (u1 = 1/p4), reached in AUTO by switching at the BP
    seeds=((np.array([1 / 3, 3.0 * (2 / 3) - 0.5 * (1 - np.exp(-5 / 3)) * 3.0]),
            np.array([0.5, 3.0, 5.0, 3.0])),))


def _rossler(x, p):
    a, b, c = p
    return np.array([-x[1] - x[2], x[0] + a * x[1], b + x[2] * (x[0] - c)])


_ROS_A, _ROS_B, _ROS_C = 0.05, 2.0, 4.0
_ROS_Z = (_ROS_C - np.sqrt(_ROS_C ** 2 - 4 * _ROS_A * _ROS_B)) / (2 * _ROS_A)
ROSSLER = StandardProblem(
    # Roessler's system with b = 2, c = 4, free a: the inner equilibrium loses stability in a Hopf
    # (a ~ 0.125); its cycle family period-doubles further on (a ~ 0.335).
    name="rossler", f=_rossler, n=3, x0=np.array([_ROS_A * _ROS_Z, -_ROS_Z, _ROS_Z]),
    par0=np.array([_ROS_A, _ROS_B, _ROS_C]), free=0,
    body="""  F(1)=-U(2)-U(3)
  F(2)=U(1)+PAR(1)*U(2)
  F(3)=PAR(2)+U(3)*(U(1)-PAR(3))
""",
    constants={"ILP": 1, "ISP": 1, "ISW": 1, "NMX": 300, "NPR": 1000, "DS": 0.01, "DSMIN": 1e-5,
               "DSMAX": 0.05},
    expected=("HB",), state_names=("x", "y", "z"), par_names=("a", "b", "c"), window=(0.0, 0.4),
    periodic={"IPS": 2, "ICP": [1, 11], "NTST": 60, "NCOL": 4, "ISP": 2, "NMX": 400, "NPR": 1000,
              "DS": 0.01, "DSMIN": 1e-6, "DSMAX": 0.05},
    compare_at=(0.15, 0.2, 0.25, 0.3), cycle_points=("PD",))


def _langford(x, p):
    alpha, beta, lam, omega, rho, eps = p
    return np.array([(x[2] - beta) * x[0] - omega * x[1],
                     omega * x[0] + (x[2] - beta) * x[1],
                     lam + alpha * x[2] - x[2] ** 3 / 3 - (x[0] ** 2 + x[1] ** 2) * (1 + rho * x[2])
                     + eps * x[2] * x[0] ** 3])


_LAN_P = np.array([-1.0, 0.7, 0.6, 3.5, 0.25, 0.1])
_LAN_Z = float(max(r.real for r in np.roots([-1 / 3, 0.0, _LAN_P[0], _LAN_P[2]]) if abs(r.imag) < 1e-12))
LANGFORD = StandardProblem(
    # Langford's system, free alpha: the equilibrium on the z axis has a Hopf point where z = beta; its
    # cycles lose stability in a torus (Neimark-Sacker) bifurcation.
    name="langford", f=_langford, n=3, x0=np.array([0.0, 0.0, _LAN_Z]), par0=_LAN_P, free=0,
    body="""  F(1)=(U(3)-PAR(2))*U(1)-PAR(4)*U(2)
  F(2)=PAR(4)*U(1)+(U(3)-PAR(2))*U(2)
  F(3)=PAR(3)+PAR(1)*U(3)-U(3)**3/3.0D0-(U(1)**2+U(2)**2)*(1.0D0+PAR(5)*U(3))+PAR(6)*U(3)*U(1)**3
""",
    constants={"ILP": 1, "ISP": 1, "ISW": 1, "NMX": 300, "NPR": 1000, "DS": 0.01, "DSMIN": 1e-5,
               "DSMAX": 0.05},
    expected=("HB",), state_names=("x", "y", "z"),
    par_names=("alpha", "beta", "lambda", "omega", "rho", "epsilon"), window=(-1.0, 0.8),
    periodic={"IPS": 2, "ICP": [1, 11], "NTST": 60, "NCOL": 4, "ISP": 2, "NMX": 400, "NPR": 1000,
              "DS": 0.01, "DSMIN": 1e-6, "DSMAX": 0.05},
    compare_at=(-0.4, 0.0, 0.4, 0.6), cycle_points=("NS",))


PROBLEMS = {p.name: p for p in (AB, LORENZ, PP2)}
CYCLE_PROBLEMS = {p.name: p for p in (ROSSLER, LANGFORD)}


def family_point(pb: "StandardProblem", typ: str, rhs=None):
    """(system, point): the first located point of type `typ` (e.g. 'PD', 'NS') on the family of cycles born at
    the Hopf point of problem `pb`'s equilibrium branch in its window, with `rhs` (default `pb.f`) as f."""
    from f4bif.continuation.equilibria import continue_equilibrium  # deferred: only the cycle tests need them
    from f4bif.continuation.options import ContinuationOptions
    from f4bif.periodic import PeriodicOptions, continue_periodic

    sysm = ODESystem(rhs or pb.f, pb.n, len(pb.par0), state_names=pb.state_names, par_names=pb.par_names)
    lo, hi = pb.window
    eq = continue_equilibrium(sysm, pb.x0, pb.par0, pb.free,
                              ContinuationOptions(ds=0.01, ds_max=0.05, max_steps=500, p_min=lo, p_max=hi))
    hb = next(sp for sp in eq.special_points if sp.type.value == "HB")
    fam = continue_periodic(sysm, hb, pb.free, PeriodicOptions(ntst=pb.periodic["NTST"], ncol=4, ds=0.01,
                                                               ds_max=0.1, max_steps=400, p_min=lo, p_max=hi),
                            par=pb.par0)
    return sysm, next(q for q in fam.special_points if q.type.value == typ)
