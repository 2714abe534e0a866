"""`f4bif trim`: trim a declarative aircraft in wings-level flight or a coordinated turn."""

from __future__ import annotations

import json

import click

from f4bif.cli._common import handle_errors
from f4bif.cli.rhs import aircraft_options
from f4bif.runs.aircraft_cmds import run_trim


@click.command("trim")
@click.option("--aircraft", required=True, help="Installed name (f4bif aircraft list) or a directory.")
@click.option("--speed", required=True, help="Airspeed (m/s, or with a unit: 502ft/s).")
@click.option("--altitude", required=True, help="Altitude (m, or with a unit: 10000ft).")
@click.option("--gamma", default="0", show_default=True, help="Flight-path angle (deg).")
@click.option("--turn-rate", "turn_rate", default="0", show_default=True, help="Turn rate (deg/s; 0.3rad/s).")
@click.option("--param", "params", multiple=True, metavar="K=V", help="A parameter, e.g. xcg=0.3.")
@click.option("--control", "controls", multiple=True, metavar="K=V", help="A control that is not trimmed.")
@aircraft_options
@handle_errors
def trim(aircraft, speed, altitude, gamma, turn_rate, params, controls, as_json, constants, interpolation) -> None:
    """Trim: states, controls (throttle where the engine has one) and the residual.

    Example: f4bif trim --aircraft f16-lofi --speed 502ft/s --altitude 0 --turn-rate 0.3rad/s --param xcg=0.3
    """
    out = run_trim(aircraft, speed=speed, altitude=altitude, gamma=gamma, turn_rate=turn_rate, params=params,
                   controls=controls, constants=constants, interpolation=interpolation)
    if as_json:
        click.echo(json.dumps(out, indent=2))
        return
    c = out["condition"]
    click.echo(f"{out['aircraft']} trim at V = {c['speed']:g} m/s, h = {c['altitude']:g} m, gamma = {c['gamma']:g} deg, "
               f"turn rate = {c['turn_rate']:g} deg/s; " + ", ".join(f"{k} = {v:g}" for k, v in out["params"].items()))
    click.echo("states:   " + ", ".join(f"{k} = {v:.7g} {out['state_units'][k]}" for k, v in out["states"].items()))
    click.echo("controls: " + ", ".join(f"{k} = {v:.7g} {out['control_units'][k]}".rstrip()
                                         for k, v in out["controls"].items()))
    click.echo(f"residual: max {out['residual_max_si']:.3g} (SI); "
               + ", ".join(f"{k}' = {v:.3g}" for k, v in out["residual"].items()))
    for n in out["notes"]:
        click.echo(f"note: {n}")
