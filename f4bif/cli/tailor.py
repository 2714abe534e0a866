"""`f4bif tailor CASE`: the state-control swap run that writes a control schedule (paper §5 step 4, fig. 7)."""

from __future__ import annotations

import click

from f4bif import units
from f4bif.cli import main
from f4bif.cli._common import Progress, handle_errors
from f4bif.io.case import load_case


@main.command("tailor")
@click.argument("case_file", metavar="CASE", type=click.Path(dir_okay=False))
@click.option("-o", "--output", type=click.Path(dir_okay=False), default=None,
              help="Result file (default: output.h5 of the case, else results/<name>.h5).")
@click.option("--no-plots", is_flag=True, help="Write the HDF5 result and the CSV schedule only.")
@handle_errors
def tailor_cmd(case_file: str, output: str | None, no_plots: bool) -> None:
    """Fix the original free parameter at its `controls` value, make `tailor.state` the free parameter
    and `tailor.control` an unknown, continue over [tailor.min, tailor.max] and write the schedule
    control(state) as HDF5 (group `schedule` of the result) and CSV (display units), checking the
    control's travel.

    Example: f4bif tailor cases/fig7_tailor.yaml
    """
    from f4bif.tailoring.run import run_tailor
    case = load_case(case_file)
    with Progress(5, desc="tailor") as bar:
        res = run_tailor(case, output=output, plots=not no_plots, progress=bar)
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
