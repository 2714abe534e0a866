"""`f4bif points RESULT.h5 [--json]`: the special points of a result, as a table or as JSON."""

from __future__ import annotations

import dataclasses

import click

from f4bif.cli._common import handle_errors
from f4bif.errors import CaseError
from f4bif.io.hdf5 import read_results
from f4bif.io.points import label_map, points_json, points_table
from f4bif.results import PointType


@click.command("points")
@click.argument("result", type=click.Path(dir_okay=False))
@click.option("--json", "as_json", is_flag=True, help="One JSON array (contract in docs/results-format.md).")
@click.option("--branch", "branch_ids", multiple=True, help="Only this branch (id or label); repeatable.")
@click.option("--type", "types", multiple=True, help="Only points of this type (LP, HB, ...); repeatable.")
@click.option("--states", default=None, help="Comma-separated states for the table columns (default: all).")
@handle_errors
def points(result: str, as_json: bool, branch_ids: tuple[str, ...], types: tuple[str, ...],
           states: str | None) -> None:
    """List the special points (LP, HB, BP, LPC, PD, NS, R1, LPPD, ...) of RESULT, in display units.

    LAB numbers the special points over the whole file (equilibrium branches, periodic families, then
    curves of cycle bifurcations; filters keep them); `tailor --label`, `linearize --label`, `periodic
    --label`, `periodic.label` and `start.from_result.label` choose points by it. The end points (EP) of
    each equilibrium branch are listed around its points, without a LAB.

    Example: f4bif points results/fig1_baseline.h5 --json
    """
    res = read_results(result)
    br, pr, cc = res.branches, res.periodic, res.cycle_curves
    labels = label_map(br, pr, cc)      # LABs of the whole file, kept when rows are filtered out
    ends = not types or any(t.upper() == "EP" for t in types)
    if branch_ids:
        keep = set(branch_ids)
        every = br + pr + cc
        known = {b.id for b in every} | {b.label for b in every if b.label}
        missing = keep - known
        if missing:
            raise CaseError(f"no branch {sorted(missing)[0]!r}; branches: {', '.join(b.id for b in every)}",
                            key="--branch", file=result)
        br = [b for b in br if b.id in keep or b.label in keep]
        pr = [b for b in pr if b.id in keep or b.label in keep]
        cc = [b for b in cc if b.id in keep or b.label in keep]
    if types:
        want = set()
        for t in types:
            try:
                want.add(PointType(t.upper()))
            except ValueError:
                raise CaseError(f"unknown point type; use one of {', '.join(p.value for p in PointType)}",
                                key="--type", value=t) from None
        br = [dataclasses.replace(b, special_points=[p for p in b.special_points if p.type in want]) for b in br]
        pr = [dataclasses.replace(b, special_points=[p for p in b.special_points if p.type in want]) for b in pr]
        cc = [dataclasses.replace(b, special_points=[p for p in b.special_points if p.type in want]) for b in cc]
    if as_json:
        click.echo(points_json(br, pr, cc))
        return
    cols = None
    if states:
        cols = [s.strip() for s in states.split(",") if s.strip()]
        names = {n for b in br + pr + cc for n in b.state_names}
        for c in cols:
            if c not in names:
                raise CaseError(f"unknown state; the result has {', '.join(sorted(names))}", key="--states",
                                value=c)
    click.echo(points_table(br, pr, states=cols, labels=labels, ends=ends, legend=True, curves=cc))
