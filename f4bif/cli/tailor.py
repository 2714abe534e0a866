"""`f4bif tailor CASE`: the state-control swap run that writes a control schedule (paper §5 step 4, fig. 7)."""

from __future__ import annotations

import click
import numpy as np

from f4bif import units
from f4bif.cli import main
from f4bif.cli._common import Progress, handle_errors
from f4bif.io.case import load_case


@main.command("tailor")
@click.argument("case_file", metavar="CASE", type=click.Path(dir_okay=False))
@click.option("-o", "--output", type=click.Path(dir_okay=False), default=None,
              help="Result file (default: output.h5 of the case, else results/<name>.h5).")
@click.option("--no-plots", is_flag=True, help="Write the HDF5 result and the CSV schedule only.")
@click.option("--modal", "modal_file", type=click.Path(dir_okay=False), default=None,
              help="Instead: modal report and control ranking at a special point of this result file.")
@click.option("--curve", "curve_file", type=click.Path(dir_okay=False), default=None,
              help="Instead: continue the fold (LP) or Hopf (HB) curve through a special point of this result "
                   "file in two parameters (its own and --second).")
@click.option("--label", "label", type=int, default=1, show_default=True,
              help="With --modal/--curve: the LAB of the special point (as `f4bif points` numbers them).")
@click.option("--second", default="delta_tv", show_default=True, help="With --curve: the second parameter.")
@click.option("--second-range", nargs=2, type=float, default=None,
              help="With --curve: range of the second parameter (display units; default its travel).")
@handle_errors
def tailor_cmd(case_file: str, output: str | None, no_plots: bool, modal_file: str | None,
               curve_file: str | None, label: int, second: str, second_range) -> None:
    """Fix the original free parameter at its `controls` value, make `tailor.state` the free parameter
    and `tailor.control` an unknown, continue over [tailor.min, tailor.max] and write the schedule
    control(state) as HDF5 (group `schedule` of the result) and CSV (display units), checking the
    control's travel.

    With --modal RESULT.h5 --label N (paper §5 step 3): the eigenvector of the critical eigenvalue at
    special point N of RESULT (table, dominant states, plane of symmetry, bar plot beside RESULT) and
    the controls ranked by the exact sensitivity of that eigenvalue; the case supplies the model.
    With --curve RESULT.h5 --label N --second NAME: the fold curve (N an LP) or Hopf curve (N an HB)
    in the branch's parameter and NAME, with cusp, Bogdanov-Takens, zero-Hopf, generalised and double
    Hopf points located; written to RESULT_curveN.h5 (and .png).

    Example: f4bif tailor cases/fig7_tailor.yaml
    """
    from f4bif.errors import CaseError, DataError
    from f4bif.tailoring.run import run_tailor
    case = load_case(case_file)
    if modal_file is not None:
        _modal(case, modal_file, label, plots=not no_plots)
        return
    if curve_file is not None:
        _curve(case, curve_file, label, second, second_range, output, plots=not no_plots)
        return
    with Progress(5, desc="tailor") as bar:
        try:
            res = run_tailor(case, output=output, plots=not no_plots, progress=bar)
        except DataError as err:   # from the model's tables or settings (run_tailor builds the aircraft)
            raise CaseError.wrap(err, file=case.path, prefix="model") from None
    s = res.schedule
    su, cu = units.display_unit(s.state), units.display_unit(s.control)
    click.echo(f"schedule {s.control}({s.state}): {s.breakpoints.size} points, {s.state} "
               f"{units.to_display(s.state, s.start):.4g} .. {units.to_display(s.state, s.end):.4g} {su}, "
               f"in {res.runtime_s:.2f} s")
    for frac in (0.0, 0.25, 0.5, 0.75, 1.0):
        xi = s.start + frac * (s.end - s.start)
        click.echo(f"  {s.state} = {units.to_display(s.state, xi):8.3f} {su}:  {s.control} = "
                   f"{units.to_display(s.control, res.value_at(xi)):8.3f} {cu}")
    for m in res.messages:
        click.echo(f"warning: {m}", err=True)
    click.echo(f"  -> {res.h5_path} (group schedule), {res.csv_path}")
    for p in res.plot_paths:
        click.echo(f"  plot {p}")


def _point(path: str, label: int):
    from f4bif.errors import CaseError
    from f4bif.io.hdf5 import read_results
    res = read_results(path)
    pts = [(b, sp) for b in res.branches for sp in b.special_points]
    if not 1 <= label <= len(pts):
        raise CaseError(f"the result has special points 1..{len(pts)}", key="--label", value=label)
    return pts[label - 1]


def _system_for(case, b):
    """The case's aircraft system with the branch's parameter free (its scale kept), schedules applied."""
    from f4bif.errors import CaseError, DataError
    from f4bif.model import Aircraft
    from f4bif.model.equations import CONTROL_NAMES
    try:
        ac = Aircraft.from_config(**case.model)
    except DataError as err:
        raise CaseError.wrap(err, file=case.path, prefix="model") from None
    free = b.parameter_name if b.parameter_name in CONTROL_NAMES else "delta_stab"
    system = ac.as_system(free=free, controls=case.controls, scale=float(b.options.get("scale", 1.0)))
    if case.schedules:
        from f4bif.pipeline import build_schedules
        from f4bif.tailoring.scheduled import scheduled_system
        meta = dict(system.meta)
        system = scheduled_system(system, build_schedules(case))
        system.meta = {**meta, **system.meta}
    return system


def _curve(case, path, label, second, second_range, output, plots) -> None:
    import os

    from f4bif.continuation.codim2.curves import curve_from_point
    from f4bif.errors import CaseError
    from f4bif.io.hdf5 import write_results
    from f4bif.io.points import points_table
    from f4bif.facts import CONTROL_TRAVEL
    b, sp = _point(path, label)
    system = _system_for(case, b)
    if second not in system.par_names or second == b.parameter_name:
        raise CaseError(f"must be a control other than {b.parameter_name} ({', '.join(system.par_names)})",
                        key="--second", value=second)
    lo, hi = second_range if second_range else CONTROL_TRAVEL[second]
    opts = case.continuation_options()
    try:
        curve = curve_from_point(system, system.meta["par0"], b, sp, second, opts,
                                 p2_range=(units.from_display(second, lo), units.from_display(second, hi)))
    except ValueError as err:
        raise CaseError(str(err), key="--label", value=label) from None
    out = output or os.path.splitext(path)[0] + f"_curve{label}.h5"
    write_results(out, branches=[curve], case_text=case.text, settings=case.settings,
                  meta={"case_name": case.name, "command": "tailor --curve"})
    click.echo(f"{curve.kind}: {curve.n_points} points ({curve.stop_reason}) -> {out}")
    if curve.special_points:
        click.echo(points_table([curve]))
    if plots:
        from f4bif.plot.two_parameter import save_two_parameter
        click.echo(f"  plot {save_two_parameter(os.path.splitext(out)[0] + '.png', [curve])}")


def _modal(case, path: str, label: int, plots: bool) -> None:
    import os

    from f4bif.tailoring.modal import modal_at_point, save_modal_plot
    b, sp = _point(path, label)
    system = _system_for(case, b)
    rep, ranking = modal_at_point(system, system.meta["par0"], b, sp)
    t = getattr(sp.type, "value", str(sp.type))
    click.echo(f"special point {label}: {t} on branch {b.label or b.id}, "
               + ", ".join(f"{k} = {units.to_display(k, v):.5g} {units.display_unit(k)}"
                           for k, v in sp.parameter.items()))
    click.echo(rep.table())
    click.echo("controls ranked by |d Re lambda / d control| per display unit (total: equilibrium moving; "
               "partial: state held):")
    for c in ranking:
        u = units.display_unit(c.name) or "unit"
        f = units.from_display(c.name, 1.0)
        tot = "undefined (f_x singular)" if not np.isfinite(c.dlambda) else f"{c.dlambda.real * f:+.4g}{c.dlambda.imag * f:+.4g}i"
        click.echo(f"  {c.name:>10}: total {tot}, partial {c.dlambda_partial.real * f:+.4g}"
                   f"{c.dlambda_partial.imag * f:+.4g}i per {u}")
    if plots:
        out = os.path.splitext(path)[0] + f"_mode{label}.png"
        click.echo(f"  plot {save_modal_plot(out, rep)}")
