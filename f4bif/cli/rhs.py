"""`f4bif rhs`: the state derivative of a declarative aircraft at one state."""

from __future__ import annotations

import json

import click

from f4bif.cli._common import handle_errors
from f4bif.runs.aircraft_cmds import run_rhs

KINDS = ["linear", "cubic", "pchip", "akima"]


def aircraft_options(fn):
    fn = click.option("--interpolation", type=click.Choice(KINDS), default=None,
                      help="Override every table's interpolation (default: as the definition says).")(fn)
    fn = click.option("--constants", type=click.Choice(["exact", "rounded"]), default="exact", show_default=True,
                      help="exact inertia and mass, or the definition's rounded_constants.")(fn)
    fn = click.option("--json", "as_json", is_flag=True, help="Print JSON.")(fn)
    return fn


@click.command("rhs")
@click.option("--aircraft", required=True, help="Installed name (f4bif aircraft list) or a directory.")
@click.option("--order", type=int, default=None, help="13 (with the power state) or 12 (power held).")
@click.option("--state", "states", multiple=True, metavar="K=V", help="A state, e.g. V=500ft/s, alpha=10.")
@click.option("--control", "controls", multiple=True, metavar="K=V", help="A control, e.g. delta_e=-2.")
@click.option("--param", "params", multiple=True, metavar="K=V", help="A parameter, e.g. xcg=0.4.")
@click.option("--altitude", default=None, help="Altitude (m, or with a unit: 10000ft).")
@aircraft_options
@handle_errors
def rhs(aircraft, order, states, controls, params, altitude, as_json, constants, interpolation) -> None:
    """Print the state derivative (units of case files: m/s^2, deg/s, deg/s^2, m/s, percent/s).

    Example: f4bif rhs --aircraft f16-lofi --state V=500ft/s --state alpha=5 --control throttle=0.3
    """
    out = run_rhs(aircraft, states=states, controls=controls, params=params, altitude=altitude, order=order,
                  constants=constants, interpolation=interpolation)
    if as_json:
        click.echo(json.dumps(out, indent=2))
        return
    click.echo(f"{out['aircraft']}, order {out['order']}, constants {out['constants']}; "
               + ", ".join(f"{k} = {v:g}" for k, v in out["params"].items()))
    click.echo("controls: " + ", ".join(f"{k} = {v:.7g} {out['control_units'][k]}".rstrip()
                                         for k, v in out["controls"].items()))
    click.echo(f"{'state':8s} {'value':>14s} {'unit':8s} {'derivative':>16s} unit")
    for k, v in out["derivative"].items():
        click.echo(f"{k:8s} {out['states'][k]:14.7g} {out['state_units'][k]:8s} {v:16.7g} "
                   f"{out['derivative_units'][k]}")
