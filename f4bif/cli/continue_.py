"""`f4bif continue CASE`: continue equilibria (and discover branches) and write HDF5 and plots."""

from __future__ import annotations

import click

from f4bif.cli._common import Progress, handle_errors, numerical_exit, output_options
from f4bif.io.case import load_case
from f4bif.io.points import points_table
from f4bif.files import output_lock
from f4bif.runs.continue_ import max_steps_notes, run_continue
from f4bif.runs.outputs import check_outputs


@click.command("continue")
@click.argument("case_file", metavar="CASE", type=click.Path(dir_okay=False))
@click.option("-o", "--output", type=click.Path(dir_okay=False), default=None,
              help="Result file (default: output.h5 of the case, else results/<name>.h5).")
@click.option("--no-plots", is_flag=True, help="Write the HDF5 result only.")
@output_options
@handle_errors
def continue_cmd(case_file: str, output: str | None, no_plots: bool, output_dir: str | None,
                 allow_outside: bool) -> None:
    """Continue the equilibrium branch of CASE in its free parameter; with `discover: true` also find
    the other branches. Writes the HDF5 result and the case's plots, then lists the special points.

    Example: f4bif continue cases/fig1_baseline.yaml
    """
    case = load_case(case_file)
    outs = check_outputs(case, "continue", output=output, output_dir=output_dir, allow_outside=allow_outside,
                         plots=not no_plots)
    with output_lock(outs.h5), Progress(7 if case.continuation.discover else 6, desc="continue") as bar:
        res = run_continue(case, output=outs.h5, plots=not no_plots, progress=bar)
    n = sum(b.n_points for b in res.branches)
    click.echo(f"{len(res.branches)} branch(es), {n} points in {res.runtime_s:.2f} s -> {res.h5_path}")
    for b in res.branches:
        if b.stop_reason:
            click.echo(f"  branch {b.label or b.id}: {b.n_points} points, stopped: {b.stop_reason}")
    for note in max_steps_notes(res.branches, case):
        click.echo(note)
    for p in res.plot_paths:
        click.echo(f"  plot {p}")
    click.echo(points_table(res.branches, states=("alpha", "beta", "p")
                            if {"alpha", "beta", "p"} <= set(res.branches[0].state_names) else None))
    numerical_exit([b.stop_reason for b in res.branches])
