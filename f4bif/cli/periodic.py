"""`f4bif periodic CASE`: continue the limit cycles born at a Hopf point of the case's equilibrium branch."""

from __future__ import annotations

import click

from f4bif import units
from f4bif.cli._common import Progress, handle_errors, numerical_exit, output_options
from f4bif.io.case import load_case
from f4bif.io.points import points_table
from f4bif.files import output_lock
from f4bif.runs.outputs import check_outputs
from f4bif.runs.periodic import run_periodic


@click.command("periodic")
@click.argument("case_file", metavar="CASE", type=click.Path(dir_okay=False))
@click.option("-o", "--output", type=click.Path(dir_okay=False), default=None,
              help="Result file (default: output.h5 of the case, else results/<name>.h5).")
@click.option("--no-plots", is_flag=True, help="Write the HDF5 result only.")
@output_options
@handle_errors
def periodic_cmd(case_file: str, output: str | None, no_plots: bool, output_dir: str | None,
                 allow_outside: bool) -> None:
    """Continue the periodic orbits of CASE from the Hopf point chosen in its `periodic:` section
    (orthogonal collocation, Floquet multipliers, LPC/PD/NS located). Writes the equilibrium branch and
    the cycle family to HDF5, the amplitude diagram and phase portraits, then lists the special points.

    Example: f4bif periodic cases/fig2_wing_rock.yaml
    """
    case = load_case(case_file)
    case.require("periodic", "periodic")
    outs = check_outputs(case, "periodic", output=output, output_dir=output_dir, allow_outside=allow_outside,
                         plots=not no_plots)
    with output_lock(outs.h5), Progress(6, desc="periodic") as bar:
        res = run_periodic(case, output=outs.h5, plots=not no_plots, progress=bar)
    for pb in res.periodic:
        name = pb.parameter_name
        lo, hi = units.to_display(name, pb.parameter.min()), units.to_display(name, pb.parameter.max())
        click.echo(f"{pb.label or pb.id} ({pb.source}): {pb.n_points} orbits, {name} {lo:.4g} ... {hi:.4g} "
                   f"{units.display_unit(name)}, period {pb.period.min():.4g} ... {pb.period.max():.4g} s, "
                   f"max |mu_trivial - 1| = {pb.trivial_multiplier_error.max():.2e}")
        click.echo(f"  stopped: {pb.stop_reason}")
    click.echo(f"periodic continuation {res.timings.get('periodic_s', 0.0):.2f} s -> {res.h5_path}")
    pb = res.periodic[0]
    for p in res.plot_paths:
        click.echo(f"  plot {p}")
    states = ("alpha", "beta", "p") if {"alpha", "beta", "p"} <= set(pb.state_names) else None
    click.echo(points_table(res.branches, res.periodic, states=states))
    numerical_exit([b.stop_reason for b in res.branches + res.periodic])
