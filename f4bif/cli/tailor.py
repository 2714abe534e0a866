"""`f4bif tailor CASE`: the state-control swap run that writes a control schedule (paper §5 step 4, fig. 7)."""

from __future__ import annotations

import os

import click
import numpy as np

from f4bif import units
from f4bif.cli._common import Progress, handle_errors, output_options
from f4bif.files import output_lock
from f4bif.io.case import load_case
from f4bif.io.points import points_table
from f4bif.runs.outputs import check_outputs, check_paths
from f4bif.runs.tailor import curve_output, modal_plot, run_curve, run_modal, run_tailor


@click.command("tailor")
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
@output_options
@handle_errors
def tailor_cmd(case_file: str, output: str | None, no_plots: bool, modal_file: str | None,
               curve_file: str | None, label: int, second: str, second_range, output_dir: str | None,
               allow_outside: bool) -> None:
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
    case = load_case(case_file)
    if modal_file is not None:
        if not no_plots:
            plot_path = modal_plot(modal_file, label)
            check_paths(case, {plot_path: plot_path})
        _echo_modal(run_modal(case, modal_file, label, plots=not no_plots), label)
        return
    if curve_file is not None:
        out = curve_output(curve_file, label, output)
        paths = [out] + ([os.path.splitext(out)[0] + ".png"] if not no_plots else [])
        check_paths(case, {p: p for p in paths})
        _echo_curve(run_curve(case, curve_file, label, second, second_range, output=output, plots=not no_plots))
        return
    case.require("tailor", "tailor")
    outs = check_outputs(case, "tailor", output=output, output_dir=output_dir, allow_outside=allow_outside,
                         plots=not no_plots)
    with output_lock(outs.h5), Progress(5, desc="tailor") as bar:
        res = run_tailor(case, output=outs.h5, schedule_csv=outs.csv, plots=not no_plots, progress=bar)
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


def _echo_curve(res) -> None:
    curve = res.curve
    click.echo(f"{curve.kind}: {curve.n_points} points ({curve.stop_reason}) -> {res.h5_path}")
    if curve.special_points:
        click.echo(points_table([curve]))
    for p in res.plot_paths:
        click.echo(f"  plot {p}")


def _echo_modal(res, label: int) -> None:
    b, sp, rep = res.branch, res.point, res.report
    t = getattr(sp.type, "value", str(sp.type))
    click.echo(f"special point {label}: {t} on branch {b.label or b.id}, "
               + ", ".join(f"{k} = {units.to_display(k, v):.5g} {units.display_unit(k)}"
                           for k, v in sp.parameter.items()))
    click.echo(rep.table())
    click.echo("controls ranked by |d Re lambda / d control| per display unit (total: equilibrium moving; "
               "partial: state held):")
    for c in res.ranking:
        u = units.display_unit(c.name) or "unit"
        f = units.from_display(c.name, 1.0)
        tot = "undefined (f_x singular)" if not np.isfinite(c.dlambda) else f"{c.dlambda.real * f:+.4g}{c.dlambda.imag * f:+.4g}i"
        click.echo(f"  {c.name:>10}: total {tot}, partial {c.dlambda_partial.real * f:+.4g}"
                   f"{c.dlambda_partial.imag * f:+.4g}i per {u}")
    for p in res.plot_paths:
        click.echo(f"  plot {p}")
