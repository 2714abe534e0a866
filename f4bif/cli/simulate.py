"""`f4bif simulate CASE`: a time history with control programs, schedules, feedback and actuator limits."""

from __future__ import annotations

import click

from f4bif import units
from f4bif.cli._common import Progress, handle_errors, output_options
from f4bif.io.case import load_case
from f4bif.files import output_lock
from f4bif.runs.outputs import check_outputs
from f4bif.runs.simulate import run_simulate


@click.command("simulate")
@click.argument("case_file", metavar="CASE", type=click.Path(dir_okay=False))
@click.option("-o", "--output", type=click.Path(dir_okay=False), default=None,
              help="Result file (default: output.h5 of the case, else results/<name>.h5).")
@click.option("--no-schedules", is_flag=True, help="Run without the case's schedules.")
@click.option("--no-feedback", is_flag=True, help="Run without the feedback laws of `simulate.feedback`.")
@click.option("--no-plots", is_flag=True, help="Write the HDF5 time history only.")
@output_options
@handle_errors
def simulate_cmd(case_file: str, output: str | None, no_schedules: bool, no_feedback: bool,
                 no_plots: bool, output_dir: str | None, allow_outside: bool) -> None:
    """Integrate the aircraft of CASE over `simulate.t_end` seconds from the `start` section (trim, explicit
    state, a point of an equilibrium result) or from `simulate.from_periodic` (a point on a periodic orbit),
    with the control programs, feedback laws and actuators of its `simulate` section and the case's
    schedules (--no-schedules --no-feedback: the same inputs on the original aircraft). Writes the group `simulation` (states, controls, load factors, flight-path angle, altitude
    rate; display units) to HDF5 and plots the states against time, and over the equilibrium diagram
    when `simulate.plots.equilibria` names a result file. A run that reaches the edge of the aerodynamic
    tables stops there with a message naming the state.

    Example: f4bif simulate cases/fig9_time_history.yaml
    """
    case = load_case(case_file)
    case.require("simulate", "simulate")
    outs = check_outputs(case, "simulate", output=output, output_dir=output_dir, allow_outside=allow_outside,
                         plots=not no_plots)
    with output_lock(outs.h5), Progress(5, desc="simulate") as bar:
        out = run_simulate(case, output=outs.h5, plots=not no_plots,
                           use_schedules=False if no_schedules else None, use_feedback=not no_feedback,
                           progress=bar)
    r = out.result
    click.echo(f"{r.t.size} samples, t = {r.t[0]:.4g} ... {r.t[-1]:.4g} s, {r.nfev} evaluations, "
               f"in {out.runtime_s:.2f} s -> {out.h5_path}")
    click.echo(f"  {r.message}")
    for e in r.events:
        if e.kind in ("engage", "disengage"):
            click.echo(f"  {e.message}")
    for name in ("alpha", "beta", "V", "p"):
        if name in r.state_names:
            v = units.to_display(name, r.state(name))
            click.echo(f"  {name}: start {v[0]:.4g}, end {v[-1]:.4g}, min {v.min():.4g}, max {v.max():.4g} "
                       f"{units.display_unit(name)}")
    for p in out.plot_paths:
        click.echo(f"  plot {p}")
    if r.status < 0:
        raise SystemExit(1)
