"""`f4bif sweep CASE --param KEY=VALUES ...`: the case repeated over values of its keys."""

from __future__ import annotations

import sys

import click

from f4bif.cli._common import EXIT_INTERRUPTED, Progress, handle_errors
from f4bif.cli.basins import Counter, cluster_options
from f4bif.errors import CaseError
from f4bif.io.case import load_case
from f4bif.runs.sweep import COMMANDS, parse_values, run_sweep


def _params(specs: tuple[str, ...], case_file: str) -> dict[str, list[float]]:
    out = {}
    for s in specs:
        key, sep, vals = s.partition("=")
        if not sep or not key.strip():
            raise CaseError(f"--param {s!r}: needs KEY=VALUES (e.g. controls.thrust=40000,60000)", file=case_file)
        try:
            out[key.strip()] = parse_values(vals)
        except ValueError as err:
            raise CaseError(f"--param {key.strip()}: {err}", file=case_file) from None
    return out


@click.command("sweep")
@click.argument("case_file", metavar="CASE", type=click.Path(dir_okay=False))
@click.option("--param", "params", multiple=True, required=True, metavar="KEY=VALUES",
              help="A case key and its values: 1,2,3 or lo:hi:n (repeat for a grid of several keys).")
@click.option("--run", "command", type=click.Choice(COMMANDS), default="continue", show_default=True,
              help="What each run is.")
@click.option("-o", "--output", type=click.Path(dir_okay=False), default=None,
              help="Gathered result (default: <case output stem>_sweep.h5).")
@click.option("--no-plots", is_flag=True, help="Write the HDF5 result only.")
@cluster_options
@handle_errors
def sweep_cmd(case_file: str, params: tuple[str, ...], command: str, output: str | None, no_plots: bool,
              scheduler: str | None, workers: int | None, threads: bool, chunk: int | None, resume: bool,
              connect_timeout: float) -> None:
    """Repeat CASE for every value (every combination) of the --param keys, each run a continuation
    (--run continue), a periodic run or a basin run, and gather them in one HDF5 (group `sweep`: the
    values, each run's file, every special point) with a plot of the special points against the first
    key. A key is any key of the case file, written with dots: controls.thrust, model.sas.k_alpha,
    free_parameter.scale. Runs go out as here, on --workers N or on --scheduler ADDRESS (--chunk is
    ignored: a run is one work item); --resume skips runs already written.

    Example: f4bif sweep cases/fig2_wing_rock.yaml --param controls.thrust=40000:80000:5
    """
    case = load_case(case_file)
    p = _params(params, case_file)
    total = 1
    for v in p.values():
        total *= len(v)
    bar = Counter(total, unit="run")
    try:
        with Progress(4, desc="sweep") as stages:
            out = run_sweep(case, p, command=command, output=output, plots=not no_plots, scheduler=scheduler,
                            workers=workers, processes=not threads, resume=resume, progress=stages, count=bar,
                            timeout_s=connect_timeout)
    except KeyboardInterrupt:
        bar.close()
        click.echo("interrupted: the finished runs are kept; rerun with --resume", err=True)
        sys.exit(EXIT_INTERRUPTED)
    bar.close()
    click.echo(f"{len(out.runs)} {command} runs on {out.where} in {out.runtime_s:.2f} s -> {out.h5_path}"
               + (f" ({out.resumed} resumed)" if out.resumed else ""))
    for i, r in enumerate(out.runs):
        vals = ", ".join(f"{k}={v:g}" for k, v in zip(out.keys, out.values[i]))
        pts = ", ".join(f"{q['type']} at {next(iter(q['parameter'].values())):.4g}" for q in r["points"]
                        if q["type"] in ("HB", "LP", "BP") and q["parameter"])
        extra = ", ".join(f"{k} {v:.0%}" for k, v in r.get("fractions", {}).items() if v)
        click.echo(f"  {vals}: {pts or extra or 'no special points'}")
    for path in out.plot_paths:
        click.echo(f"  plot {path}")
