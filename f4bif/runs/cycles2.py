"""Two-parameter curves of cycle bifurcations of a case's cycle family: the NS (torus) curve through the
family's first torus point and the LPC curves through the 1:1 resonances (R1) where that NS curve ends."""

from __future__ import annotations

import time
from dataclasses import dataclass, field

import numpy as np

from f4bif.errors import CaseError
from f4bif.io.case import Case
from f4bif.periodic import PeriodicOptions, continue_lpc, continue_ns, continue_periodic
from f4bif.results import Branch, PeriodicBranch, PointStatus, PointType
from f4bif.runs import build
from f4bif.runs.common import Progress, ShortRepr, say_nothing
from f4bif.runs.periodic import equilibrium_branch, hopf_points

# Settings of the curves (internal units; the arclength norm of `PeriodicOptions`)
CURVE_OPTIONS = PeriodicOptions(ds=0.02, ds_min=1e-4, ds_max=0.5, max_steps=40, newton_tol=1e-8,
                                locate_tol=1e-6)
LPC_STEPS = 15          # steps each way of the LPC curves from the R1 points
THETA_WEIGHT = 5.0      # weight of the NS angle in the arclength norm: shorter steps where it turns fast,
                        # near the 1:1 resonances where the wing-rock torus curve ends


@dataclass(repr=False)
class CycleCurvesResult(ShortRepr):
    """The equilibrium branch, the cycle family (continued to its first torus point) and the curves
    (`f4bif.periodic.CycleCurve`: the NS curve, then the LPC curves through its located R1 points)."""

    equilibria: Branch
    family: PeriodicBranch
    curves: list = field(default_factory=list)
    runtime_s: float = 0.0
    timings: dict = field(default_factory=dict)

    def _summary(self) -> str:
        return ", ".join(f"{c.kind}: {c.n_points} points" for c in self.curves) + f", {self.runtime_s:.1f} s"


def run_cycle_curves(case: Case, second: str, p2_range: tuple[float, float], *,
                     options: PeriodicOptions = CURVE_OPTIONS, lpc_steps: int = LPC_STEPS,
                     theta_weight: float = THETA_WEIGHT, max_lpc: int = 1,
                     progress: Progress | None = None) -> CycleCurvesResult:
    """For a validated case with a `periodic` section: the family from its Hopf point to the first NS
    point, the NS curve in (free parameter, `second`) with `second` in `p2_range` (internal units), and
    the LPC curves through the first `max_lpc` located R1 points where the NS curve ends (the NS curve of
    a laterally symmetric aircraft in (delta_stab, delta_a) is symmetric: its two R1 are mirror images)."""
    say = progress or say_nothing
    case.require("periodic", "cycle curves")
    case.require("free_parameter", "cycle curves")
    t0 = time.perf_counter()
    ac = build.build_aircraft(case)
    system = build.build_system(case, ac)
    if second not in system.par_names or second == case.free.name:
        raise CaseError(f"the second parameter must be one of {[p for p in system.par_names if p != case.free.name]}",
                        file=case.path, value=second)
    say("equilibria")
    eq = equilibrium_branch(case, ac, system)
    hbs = hopf_points(eq)
    if case.periodic.hopf >= len(hbs):
        raise CaseError(f"the equilibrium branch {eq.id} has {len(hbs)} Hopf point(s)", file=case.path,
                        key="periodic.hopf", value=case.periodic.hopf)
    par = np.array(system.meta.get("par0", [case.controls[n] for n in system.par_names]), dtype=float)
    say("periodic orbits")
    t1 = time.perf_counter()
    fam = continue_periodic(system, hbs[case.periodic.hopf], case.free.name,
                            case.periodic.options.replace(stop_on=frozenset({PointType.NS})), par=par, branch_id="P0")
    timings = {"family_s": time.perf_counter() - t1}
    out = CycleCurvesResult(eq, fam)
    ns = [sp for sp in fam.special_points if sp.type == PointType.NS and sp.status == PointStatus.LOCATED]
    free = (case.free.name, second)
    lo, hi = (float(v) for v in p2_range)
    if ns:
        say("NS curve")
        t1 = time.perf_counter()
        bounded = options.replace(p_min=case.free.min, p_max=case.free.max)
        cur = continue_ns(system, ns[0], free, bounded, p2_range=(lo, hi), branch_id="NS0",
                          theta_weight=theta_weight)
        timings["ns_curve_s"] = time.perf_counter() - t1
        out.curves.append(cur)
        r1 = [sp for sp in cur.special_points if sp.type == PointType.R1 and sp.status == PointStatus.LOCATED]
        t1 = time.perf_counter()
        for k, sp in enumerate(r1[:max_lpc]):
            say("LPC curve")
            out.curves.append(continue_lpc(system, sp, free, bounded.replace(max_steps=lpc_steps),
                                           p2_range=(lo, hi), branch_id=f"LPC{k}"))
        if r1:
            timings["lpc_curves_s"] = time.perf_counter() - t1
    out.runtime_s = time.perf_counter() - t0
    out.timings = timings
    return out
