"""`f4bif periodic CASE`: continue the limit cycles born at a Hopf point of the case's equilibrium branch."""

from __future__ import annotations

import os

import click

from f4bif import units
from f4bif.cli._common import Progress, handle_errors, numerical_exit, output_options
from f4bif.errors import CaseError
from f4bif.io.case import load_case
from f4bif.io.points import points_table
from f4bif.files import output_lock
from f4bif.runs.cycles2 import cycle_curve_output, run_cycle_curve
from f4bif.runs.outputs import RESULT_SUFFIXES, check_outputs, check_paths
from f4bif.runs.periodic import run_periodic


@click.command("periodic")
@click.argument("case_file", metavar="CASE", type=click.Path(dir_okay=False))
@click.option("-o", "--output", type=click.Path(dir_okay=False), default=None,
              help="Result file (default: output.h5 of the case, else results/<name>.h5).")
@click.option("--no-plots", is_flag=True, help="Write the HDF5 result only.")
@click.option("--curve", "curve_file", type=click.Path(dir_okay=False), default=None,
              help="Instead: continue the LPC, PD or NS (torus) curve through a special point of this periodic "
                   "result file in two parameters (its own and --second).")
@click.option("--label", "label", type=int, default=None,
              help="With --curve: the LAB of an LPC, PD or NS point (or of an R1, R2, LPPD, LPNS, PDNS point "
                   "of a curve), as `f4bif points` numbers them.")
@click.option("--second", default=None, help="With --curve: the second parameter (e.g. delta_a).")
@click.option("--second-range", nargs=2, type=float, default=None,
              help="With --curve: range LO HI of the second parameter (display units; default its travel).")
@output_options
@handle_errors
def periodic_cmd(case_file: str, output: str | None, no_plots: bool, curve_file: str | None,
                 label: int | None, second: str | None, second_range, output_dir: str | None,
                 allow_outside: bool) -> None:
    """Continue the periodic orbits of CASE from the Hopf point chosen in its `periodic:` section
    (orthogonal collocation, Floquet multipliers, LPC/PD/NS located). Writes the equilibrium branch and
    the cycle family to HDF5, the amplitude diagram and phase portraits, then lists the special points.

    With --curve RESULT.h5 --label N --second NAME (AUTO-07p's ISW=2 at an LPC, PD or TR label): the
    fold-of-cycles (N an LPC), period-doubling (N a PD) or torus (N an NS) curve in the family's
    parameter and NAME, with the case's `periodic` settings, the codim-2 points R1-R4, LPPD, LPNS, PDNS
    and NSNS located or bracketed; written to RESULT_curveN.h5 (group cycle_curves; and .png; with
    --output-dir into that directory). N may
    also be an R1, R2, LPPD, LPNS or PDNS point of such a curve (R1: its LPC curve, R2: its PD curve).

    Example: f4bif periodic cases/fig2_wing_rock.yaml
    """
    case = load_case(case_file)
    case.require("periodic", "periodic")
    if curve_file is not None:
        if output is None and output_dir is not None:
            if os.path.exists(output_dir) and not os.path.isdir(output_dir):
                raise CaseError("is not a directory", key="--output-dir", value=output_dir)
            output = os.path.join(output_dir, os.path.basename(cycle_curve_output(curve_file, label or 0)))
        _curve(case, curve_file, label, second, second_range, output, no_plots)
        return
    for opt, v in (("--label", label), ("--second", second), ("--second-range", second_range)):
        if v is not None:
            raise CaseError("needs --curve RESULT.h5", key=opt, value=v if opt != "--second-range" else
                            " ".join(f"{x:g}" for x in v))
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


def _curve(case, curve_file: str, label: int | None, second: str | None, second_range, output: str | None,
           no_plots: bool) -> None:
    """`periodic --curve`: the curve through LAB `label` of `curve_file`."""
    if label is None:
        raise CaseError("give the LAB of an LPC, PD or NS point (see `f4bif points RESULT.h5`)", key="--label")
    if second is None:
        raise CaseError("give the second parameter of the curve (e.g. delta_a)", key="--second")
    out = cycle_curve_output(curve_file, label, output)
    if not out.lower().endswith(RESULT_SUFFIXES):
        raise CaseError(f"a result file must end with {' or '.join(RESULT_SUFFIXES)}", key="--output", value=out)
    paths = {"--output": out}
    if not no_plots:
        png = os.path.splitext(out)[0] + ".png"
        paths[png] = png
    check_paths(case, paths)
    with output_lock(out), Progress(4, desc="periodic --curve") as bar:
        res = run_cycle_curve(case, curve_file, label, second, second_range, output=out, plots=not no_plots,
                              progress=bar)
    c = res.curve
    a, b = c.parameter_names
    click.echo(f"{c.kind} {c.id} through LAB {label} ({res.start.type.value}): {c.n_points} points, "
               f"{a} {_span(a, c.pa)}, {b} {_span(b, c.pb)}, period {c.period.min():.4g} ... "
               f"{c.period.max():.4g} s in {res.runtime_s:.2f} s -> {res.h5_path}")
    click.echo(f"  stopped: {c.stop_reason}")
    for p in res.plot_paths:
        click.echo(f"  plot {p}")
    if c.special_points:
        click.echo(points_table([], curves=[c]))
    numerical_exit([c.stop_reason])


def _span(name: str, v) -> str:
    lo, hi = units.to_display(name, v.min()), units.to_display(name, v.max())
    return f"{lo:.4g} ... {hi:.4g} {units.display_unit(name)}".rstrip()
