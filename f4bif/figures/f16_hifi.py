"""The F-16 high-fidelity part of `make f16` (f4bif.figures.f16_study): the elevator continuation of
f16-hifi over the tables' whole alpha range with branch discovery (cases/f16_hifi_elevator.yaml), limit
cycles from a Hopf point (cases/f16_hifi_periodic.yaml), and the paper's tailoring applied to it: the
state-control swap that designs a stabilator-increment schedule delta_s(alpha) (cases/f16_tailor.yaml),
the scheduled system continued in the pilot's command delta_p (cases/f16_scheduled.yaml) and a time
history, baseline against scheduled (cases/f16_tailor_simulate.yaml). Every number of the report sections
written here comes from these runs.
"""

from __future__ import annotations

import pathlib

import numpy as np

from f4bif import units
from f4bif.io.case import Case, load_case, load_case_text
from f4bif.plot import style
from f4bif.plot.diagrams import draw, save_diagram
from f4bif.plot.time_history import save_time_history
from f4bif.results import PointType
from f4bif.runs import build
from f4bif.runs.continue_ import run_continue
from f4bif.runs.periodic import hopf_points, run_periodic
from f4bif.runs.simulate import run_simulate_pair
from f4bif.runs.tailor import run_tailor

ROOT = pathlib.Path(__file__).resolve().parents[2]
CASES = ROOT / "cases"


def _case_reading(name: str, replace: dict[str, str]) -> Case:
    """cases/NAME with the result paths of `replace` (the case's own text -> the run's file)."""
    p = CASES / name
    text = p.read_text(encoding="utf-8")
    for old, new in replace.items():
        text = text.replace(old, new)
    return load_case_text(text, file=str(p), base_dir=str(p.parent))


def _deg(name: str, v: float) -> float:
    return float(units.to_display(name, v))


def _states(b, k: int) -> dict:
    names = list(b.state_names)
    return {n: _deg(n, b.states[k, i]) for i, n in enumerate(names)}


def hopf_note(sp) -> str:
    """The notes column of a special point: a Hopf point's frequency, period and first Lyapunov coefficient."""
    note = ""
    if sp.type == PointType.HB:
        om, l1 = sp.data.get("frequency"), sp.data.get("lyapunov")
        if om is not None:
            note = f"omega {om:.3g} rad/s (period {2 * np.pi / om:.3g} s)"
        if l1 is not None:
            note += f", l1 {l1:.3g} ({'sub' if l1 > 0 else 'super'}critical)"
    return note


def sp_table(branches, par: str) -> list[str]:
    """Markdown table of the special points of `branches` (display units)."""
    out = [f"| branch | type | {par} deg | alpha deg | V m/s | beta deg | phi deg | p deg/s | r deg/s | stable "
           "before/after | notes |", "|---|---|---|---|---|---|---|---|---|---|---|"]
    for b in branches:
        names = list(b.state_names)
        for sp in sorted(b.special_points, key=lambda s: s.index):
            v = {n: _deg(n, sp.state[names.index(n)]) for n in ("alpha", "V", "beta", "phi", "p", "r")}
            v = {n: (0.0 if abs(val) < 1e-9 else val) for n, val in v.items()}
            note = hopf_note(sp)
            k = sp.index
            st = b.stable
            around = (f"{'s' if st[max(k - 1, 0)] else 'u'}/{'s' if st[min(k + 1, b.n_points - 1)] else 'u'}"
                      if st is not None else "")
            p = _deg(par, sp.parameter[b.parameter_name])
            out.append(f"| {b.id} | {sp.type.value} | {p:.4g} | {v['alpha']:.4g} | {v['V']:.4g} | {v['beta']:.3g} | "
                       f"{v['phi']:.3g} | {v['p']:.3g} | {v['r']:.3g} | {around} | {note} |")
    return out


def branch_line(b, par: str) -> str:
    names = list(b.state_names)
    col = {n: np.array([_deg(n, v) for v in b.states[:, names.index(n)]]) for n in ("alpha", "phi", "p", "r", "V")}
    pv = np.array([_deg(par, v) for v in b.parameter])
    return (f"branch {b.id}: {b.n_points} points, {par} {pv.min():.2f} ... {pv.max():.2f} deg, alpha "
            f"{col['alpha'].min():.1f} ... {col['alpha'].max():.1f} deg, V {col['V'].min():.0f} ... "
            f"{col['V'].max():.0f} m/s, |phi| up to {np.abs(col['phi']).max():.0f} deg, |p| up to "
            f"{np.abs(col['p']).max():.1f} deg/s, |r| up to {np.abs(col['r']).max():.1f} deg/s; "
            f"{int(np.sum(b.stable))} stable points; stopped: {b.stop_reason}")


def hifi_elevator(results: pathlib.Path) -> tuple[list[str], object]:
    case = load_case(CASES / "f16_hifi_elevator.yaml")
    res = run_continue(case, output=str(results / "f16_hifi_elevator.h5"), plots=False)
    title = "F-16 hifi: {} vs delta_h (500 ft/s trim, 10,000 ft, xcg 0.30)"
    paths = [save_diagram(str(results / f"f16_hifi_elevator_{y}.png"), res.branches, x="delta_h", y=[y],
                          title=title.format(y)) for y in ("alpha", "r", "phi")]
    amax = max(float(np.degrees(b.states[:, 1].max())) for b in res.branches)
    out = ["## (c) High-fidelity model: elevator continuation over the whole alpha range", "",
           "`cases/f16_hifi_elevator.yaml`: f16-hifi (NASA TP-1538 tables via the UMN simulation) at 10,000 ft, "
           "xcg 0.30, equilibria continued in the stabilator delta_h from the wings-level trim at 500 ft/s "
           "(thrust, aileron and rudder held at the trim's values), natural cubic splines on every table axis "
           "(the paper's choice; the UMN plant interpolates linearly), then branch discovery. The leading-edge-"
           "flap tables end at alpha = 45 deg; the definition extrapolates them above, where they are multiplied "
           "by d_lef = 0 (the flap is at its 25-deg limit from alpha of about 17 to 21 deg on, see docs/f16.md), "
           "so the continuation's alpha bound is the basic tables' -20 ... 90 deg. The deep-stall pitching-moment "
           "increment of TP-1538 has no table in the data set and is off (as in the UMN plant). The wind-tunnel "
           "tables are not mirror-symmetric (Cl, Cn and CY are not zero at beta = 0), so no branch has a mirror "
           "image and the 'symmetric' branch carries small beta, p and r that grow into steady turns and spiral "
           "dives as delta_h leaves its trim value.", "",
           f"{len(res.branches)} branch(es) in {res.runtime_s:.0f} s; alpha reached up to {amax:.1f} deg.", ""]
    out += [f"* {branch_line(b, 'delta_h')}" for b in res.branches]
    out += ["", "Special points (LP fold, HB Hopf, BP branch point; stable before/after: s/u at the neighbouring "
            "points):", ""]
    out += sp_table(res.branches, "delta_h")
    out += ["", "Plots: " + ", ".join(f"`{pathlib.Path(p).name}`" for p in paths), ""]
    return out, res


def family_lines(fam, parameter: str, period_digits: int) -> list[str]:
    """Report lines of one cycle family: orbits, the parameter's range (deg), period, the alpha amplitude, the
    stable orbits (every Floquet multiplier but the one nearest 1 inside the unit circle), the stop reason and
    the family's special points."""
    names = list(fam.state_names)
    de = np.degrees(fam.parameter)
    amp = np.degrees(fam.state_max[:, names.index("alpha")] - fam.state_min[:, names.index("alpha")])
    stab = [bool(np.all(np.abs(np.delete(m, np.argmin(np.abs(m - 1.0)))) < 1.0)) for m in fam.multipliers]
    d = period_digits
    out = [f"* {fam.id}: {fam.n_points} orbits, {parameter} {de.min():.4g} ... {de.max():.4g} deg, period "
           f"{fam.period.min():.{d}f} ... {fam.period.max():.{d}f} s, alpha amplitude (max - min) up to "
           f"{amp.max():.2f} deg, {sum(stab)} orbits stable (every Floquet multiplier but the one nearest "
           f"1 inside the unit circle); stopped: {fam.stop_reason}"]
    for sp in fam.special_points:
        out.append(f"  * {sp.type.value} at {parameter} {np.degrees(sp.parameter[fam.parameter_name]):.4g} deg")
    return out


def hifi_periodic(results: pathlib.Path, eq_h5: pathlib.Path) -> list[str]:
    case = _case_reading("f16_hifi_periodic.yaml", {"../results/f16_hifi_elevator.h5": str(eq_h5)})
    res = run_periodic(case, output=str(results / "f16_hifi_periodic.h5"))
    hb = hopf_points(res.branches[0])[case.periodic.hopf]
    names = list(res.branches[0].state_names)
    out = ["## (c2) High-fidelity model: limit cycles from a Hopf point", "",
           f"`cases/f16_hifi_periodic.yaml`: the family from Hopf point {case.periodic.hopf} along the main "
           f"branch (delta_h {_deg('delta_h', hb.parameter['delta_h']):.4g} deg, alpha "
           f"{_deg('alpha', hb.state[names.index('alpha')]):.4g} deg, omega {hb.data.get('frequency', float('nan')):.3g} "
           f"rad/s), collocation {case.periodic.options.ntst} x {case.periodic.options.ncol}, {res.runtime_s:.0f} s.", ""]
    for fam in res.periodic:
        out += family_lines(fam, "delta_h", period_digits=2)
    out += ["", "Plots (filled circles stable cycles, open circles unstable): "
            + ", ".join(f"`{pathlib.Path(q).name}`" for q in res.plot_paths), ""]
    return out


def _overlay(path: pathlib.Path, base, sched, x_base: str, x_sched: str, y: str, mark: float, title: str,
             transition: tuple[np.ndarray, np.ndarray]) -> str:
    """The baseline branches (against delta_h) and the scheduled system's (against delta_p) side by side,
    on the same axes; solid stable, dashed unstable, circles Hopf points, squares folds. `transition`:
    (alpha in deg, stable) of the scheduled system along the designed transition at delta_p = `mark`."""
    plt = style.pyplot()
    fig, axes = plt.subplots(1, 2, figsize=(11, 4.6), sharey=True, sharex=True)
    draw(axes[0], base, x_base, y)
    axes[0].set_title("baseline (f16-hifi), against delta_h", fontsize=10)
    a, st = transition
    for i0 in range(a.size - 1):
        kw = style.STABLE if st[i0] and st[i0 + 1] else style.UNSTABLE
        axes[1].plot([mark, mark], a[i0:i0 + 2], color=style.color(1), **kw)
    axes[1].plot([], [], color=style.color(1), label="designed transition", **style.STABLE)
    draw(axes[1], sched, x_sched, y)
    axes[1].set_title(f"delta_s(alpha) scheduled, against delta_p (transition at {mark:g} deg)", fontsize=10)
    axes[1].set_xlabel(x_sched)
    for ax in axes:
        ax.grid(True, alpha=0.3)
    fig.suptitle(title, fontsize=10)
    fig.tight_layout()
    return style.save_figure(fig, str(path))


def transition_stability(scase: Case, swap, schedule, dp0: float) -> dict:
    """Eigenvalues of the scheduled system (the case `scase`) at delta_p = dp0 (SI) along the swap branch
    `swap` (every third point inside the schedule). Every point of it is an equilibrium there up to the
    schedule's interpolation error (the largest residual is returned), so the points form a curve of
    equilibria at one delta_p and the eigenvalue along it is zero up to that error: 'stable' counts the
    others (the eigenvalue of smallest modulus left out; `lam0` holds it)."""
    ssys = build.build_system(scase, build.build_aircraft(scase))
    par = np.array(ssys.meta["par0"], dtype=float)
    par[0] = dp0
    ia = list(ssys.state_names).index("alpha")
    alpha, stable, resid, n_unstable, lam0 = [], [], 0.0, [], []
    for k in range(0, swap.n_points, 3):
        a = float(swap.parameter[k])
        if a <= schedule.start:
            continue
        x = np.array(swap.states[k], dtype=float)
        x[ia] = a
        resid = max(resid, float(np.max(np.abs(ssys.f(x, par)))))
        ev = np.linalg.eigvals(ssys.dfdx(x, par))
        k0 = int(np.argmin(np.abs(ev)))
        lam0.append(complex(ev[k0]))
        alpha.append(_deg("alpha", a))
        n_unstable.append(int(np.sum(np.delete(ev, k0).real > 0)))
        stable.append(n_unstable[-1] == 0)
    return {"alpha": np.array(alpha), "stable": np.array(stable), "residual": resid, "n_unstable": n_unstable,
            "lam0": np.array(lam0)}


def _runs_of(alpha: np.ndarray, stable: np.ndarray) -> str:
    """'a ... b' alpha ranges (deg) where `stable` holds."""
    out, i = [], 0
    while i < alpha.size:
        if stable[i]:
            j = i
            while j + 1 < alpha.size and stable[j + 1]:
                j += 1
            out.append(f"{alpha[i]:.1f} ... {alpha[j]:.1f}")
            i = j + 1
        else:
            i += 1
    return ", ".join(out) or "none"


def tailoring(results: pathlib.Path, base_res) -> list[str]:
    """The swap (schedule), the scheduled system and the time history; `base_res` the hifi elevator run."""
    tcase = load_case(CASES / "f16_tailor.yaml")
    sched_csv = results / "f16_tailor_schedule.csv"
    tr = run_tailor(tcase, output=str(results / "f16_tailor.h5"), schedule_csv=str(sched_csv))
    s = tr.schedule
    dp0 = _deg("delta_p", tcase.controls["delta_p"])
    a = np.degrees(s.breakpoints)
    v = np.degrees(s.values)
    a0 = _deg("alpha", tr.start_state[1])          # the swap's start: alpha is the second state
    out = ["## (d) Tailoring the F-16: a stabilator-increment schedule delta_s(alpha)", "",
           "The F-16 has no second pitch effector (no thrust vectoring; thrust acts through the c.g.), so the "
           "paper's secondary control is here a scheduled increment delta_s added to the pilot's stabilator "
           "command delta_p, the stabilator angle every table reads being delta_h = delta_p + delta_s within the "
           "travel +-25 deg (`cases/f16_hifi_split/aircraft.yaml`: f16-hifi with that split, identical to "
           "f16-hifi at delta_s = 0). Step 4 of the paper (`f4bif tailor cases/f16_tailor.yaml`): delta_p fixed at "
           f"{dp0:g} deg, just short of the first bifurcation met nose-up on the baseline branch (table above), "
           "alpha made the free parameter and delta_s an unknown.", "",
           f"Start equilibrium at delta_p = {dp0:g} deg: alpha {a0:.2f} deg. "
           f"Schedule: {s.breakpoints.size} breakpoints, alpha {a.min():.2f} ... {a.max():.2f} deg, delta_s "
           f"{v.min():.3f} ... {v.max():.3f} deg (at the end {v[-1]:.3f} deg, held beyond); "
           f"{len(tr.travel_exceeded)} breakpoints beyond the travel; {tr.runtime_s:.0f} s.", ""]
    # step 5: the scheduled system continued in delta_p
    scase = _case_reading("f16_scheduled.yaml", {"../results/f16_tailor_schedule.csv": str(sched_csv)})
    sres = run_continue(scase, output=str(results / "f16_scheduled.h5"), plots=False)
    ts = transition_stability(scase, tr.branch, s, tcase.controls["delta_p"])
    plot = _overlay(results / "f16_scheduled_alpha.png", base_res.branches, sres.branches, "delta_h", "delta_p",
                    "alpha", dp0, "F-16 hifi, 10,000 ft: equilibria without and with the delta_s(alpha) schedule",
                    (ts["alpha"], ts["stable"]))
    out += ["Step 5 (`cases/f16_scheduled.yaml`): the scheduled system (delta_s = 0 below the schedule's start, "
            "delta_s(alpha) above) continued in delta_p from the same 500 ft/s trim. "
            f"{len(sres.branches)} branch(es), {sres.runtime_s:.0f} s. By construction every point of the swap "
            f"branch is an equilibrium of the scheduled system at delta_p = {dp0:g} deg (largest residual there "
            f"{ts['residual']:.1e}, the schedule's interpolation error): the designed transition, a vertical line "
            f"from alpha {ts['alpha'].min():.1f} to {ts['alpha'].max():.1f} deg. Along it one eigenvalue of the "
            f"scheduled system is the curve's own direction (|lambda| at most {np.abs(ts['lam0']).max():.1e} 1/s); "
            f"the others ({ts['alpha'].size} points) all have negative real parts for alpha "
            f"{_runs_of(ts['alpha'], ts['stable'])} deg; elsewhere up to {max(ts['n_unstable'])} are in the right "
            "half-plane.", ""]
    out += [f"* {branch_line(b, 'delta_p')}" for b in sres.branches]
    out += [""] + sp_table(sres.branches, "delta_p") + [""]
    # step 6: time histories
    hcase = _case_reading("f16_tailor_simulate.yaml", {"../results/f16_tailor_schedule.csv": str(sched_csv)})
    sch, base = run_simulate_pair(hcase, output=str(results / "f16_tailor_simulate.h5"))
    series = [n for n in ("alpha", "q", "V", "beta", "phi", "p", "r") if n in sch.result.state_names]
    th = save_time_history(str(results / "f16_tailor_simulate.png"), [("baseline", base.result),
                                                                       ("scheduled", sch.result)], series,
                           title="F-16 hifi: delta_p stepped past the departure, baseline vs scheduled")
    out += ["Time history (`cases/f16_tailor_simulate.yaml`, `run_simulate_pair`: the same start and inputs "
            "with and without the schedule):", ""]
    for label, r in (("baseline", base.result), ("scheduled", sch.result)):
        names = list(r.state_names)
        al = np.degrees(r.x[:, names.index("alpha")])
        tail = r.t >= r.t[-1] - 20.0
        ph = np.degrees(r.x[:, names.index("phi")])
        rr = np.degrees(r.x[:, names.index("r")])
        out.append(f"* {label}: {r.t[-1] - r.t[0]:g} s, {r.message or 'end reached'}; alpha {al.min():.2f} ... "
                   f"{al.max():.2f} deg, over the last 20 s alpha {al[tail].min():.2f} ... {al[tail].max():.2f} deg, "
                   f"phi {ph[tail].min():.1f} ... {ph[tail].max():.1f} deg, r {rr[tail].min():.2f} ... "
                   f"{rr[tail].max():.2f} deg/s")
    out += ["", "Plots: " + ", ".join(f"`{pathlib.Path(q).name}`" for q in tr.plot_paths + [plot, th]), ""]
    return out
