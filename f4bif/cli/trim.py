"""`f4bif trim`: trim the built-in F-4 (`--aircraft f4`) or a declarative aircraft in wings-level flight or a
coordinated turn."""

from __future__ import annotations

import json

import click

from f4bif.cli._common import handle_errors
from f4bif.cli.rhs import aircraft_options
from f4bif.runs.trim import run_trim


@click.command("trim")
@click.option("--aircraft", required=True, help="f4 (the built-in F-4), an installed name (f4bif aircraft list) "
              "or a directory.")
@click.option("--speed", required=True, help="Airspeed (m/s, or with a unit: 502ft/s).")
@click.option("--altitude", required=True, help="Altitude (m, or with a unit: 10000ft; the F-4: 15000ft only).")
@click.option("--gamma", default=None, help="Flight-path angle (deg; default 0, for the F-4 with thrust held: "
              "free).")
@click.option("--turn-rate", "turn_rate", default="0", show_default=True, help="Turn rate (deg/s; 0.3rad/s).")
@click.option("--param", "params", multiple=True, metavar="K=V", help="A parameter, e.g. xcg=0.3.")
@click.option("--control", "controls", multiple=True, metavar="K=V", help="A control that is not trimmed.")
@click.option("--order", type=click.Choice(["8", "10"]), default=None,
              help="F-4 model order (default 8; 10 adds the yaw-damper states).")
@aircraft_options
@handle_errors
def trim(aircraft, speed, altitude, gamma, turn_rate, params, controls, order, as_json, constants,
         interpolation) -> None:
    """Trim: states, controls (throttle where the engine has one) and the residual.

    The F-4 (`--aircraft f4`, order 8 or 10) is trimmed in a coordinated turn with beta = 0: alpha, beta,
    phi, theta and delta_stab, delta_a, delta_r, thrust, less the controls held with --control.

    Example: f4bif trim --aircraft f16-lofi --speed 502ft/s --altitude 0 --turn-rate 0.3rad/s --param xcg=0.3

    Example: f4bif trim --aircraft f4 --speed 150 --altitude 15000ft --turn-rate 5
    """
    out = run_trim(aircraft, speed=speed, altitude=altitude, gamma=gamma, turn_rate=turn_rate, params=params,
                   controls=controls, order=None if order is None else int(order), constants=constants,
                   interpolation=interpolation)
    if as_json:
        click.echo(json.dumps(out, indent=2))
        return
    c = out["condition"]
    gam = "free" if c["gamma"] is None else f"{c['gamma']:g} deg"
    head = f"{out['aircraft']}" + (f", order {out['order']}" if "order" in out else "")
    tail = ", ".join(f"{k} = {v:g}" for k, v in out["params"].items())
    if "coordination" in out:
        tail = ", ".join(t for t in (tail, f"coordinated: {out['coordination']}") if t)
    click.echo(f"{head} trim at V = {c['speed']:g} m/s, h = {c['altitude']:g} m, gamma = {gam}, "
               f"turn rate = {c['turn_rate']:g} deg/s; " + tail)
    click.echo("states:   " + ", ".join(f"{k} = {v:.7g} {out['state_units'][k]}" for k, v in out["states"].items()))
    click.echo("controls: " + ", ".join(f"{k} = {v:.7g} {out['control_units'][k]}".rstrip()
                                         for k, v in out["controls"].items()))
    click.echo(f"residual: max {out['residual_max_si']:.3g} (SI); "
               + ", ".join(f"{k}' = {v:.3g}" for k, v in out["residual"].items()))
    for n in out["notes"]:
        click.echo(f"note: {n}")
