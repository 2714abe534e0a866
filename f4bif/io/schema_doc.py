"""The case-file key reference, generated from the schema: `python -m f4bif.io.schema_doc > docs/case-files-reference.md`.

Every key of every section (the core sections of `f4bif.io.sections` and the sections registered in
`f4bif.io.case`) is one row: key path, type, default, unit, range or choices, and the spec's doc string.
Each section also has an example (`EXAMPLES`, one per programme type for `simulate.programs`), which
tests/test_schema_doc.py validates against the section's spec; the same test checks that the file in
docs/ is what this module prints, so the reference cannot drift from the schema.
"""

from __future__ import annotations

import sys

from f4bif.io.case import _EXTRA_SECTIONS
from f4bif.io.schema import List, Mapping, Path, Scalar, Spec
from f4bif.io.sections import CORE_SECTIONS, StateMapping
from f4bif.io.schema_simulate import PROGRAM_KINDS

_TYPE = {float: "number", int: "integer", bool: "true/false", str: "string"}

# An example of every section (YAML text of the section alone), and one of each programme type of
# simulate.programs. File names refer to what the shipped cases and commands write.
EXAMPLES: dict[str, str] = {
    "name": "name: my_case\n",
    "description": "description: baseline F-4 at 60 kN, stabilator sweep\n",
    "model": "model: {order: 10, interpolation: cubic, sas: {yaw_rate_gain: 0.5}}\n",
    "controls": "controls: {delta_stab: -2, delta_a: 0, delta_r: 0, thrust: 60000, delta_tv: 0}\n",
    "free_parameter": "free_parameter: {name: delta_stab, min: -21, max: 9}\n",
    "start": "start:\n  trim: {alpha_guess_deg: 8, guess: {V: 120}}\n",
    "schedules": "schedules:\n  - {control: delta_tv, state: alpha, from_result: results/fig7_tailor_schedule.csv}\n",
    "continuation": ("continuation:\n  ds: 0.02\n  ds_max: 0.5\n  max_steps: 1500\n  detect: [LP, HB, BP]\n"
                     "  discover: true\n  discovery: {n_seeds: 160, bounds: {p: [-300, 300]}}\n"),
    "output": "output:\n  h5: results/my_case.h5\n  plots:\n    - {x: delta_stab, y: alpha}\n",
    "periodic": ("periodic:\n  hopf: 0\n  equilibria: results/fig1_baseline.h5\n  ntst: 40\n  max_steps: 300\n"
                 "  stop_on: [NS]\n  portraits: [{x: alpha, y: p}]\n"),
    "tailor": "tailor: {state: alpha, control: delta_tv, min: 10, max: 40, travel: 20}\n",
    "basins": ("basins:\n  results: results/fig10_scheduled_all.h5\n  attractors:\n"
               "    - {branch: \"0\", near: {alpha: 45}, label: A high alpha}\n"
               "    - {branch: \"2\", label: C steep spin}\n  reference: {attractor: A high alpha}\n"
               "  grid: {alpha: [30, 70, 10], p: [-60, 60, 9]}\n  t_end: 25\n"),
    "simulate": ("simulate:\n  t_end: 60\n  method: DOP853\n  programs:\n    - {control: delta_stab, ramp: {t0: 5, t1: 65, to: -14}}\n"
                 "  feedback:\n    - {control: delta_a, state: p, gain: -0.1, when: {state: alpha, value: 20}}\n"
                 "  actuators:\n    - {control: delta_stab, rate: 40}\n  perturb: {beta: 0.5}\n"
                 "  plots: {states: [alpha, beta, p], equilibria: results/fig1_baseline.h5}\n"),
}

PROGRAM_EXAMPLES: dict[str, str] = {
    "constant": "- {control: thrust, constant: 50000}",
    "step": "- {control: delta_stab, step: {t: 2, to: -8}}",
    "ramp": "- {control: delta_stab, ramp: {t0: 5, t1: 65, to: -14}}",
    "pulse": "- {control: delta_a, pulse: {t: 1, duration: 0.5, amplitude: 5}}",
    "doublet": "- {control: delta_r, doublet: {t: 1, half_width: 0.5, amplitude: 3}}",
    "table": "- {control: delta_stab, table: {t: [0, 10, 20], values: [-2, -6, -10]}}",
}


# The meaning of the keys whose spec has no doc string (a key's own `doc` wins). tests/test_schema_doc.py
# checks that every entry names a key of the schema.
MEANINGS: dict[str, str] = {
    "basins": "basins of attraction: initial conditions integrated and classified by the attractor they reach",
    "basins.grid": "a regular grid over one or two states: name -> [lo, hi, n] (display units)",
    "basins.grid.<name>": "[lo, hi, n] of one state axis",
    "basins.sobol": "quasi-random (Sobol) samples in a box of states instead of a grid",
    "basins.sobol.n": "number of samples", "basins.sobol.seed": "seed of the scrambled Sobol sequence",
    "basins.sobol.box": "the box: state -> [lo, hi] (display units)", "basins.sobol.box.<name>": "[lo, hi] of one state",
    "basins.segment": "samples in the plane through two attractors instead of a grid",
    "basins.segment.offset.<name>": "[lo, hi, points] of the offset of that state (display units)",
    "basins.reference": "where the states off the slice come from",
    "basins.attractors": "the attractors trajectories are matched to (equilibria and periodic orbits of result files)",
    "basins.t_end": "length of each trajectory", "basins.sample_rate": "samples per second kept for the judgement",
    "basins.method": "batch integrator (dopri5 adaptive 5th order, dop853 adaptive 8th order, rk4 fixed step)",
    "basins.rtol": "relative tolerance of dopri5 and dop853",
    "basins.atol": "absolute tolerance of dopri5 and dop853",
    "basins.range_margin": "a trajectory this close to the table edge counts as having left the tables",
    "basins.scale": "per-kind scales of the distance to an attractor",
    "basins.scale.angle": "scale of angles", "basins.scale.rate": "scale of angular rates", "basins.scale.V": "scale of speed",
    "basins.plot": "the basin map", "basins.plot.file": "file of the map (default <result stem>.png)",
    "basins.plot.title": "title of the map",
    "name": "names the run; default result file results/<name>.h5",
    "description": "free text, kept in the result file",
    "model": "the aircraft model", "model.aircraft": "data set (the reconstructed F-4J-class model)",
    "model.order": "8: p q r alpha beta V phi theta; 7: V held; 5: V, phi, theta held; 10: 8 + SAS states",
    "model.interpolation": "table interpolation (cubic = natural cubic spline)",
    "model.fixed_states": "values of the states a reduced order holds fixed",
    "model.sas": "stability augmentation gains and time constants (order 10)",
    "controls": "the fixed controls (the free one starts here unless free_parameter.start)",
    "controls.delta_stab": "stabilator", "controls.delta_a": "aileron", "controls.delta_r": "rudder",
    "controls.thrust": "thrust", "controls.delta_tv": "thrust vectoring",
    "free_parameter": "the control continued in", "free_parameter.min": "lower bound (display units)",
    "free_parameter.max": "upper bound (display units)",
    "free_parameter.start": "start value (default: the `controls` value)",
    "free_parameter.scale": "the control applied is scale * parameter",
    "free_parameter.beyond_travel": "allow min/max outside the control's travel",
    "start": "the first equilibrium", "start.trim": "trim at the start control values",
    "start.trim.alpha_guess_deg": "angle-of-attack guess of the trim",
    "start.trim.guess": "guesses of the other states", "start.state": "an equilibrium given state by state",
    "start.from_result": "a point of a stored branch", "start.from_result.file": "HDF5 result",
    "start.from_result.branch": "branch id (default: the first)", "start.from_result.index": "point index on it",
    "schedules": "gain schedules control(state) applied to the aircraft",
    "schedules[].control": "scheduled control", "schedules[].state": "state it is a function of",
    "schedules[].table": "schedule CSV", "schedules[].from_result": "schedule written by `f4bif tailor`",
    "schedules[].interpolation": "default: the kind written in the schedule file (else cubic)",
    "continuation": "equilibrium continuation settings", "continuation.ds": "first pseudo-arclength step",
    "continuation.ds_min": "smallest step: the run stops below it", "continuation.ds_max": "largest step",
    "continuation.max_steps": "points per direction", "continuation.newton_tol": "corrector tolerance",
    "continuation.newton_max_iter": "corrector iterations per step",
    "continuation.locate_tol": "tolerance of located special points",
    "continuation.detect": "special points looked for", "continuation.direction": "directions traced from the start",
    "continuation.discover": "also find the other branches (seeded Newton)",
    "continuation.discovery": "branch discovery settings", "continuation.discovery.n_seeds": "seed states per parameter value",
    "continuation.discovery.n_par": "parameter values seeded", "continuation.discovery.seed": "random seed",
    "continuation.discovery.max_branches": "at most this many branches",
    "continuation.discovery.mirrors": "add mirror images (beta, p, r, phi flipped)",
    "continuation.discovery.switch": "switch branches at branch points",
    "continuation.discovery.dedup_tol": "distance (scaled) under which a branch is already known",
    "continuation.discovery.bounds": "seed box per state", "continuation.discovery.bounds.<name>": "[lo, hi]",
    "continuation.labels": "branch id -> label (e.g. \"0\": A)",
    "continuation.eigenvectors": "store eigenvectors", "continuation.sensitivities": "store eigenvalue sensitivities",
    "output": "what is written", "output.plots": "diagrams drawn after the run",
    "output.plots[].x": "abscissa (control)", "output.plots[].y": "ordinate (state)",
    "output.plots[].file": "PNG path (default <h5 stem>_<y>_vs_<x>.png)", "output.plots[].title": "plot title",
    "output.dir": "directory of the default result file",
    "periodic": "periodic orbits from a Hopf point", "periodic.ntst": "mesh intervals", "periodic.ncol": "collocation points per interval",
    "periodic.ds_min": "smallest step", "periodic.ds_max": "largest step", "periodic.max_steps": "orbits",
    "periodic.direction": "+1 / -1: away from the Hopf point in the parameter's direction",
    "periodic.newton_tol": "corrector tolerance", "periodic.residual_tol": "collocation residual accepted",
    "periodic.newton_max_iter": "corrector iterations", "periodic.detect": "bifurcations of cycles looked for",
    "periodic.stop_on": "stop at the first of these", "periodic.locate_tol": "tolerance of located points",
    "periodic.amplitude_plots": "states whose amplitude is plotted", "periodic.portraits": "phase portraits",
    "periodic.portraits[].x": "abscissa", "periodic.portraits[].y": "ordinate", "periodic.portraits[].file": "PNG path",
    "tailor": "a control schedule by continuation in a state", "tailor.on_travel": "a schedule beyond travel: error or warning",
    "tailor.interpolation": "interpolation of the written schedule", "tailor.prescribed[].control": "the control",
    "tailor.prescribed[].interpolation": "interpolation of that schedule",
    "simulate": "a time history", "simulate.t_end": "end time", "simulate.t_start": "start time",
    "simulate.method": "scipy solve_ivp method", "simulate.rtol": "relative tolerance", "simulate.atol": "absolute tolerance",
    "simulate.max_step": "largest integration step", "simulate.sample_rate": "samples written per second",
    "simulate.from_periodic": "start on a stored periodic orbit", "simulate.from_periodic.file": "result of `f4bif periodic`",
    "simulate.perturb": "added to the start state", "simulate.programs": "control inputs against time",
    "simulate.programs[].control": "the control", "simulate.programs[].step": "a step at t",
    "simulate.programs[].step.t": "time of the step", "simulate.programs[].step.to": "value after t",
    "simulate.programs[].ramp": "a linear ramp", "simulate.programs[].ramp.t0": "ramp start",
    "simulate.programs[].ramp.t1": "ramp end", "simulate.programs[].ramp.to": "value at t1",
    "simulate.programs[].pulse": "a rectangular pulse on top of the other programmes",
    "simulate.programs[].pulse.t": "start", "simulate.programs[].pulse.duration": "length (s)",
    "simulate.programs[].pulse.amplitude": "height (display units)",
    "simulate.programs[].doublet": "+amplitude then -amplitude", "simulate.programs[].doublet.t": "start",
    "simulate.programs[].doublet.half_width": "length of each half (s)", "simulate.programs[].doublet.amplitude": "height",
    "simulate.programs[].table": "piecewise linear in time", "simulate.programs[].table.t": "times (s)",
    "simulate.programs[].table.values": "values at those times",
    "simulate.feedback": "feedback laws control += gain * (state - reference)",
    "simulate.feedback[].control": "the control", "simulate.feedback[].state": "the state fed back",
    "simulate.feedback[].when": "engage only while a condition holds", "simulate.feedback[].when.state": "state tested",
    "simulate.feedback[].when.op": "comparison", "simulate.actuators": "rate and position limits, lags",
    "simulate.actuators[].control": "the control", "simulate.plots": "time-history plots",
    "simulate.plots.x": "control of the trajectory-over-diagram plot", "simulate.plots.y": "state of that plot",
}


def sections() -> dict[str, Spec]:
    """Every top-level section: the core ones, then those registered in `f4bif.io.case`."""
    out = dict(CORE_SECTIONS)
    out.update({name: spec for name, (spec, _) in _EXTRA_SECTIONS.items()})
    return out


def _default(spec: Spec) -> str:
    if spec.required:
        return "**required**"
    if not spec.has_default():
        return ""
    d = spec.default() if callable(spec.default) else spec.default
    if isinstance(d, bool):
        return "`true`" if d else "`false`"
    if isinstance(d, float):
        return f"`{d:g}`"
    if isinstance(d, (list, dict)) and not d:
        return "empty" if isinstance(d, list) else ""
    if isinstance(d, list):
        return "`[" + ", ".join(map(str, d)) + "]`"
    return f"`{d}`"


def _range(spec: Spec) -> str:
    if isinstance(spec, Scalar):
        parts = []
        if spec.choices is not None:
            parts.append(" ".join(f"`{c}`" for c in spec.choices))
        if spec.min is not None and spec.max is not None:
            parts.append(f"{spec.min:g} ... {spec.max:g}")
        elif spec.min is not None:
            parts.append(f">= {spec.min:g}")
        elif spec.max is not None:
            parts.append(f"<= {spec.max:g}")
        if spec.positive:
            parts.append("> 0")
        if spec.nonzero:
            parts.append("not 0")
        return ", ".join(parts)
    if isinstance(spec, Path):
        return " or ".join(f"`*{s}`" for s in spec.suffixes) + (" (must exist)" if spec.must_exist else "")
    if isinstance(spec, List):
        if spec.max_len is not None:
            return f"{spec.min_len} ... {spec.max_len} items" if spec.min_len != spec.max_len else f"{spec.min_len} items"
        return f">= {spec.min_len} items" if spec.min_len else ""
    if isinstance(spec, Mapping):
        notes = [f"exactly one of {', '.join(f'`{k}`' for k in g)}" for g in spec.one_of]
        notes += [f"at most one of {', '.join(f'`{k}`' for k in g)}" for g in spec.exclusive]
        if spec.fields is None and spec.keys is not None:
            notes.append("keys: " + " ".join(f"`{k}`" for k in spec.keys))
        return "; ".join(notes)
    return ""


def _type(spec: Spec) -> str:
    if isinstance(spec, StateMapping):
        return "mapping state -> number"
    if isinstance(spec, Scalar):
        return _TYPE[spec.type]
    if isinstance(spec, Path):
        return f"path ({spec.kind})"
    if isinstance(spec, List):
        return f"list of {_type(spec.item)}" + ("s" if isinstance(spec.item, Mapping) else "")
    if isinstance(spec, Mapping):
        return "mapping" if spec.fields is not None else f"mapping name -> {_type(spec.values)}"
    return type(spec).__name__


def _unit(spec: Spec, key: str) -> str:
    if isinstance(spec, StateMapping):
        return "display units of each state (deg, deg/s, m/s)"
    if isinstance(spec, Scalar):
        return spec.unit
    return ""


def rows(spec: Spec, path: str):
    """(key path, type, default, unit, range/choices, doc) of `spec` at `path` and of everything below it."""
    yield path, _type(spec), _default(spec), _unit(spec, path), _range(spec), spec.doc or MEANINGS.get(path, "")
    if isinstance(spec, List) and isinstance(spec.item, (Mapping, List)):
        yield from _below(spec.item, f"{path}[]")
    elif isinstance(spec, Mapping) and not isinstance(spec, StateMapping):
        yield from _below(spec, path)


def _below(spec: Spec, path: str):
    if isinstance(spec, Mapping) and spec.fields is not None:
        for k, sub in spec.fields.items():
            yield from rows(sub, f"{path}.{k}")
    elif isinstance(spec, Mapping) and isinstance(spec.values, (Mapping, List)):
        yield from rows(spec.values, f"{path}.<name>")
    elif isinstance(spec, List):
        yield from rows(spec, path)


def _cell(text: str) -> str:
    return str(text).replace("|", "\\|").replace("\n", " ")


def reference() -> str:
    """The whole reference as Markdown."""
    out = ["# Case-file key reference", "",
           "Generated from the schema by `python -m f4bif.io.schema_doc > docs/case-files-reference.md`; do not",
           "edit by hand (tests/test_schema_doc.py fails when this file and the schema disagree). The guide to",
           "the sections, with complete worked examples, is docs/case-files.md. Values are in display units",
           "(deg, deg/s, m/s, N, s) unless a row says otherwise; `a[]` is each item of the list `a`,",
           "`a.<name>` each entry of the mapping `a`.", ""]
    for name, spec in sections().items():
        out += [f"## `{name}`", "", "| key | type | default | unit | range / choices | meaning |",
                "| --- | --- | --- | --- | --- | --- |"]
        for r in rows(spec, name):
            key, rest = r[0], r[1:]
            out.append(f"| `{key}` | " + " | ".join(_cell(c) for c in rest) + " |")
        out += ["", "Example:", "", "```yaml", EXAMPLES[name].rstrip("\n"), "```", ""]
        if name == "simulate":
            out += ["One example of each programme type (`simulate.programs[]`):", "", "```yaml", "programs:"]
            out += [f"  {PROGRAM_EXAMPLES[k]}" for k in PROGRAM_KINDS]
            out += ["```", ""]
    return "\n".join(out)


if __name__ == "__main__":
    sys.stdout.write(reference())
