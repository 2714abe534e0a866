"""Two-parameter curves of cycle bifurcations: of a case's cycle family (the normal forms of its LPC, PD and
NS points, the NS (torus) curve through the family's first torus point, the LPC curves through the 1:1
resonances (R1) where that NS curve ends, and the LPC and PD curves through the family's own fold and
flip points),
and `f4bif periodic CASE --curve RESULT.h5 --label N`: the LPC, PD or NS curve through special point N
of a result (AUTO-07p's ISW=2 at an LPC, PD or TR label)."""

from __future__ import annotations

import math
import os
import time
import types
from dataclasses import dataclass, field

import numpy as np

from f4bif import units
from f4bif.errors import CaseError, DataError, stop_words
from f4bif.facts import CONTROL_TRAVEL
from f4bif.io.case import Case
from f4bif.io.hdf5 import read_results, write_results
from f4bif.periodic import PeriodicOptions, continue_lpc, continue_ns, continue_pd, continue_periodic
from f4bif.periodic.cycle_curves import unstable_counts
from f4bif.periodic.normal_forms import orbit_residual, point_normal_form
from f4bif.plot.cycles2 import save_cycle_curves
from f4bif.results import CURVE_KINDS, Branch, CycleCurve, PeriodicBranch, PointStatus, PointType, SpecialPoint
from f4bif.runs import build
from f4bif.runs.common import Progress, ShortRepr, incomplete_meta, numerical_stop, say_nothing, step_progress
from f4bif.runs.periodic import equilibrium_branch, hopf_points

# Settings of the curves (internal units; the arclength norm of `PeriodicOptions`)
CURVE_OPTIONS = PeriodicOptions(ds=0.02, ds_min=1e-4, ds_max=0.5, max_steps=40, newton_tol=1e-8,
                                locate_tol=1e-6)
LPC_STEPS = 15          # steps each way of the LPC curves from the R1 points
FAMILY_STEPS = 20       # steps each way of the LPC and PD curves from the family's own LPC and PD points
FAMILY_RESIDUAL = 1e-7  # a family read from a result file is used if its orbits solve the model to this
THETA_WEIGHT = 5.0      # weight of the NS angle in the arclength norm: shorter steps where it turns fast,
                        # near the 1:1 resonances where the wing-rock torus curve ends


@dataclass(repr=False)
class CycleCurvesResult(ShortRepr):
    """The equilibrium branch (None when the family was read from a result file), the cycle family and the curves
    (`f4bif.periodic.CycleCurve`: the NS curve, the LPC curves through its located R1 points, then the
    LPC and PD curves through the family's own located LPC and PD points). The family's located LPC, PD
    and NS points carry their normal-form coefficient (`data['normal_form']`: b, c or Re d of
    `f4bif.periodic.normal_forms`; `data['criticality']` for PD and NS)."""

    equilibria: Branch | None
    family: PeriodicBranch
    curves: list = field(default_factory=list)
    runtime_s: float = 0.0
    timings: dict = field(default_factory=dict)

    def _summary(self) -> str:
        return ", ".join(f"{c.kind}: {c.n_points} points" for c in self.curves) + f", {self.runtime_s:.1f} s"


def add_normal_forms(system, family: PeriodicBranch) -> int:
    """Store the normal-form coefficient on each located LPC, PD and NS point of `family` (see
    `CycleCurvesResult`); returns how many were computed. A point whose coefficient cannot be computed
    keeps its data without it."""
    done = 0
    for sp in family.special_points:
        if sp.type.value not in ("LPC", "PD", "NS") or sp.status != PointStatus.LOCATED or "profile" not in sp.data:
            continue
        try:
            nf = point_normal_form(system, sp)
        except (np.linalg.LinAlgError, ValueError, ArithmeticError):
            continue
        sp.data.update(nf.as_data())
        done += 1
    return done


def run_cycle_curves(case: Case, second: str, p2_range: tuple[float, float], *,
                     options: PeriodicOptions = CURVE_OPTIONS, lpc_steps: int = LPC_STEPS,
                     theta_weight: float = THETA_WEIGHT, max_lpc: int = 1, whole_family: bool = False,
                     family_file: str | None = None, family_curves: bool = False,
                     family_steps: int = FAMILY_STEPS, ns_tests=None,
                     progress: Progress | None = None) -> CycleCurvesResult:
    """For a validated case with a `periodic` section: the family from its Hopf point to the first NS
    point (`whole_family`: with the case's own `periodic.stop_on`, e.g. over the free parameter's whole
    range), the normal forms of its located LPC, PD and NS points, the NS curve in (free parameter,
    `second`) with `second` in `p2_range` (internal units), and the LPC curves through the first `max_lpc`
    located R1 points where the NS curve ends (the NS curve of a laterally symmetric aircraft in
    (delta_stab, delta_a) is symmetric: its two R1 are mirror images). `family_file`: a result file of
    this case (e.g. its `f4bif periodic` run) whose first periodic family is used instead of computing it,
    when it was written from the same case text and its located orbits still solve the model (residual
    below FAMILY_RESIDUAL; `timings['family_source']` says which). `family_curves`: also the LPC and PD
    curves (`family_steps` steps each way) through every located LPC and PD point of the family.
    `ns_tests`: the codim-2 tests of the NS curve (default all of `continue_ns`)."""
    say = progress or say_nothing
    case.require("periodic", "cycle curves")
    case.require("free_parameter", "cycle curves")
    t0 = time.perf_counter()
    ac = build.build_aircraft(case)
    system = build.build_system(case, ac)
    if second not in system.par_names or second == case.free.name:
        raise CaseError(f"the second parameter must be one of {[p for p in system.par_names if p != case.free.name]}",
                        file=case.path, value=second)
    timings = {}
    family = None if family_file is None else family_from_result(case, system, family_file)
    timings["family_source"] = "computed" if family is None else family_file
    if family is None:
        say("equilibria")
        eq = equilibrium_branch(case, ac, system)
        hbs = hopf_points(eq)
        if case.periodic.hopf >= len(hbs):
            raise CaseError(f"the equilibrium branch {eq.id} has {len(hbs)} Hopf point(s)", file=case.path,
                            key="periodic.hopf", value=case.periodic.hopf)
        par = np.array(system.meta.get("par0", [case.controls[n] for n in system.par_names]), dtype=float)
        say("periodic orbits")
        t1 = time.perf_counter()
        popts = case.periodic.options if whole_family else \
            case.periodic.options.replace(stop_on=frozenset({PointType.NS}))
        fam = continue_periodic(system, hbs[case.periodic.hopf], case.free.name, popts, par=par, branch_id="P0")
        timings["family_s"] = time.perf_counter() - t1
    else:
        eq, fam = None, family
    t1 = time.perf_counter()
    add_normal_forms(system, fam)
    timings["normal_forms_s"] = time.perf_counter() - t1
    out = CycleCurvesResult(eq, fam)
    located = lambda t: [sp for sp in fam.special_points if sp.type == t and sp.status == PointStatus.LOCATED]
    ns = located(PointType.NS)
    free = (case.free.name, second)
    lo, hi = (float(v) for v in p2_range)
    bounded = options.replace(p_min=case.free.min, p_max=case.free.max)
    if ns:
        say("NS curve")
        t1 = time.perf_counter()
        kw = {} if ns_tests is None else {"tests": tuple(ns_tests)}
        cur = continue_ns(system, ns[0], free, bounded, p2_range=(lo, hi), branch_id="NS0",
                          theta_weight=theta_weight, **kw)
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
    if family_curves:
        t1 = time.perf_counter()
        for typ, run, tag in ((PointType.LPC, continue_lpc, "F"), (PointType.PD, continue_pd, "")):
            for k, sp in enumerate(located(typ)):
                say(f"{typ.value} curve")
                try:
                    out.curves.append(run(system, sp, free, bounded.replace(max_steps=family_steps),
                                          p2_range=(lo, hi), branch_id=f"{typ.value}{tag}{k}"))
                except ValueError as err:          # the start did not converge: report it, go on
                    say(f"{typ.value} curve from {typ.value} {k}: {' '.join(str(err).split())}")
        timings["family_curves_s"] = time.perf_counter() - t1
    for c in out.curves:
        c.n_unstable = unstable_counts(c)
    out.runtime_s = time.perf_counter() - t0
    out.timings = timings
    return out


def family_from_result(case: Case, system, path: str) -> PeriodicBranch | None:
    """The first periodic family of the result file `path` if it was written from `case`'s text, is
    complete, and each of its located LPC, PD and NS orbits still solves `system` (collocation residual
    at most FAMILY_RESIDUAL); else None (a missing or unreadable file too)."""
    if not os.path.isfile(path):
        return None
    try:
        res = read_results(path)
    except (CaseError, DataError):
        return None
    if res.case_text != case.text or not res.complete or not res.periodic:
        return None
    fam = res.periodic[0]
    if fam.parameter_name != case.free.name or tuple(fam.state_names) != tuple(system.state_names):
        return None
    for sp in fam.special_points:
        if sp.type.value in ("LPC", "PD", "NS") and sp.status == PointStatus.LOCATED:
            try:
                if not orbit_residual(system, sp) <= FAMILY_RESIDUAL:
                    return None
            except ValueError:
                return None
    return fam


# ---------------------------------------------------------------- one curve through a labelled point
CONTINUE = {"LPC": continue_lpc, "PD": continue_pd, "NS": continue_ns}
FAMILY_STARTS = ("LPC", "PD", "NS")                     # a point of a cycle family starts its own curve
CURVE_STARTS = {"R1": "LPC", "R2": "PD", "LPNS": "LPC", "PDNS": "PD"}   # a codim-2 point of a curve ->
# the curve through it that the engine continues (LPPD: the LPC curve from a PD curve, else the PD curve)


@dataclass(repr=False)
class CycleCurveResult(ShortRepr):
    """`f4bif periodic --curve`: the curve through a special point of a result, and where it went."""

    curve: CycleCurve
    start: SpecialPoint
    h5_path: str
    plot_paths: list[str] = field(default_factory=list)
    runtime_s: float = 0.0

    def _summary(self) -> str:
        return (f"{self.curve.kind}, {self.curve.n_points} points, {len(self.curve.special_points)} special "
                f"point(s), h5={self.h5_path!r}, {self.runtime_s:.2f} s")


def cycle_curve_output(result: str, label: int, output: str | None = None) -> str:
    """Where `run_cycle_curve` writes the curve through special point `label` of `result` (its plot
    beside it, with the suffix .png)."""
    return output or os.path.splitext(result)[0] + f"_curve{label}.h5"


def curve_kind(on, sp: SpecialPoint, label: int, result: str | None = None) -> str:
    """LPC, PD or NS: the curve that special point `sp` (LAB `label`) of the family or curve `on` starts."""
    t = sp.type.value
    if isinstance(on, PeriodicBranch) and t in FAMILY_STARTS:
        return t
    if isinstance(on, CycleCurve):
        if t == "LPPD":
            return "LPC" if CURVE_KINDS.get(on.kind) == "PD" else "PD"
        if t in CURVE_STARTS:
            return CURVE_STARTS[t]
    where = f"of the periodic family {on.id}" if isinstance(on, PeriodicBranch) else \
        f"of the {on.kind} {on.id}" if isinstance(on, CycleCurve) else f"of the equilibrium branch {on.id}"
    raise CaseError(f"LAB {label} is a {t} point {where}; a curve starts at an LPC, PD or NS point of a "
                    f"periodic family, or at an R1, R2, LPPD, LPNS or PDNS point of a curve of cycle "
                    f"bifurcations", file=result, key="--label", value=label)


def _free_range(case: Case, name: str) -> tuple[float, float]:
    """Range (internal units) of the curve's first parameter: the `periodic` section's for the case's
    free parameter, else the control's travel."""
    if case.free is not None and name == case.free.name:
        o = case.periodic.options
        return o.p_min, o.p_max
    lo, hi = CONTROL_TRAVEL.get(name, (-math.inf, math.inf))
    return float(units.from_display(name, lo)), float(units.from_display(name, hi))


def _second_range(system, sp: SpecialPoint, second: str, second_range, result: str) -> tuple[float, float]:
    """The second parameter's range (internal units), checked to hold the start point."""
    lo, hi = (float(v) for v in (second_range if second_range else CONTROL_TRAVEL.get(second, (-math.inf, math.inf))))
    shown = f"{lo:g} {hi:g}"
    if not lo < hi:
        raise CaseError("must be LO HI with LO < HI", file=result, key="--second-range", value=shown)
    start = float(np.asarray(sp.data["par"], float)[system.par_index(second)])
    lo_i, hi_i = float(units.from_display(second, lo)), float(units.from_display(second, hi))
    if not lo_i <= start <= hi_i:
        raise CaseError(f"does not contain the start point's {second} = "
                        f"{units.to_display(second, start):.6g} {units.display_unit(second)}".rstrip(),
                        file=result, key="--second-range", value=shown)
    return lo_i, hi_i


def _curve_options(case: Case, first: str) -> PeriodicOptions:
    """The case's `periodic` settings for a curve: steps, tolerances, mesh adaptation, period limit; the
    first parameter's range."""
    lo, hi = _free_range(case, first)
    o = case.periodic.options
    ups = o.user_points if case.free is not None and first == case.free.name else ()
    return o.replace(p_min=lo, p_max=hi, user_points=ups, detect=frozenset(), stop_on=frozenset())


def run_cycle_curve(case: Case, result: str, label: int, second: str, second_range=None, *,
                    output: str | None = None, plots: bool = True,
                    progress: Progress | None = None) -> CycleCurveResult:
    """The LPC, PD or NS curve through special point `label` of `result` (an LPC, PD or NS point of a
    periodic family, or an R1, R2, LPPD, LPNS or PDNS point of a curve, as `f4bif points` numbers them)
    in (its parameter, `second`), `second` in `second_range` (display units; default its travel), with
    the case's `periodic` settings; written to `output` (default RESULT_curveN.h5, group `cycle_curves`)
    and a plot beside it. A numerical stop writes the curve marked incomplete; Ctrl-C writes the points
    so far, marked incomplete, and lets the interrupt through."""
    say = progress or say_nothing
    case.require("periodic", "periodic --curve")
    t0 = time.perf_counter()
    on, sp = build.point_by_label(result, label, key="--label", case_file=result, periodic=True)
    kind = curve_kind(on, sp, label, result)
    if sp.status != PointStatus.LOCATED or "par" not in sp.data:
        raise CaseError(f"LAB {label} ({sp.type.value}) was bracketed, not located: no orbit to start from",
                        file=result, key="--label", value=label)
    first = on.parameter_name if isinstance(on, PeriodicBranch) else on.parameter_names[0]
    scale = float(on.options.get("scale", 1.0)) if isinstance(on.options, dict) else 1.0
    say("model")
    system = build.system_for_branch(case, types.SimpleNamespace(parameter_name=first, scale=scale))
    if tuple(on.state_names) != tuple(system.state_names):
        raise CaseError(f"{on.id} has states {', '.join(on.state_names)}; the case's model has "
                        f"{', '.join(system.state_names)}", file=result, key="--label", value=label)
    if second not in system.par_names or second == first:
        others = [p for p in system.par_names if p != first]
        raise CaseError(f"must be a parameter other than {first} ({', '.join(others)})", file=case.path,
                        key="--second", value=second)
    lo, hi = _second_range(system, sp, second, second_range, result)
    opts = _curve_options(case, first)
    out = cycle_curve_output(result, label, output)
    bid = f"{kind}{label}"
    source = f"{os.path.basename(result)}:LAB {label} ({sp.type.value} of {on.id})"
    meta = {"case_name": case.name, "command": "periodic --curve", "source": source}
    kw = {"theta_weight": THETA_WEIGHT} if kind == "NS" else {}

    def finish(c: CycleCurve) -> CycleCurve:
        c.source, c.options["scale"] = source, scale
        c.n_unstable = unstable_counts(c)
        return c

    def write(c: CycleCurve, extra: dict) -> None:
        write_results(out, cycle_curves=[c], case_text=case.text, settings=case.settings,
                      meta={**meta, "runtime_s": time.perf_counter() - t0, **extra})

    say(f"{kind} curve")
    try:
        curve = CONTINUE[kind](system, sp, (first, second), opts, p2_range=(lo, hi), branch_id=bid,
                               progress=step_progress(progress, f"{kind} curve"), **kw)
    except KeyboardInterrupt as err:
        part = getattr(err, "partial", None)
        if isinstance(part, CycleCurve):
            reason = f"{stop_words(err)} during the {part.kind} ({part.n_points} points)"
            write(finish(part), incomplete_meta(reason))
            err.kept = f"the {part.n_points} points of the {part.kind} so far written to {out}, marked incomplete"
        raise
    except DataError:
        raise
    except ValueError as err:            # the engine's checks of the start (its ranges, its orbit)
        raise CaseError(" ".join(str(err).split()), file=result, key="--label", value=label) from None
    finish(curve)
    say("writing results")
    write(curve, incomplete_meta(f"numerical stop on the {curve.kind}: {curve.stop_reason}")
          if numerical_stop(curve.stop_reason) else {})
    paths = []
    if plots:
        say("plot")
        starts = [sp] if isinstance(on, PeriodicBranch) else []
        paths.append(save_cycle_curves(os.path.splitext(out)[0] + ".png", [curve], starts=starts,
                                       title=f"{curve.kind} through LAB {label} ({sp.type.value})"))
    return CycleCurveResult(curve, sp, out, paths, time.perf_counter() - t0)
