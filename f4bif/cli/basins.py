"""`f4bif basins CASE`: which attractor each initial condition of a slice (or box) ends on."""

from __future__ import annotations

import sys

import click

from f4bif.cli._common import EXIT_INTERRUPTED, Progress, handle_errors, quiet
from f4bif.io.case import load_case
from f4bif.runs.basins import BasinsInterrupted, run_basins


class Counter:
    """A tqdm bar counting trajectories or runs on stderr, only under a terminal (and not with --quiet)."""

    def __init__(self, total: int | None = None, unit: str = "trajectory"):
        self._bar = None
        if not quiet() and sys.stderr.isatty():
            from tqdm import tqdm  # deferred: the progress bar only under a terminal
            self._bar = tqdm(total=total, file=sys.stderr, unit=unit, leave=False)

    def __call__(self, k: int) -> None:
        if self._bar is not None:
            self._bar.update(k)

    def close(self) -> None:
        if self._bar is not None:
            self._bar.close()


def cluster_options(fn):
    """--scheduler, --workers, --threads, --chunk, --resume (shared with `f4bif sweep`)."""
    for opt in reversed([
        click.option("--scheduler", metavar="ADDRESS", default=None,
                     help="Address of a running Dask scheduler (e.g. tcp://10.0.0.5:8786)."),
        click.option("--workers", type=click.IntRange(min=1), default=None,
                     help="Worker processes on a Dask LocalCluster (default: run in this process)."),
        click.option("--threads", is_flag=True, help="LocalCluster workers as threads of this process."),
        click.option("--chunk", type=click.IntRange(min=1), default=None, help="Work items per chunk."),
        click.option("--resume", is_flag=True, help="Reuse the chunks an interrupted run kept."),
        click.option("--connect-timeout", type=click.FloatRange(min=0.1), default=10.0, show_default=True,
                     help="Seconds to wait for the Dask scheduler."),
    ]):
        fn = opt(fn)
    return fn


@click.command("basins")
@click.argument("case_file", metavar="CASE", type=click.Path(dir_okay=False))
@click.option("-o", "--output", type=click.Path(dir_okay=False), default=None,
              help="Result file (default: output.h5 of the case).")
@click.option("--no-plots", is_flag=True, help="Write the HDF5 result only.")
@cluster_options
@handle_errors
def basins_cmd(case_file: str, output: str | None, no_plots: bool, scheduler: str | None, workers: int | None,
               threads: bool, chunk: int | None, resume: bool, connect_timeout: float) -> None:
    """Run every initial condition of the `basins` section of CASE (a grid over a slice of one or two
    states, or Sobol points in a box; the other states from a reference equilibrium) with the case's
    controls, schedules and feedback, and name the attractor each ends on: an equilibrium or periodic
    orbit of a result file, a new one found by clustering, "left the tables" or "not settled". Writes the
    group `basins` (labels, distances, settle times, final states) and the basin map; prints the
    fraction each attractor takes. Chunks run here, on a local Dask cluster (--workers N) or on a running
    one (--scheduler ADDRESS); Ctrl-C keeps the finished chunks for --resume.

    Example: f4bif basins cases/fig10_basins.yaml --workers 2
    """
    case = load_case(case_file)
    case.require("basins", "basins")
    bar = Counter()
    try:
        with Progress(5, desc="basins") as stages:
            out = run_basins(case, output=output, plots=not no_plots, scheduler=scheduler, workers=workers,
                             processes=not threads, chunk=chunk, resume=resume, progress=stages, count=bar,
                             timeout_s=connect_timeout)
    except BasinsInterrupted as err:
        bar.close()
        click.echo(f"interrupted: {err}", err=True)
        sys.exit(EXIT_INTERRUPTED)
    bar.close()
    click.echo(f"{out.n} trajectories on {out.where} in {out.runtime_s:.2f} s -> {out.h5_path}"
               + (f" ({out.chunks_resumed} chunk(s) resumed)" if out.chunks_resumed else ""))
    for a in out.attractors:
        st = {True: "stable", False: "unstable", None: "stability unknown"}[a.stable]
        click.echo(f"  attractor {a.label}: {a.kind}, {st}")
    for name, f in out.fractions.items():
        click.echo(f"  {name}: {f:.1%}")
    for p in out.plot_paths:
        click.echo(f"  plot {p}")
