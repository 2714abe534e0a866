"""`export-auto`: a self-contained AUTO-07p model of the aircraft (C file with the tables, constants files, README)."""

from __future__ import annotations

import datetime as _dt
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from f4bif import __version__, units
from f4bif.auto07p.constants import format_constants
from f4bif.auto07p.csource import PAR_ALPHA_DEG, PAR_CONTROL_DEG, auto_source
from f4bif.model import CONTROL_NAMES, Aircraft
from f4bif.tailoring.scheduled import scheduled_system
from f4bif.auto07p.runner import AUTO_DIR


@dataclass
class AutoExport:
    """An exported model: C source, the AUTO constants of the run in each direction, and its start point.

    `par0` is the `ODESystem` parameter vector (internal units; the free entry is p, the applied control
    is scale * p) and equals AUTO's PAR(1..5). `constants` maps a file suffix ('' -> `c.<name>`,
    'm' -> `c.<name>.m`) to the constants of that run."""

    name: str
    source: str
    constants: dict[str, dict]
    x0: np.ndarray
    par0: np.ndarray
    free: str
    free_index: int
    scale: float
    aircraft: Aircraft
    files: list[Path] = field(default_factory=list)
    schedules: tuple = ()

    def controls(self) -> dict:
        """The start controls as applied (internal units), name -> value."""
        return _controls_dict(self.par0, self.free_index, self.scale)

    def system(self):
        """The f4bif `ODESystem` of exactly this model (same free parameter, scale and schedules)."""
        return _system(self.aircraft, self.free, self.controls(), self.scale, self.schedules)


def _system(aircraft, free, controls, scale, schedules):
    system = aircraft.as_system(free=free, controls=controls, scale=scale)
    return scheduled_system(system, list(schedules)) if schedules else system


def _controls_dict(par0, jf, scale) -> dict:
    u = np.array(par0, float)
    u[jf] *= scale
    return {n: float(u[k]) for k, n in enumerate(CONTROL_NAMES)}


def base_constants(aircraft: Aircraft, free_index: int, p_range=(-np.inf, np.inf), ds: float = 0.01,
                   ds_min: float = 1e-6, ds_max: float = 0.05, max_steps: int = 500) -> dict:
    """AUTO-07p constants of an equilibrium run in the free control, stopped at its range and at the
    alpha range of the tables (through PAR(6), alpha in degrees, written by PVLS)."""
    lo, hi = aircraft.aero.alpha_range
    stops = {free_index + 1: [float(v) for v in p_range if np.isfinite(v)],
             PAR_ALPHA_DEG: [float(units.to_display("alpha", lo)), float(units.to_display("alpha", hi))]}
    return {"NDIM": aircraft.n, "IPS": 1, "ILP": 1, "ICP": [free_index + 1, PAR_ALPHA_DEG, PAR_CONTROL_DEG],
            "ISP": 1, "ISW": 1, "MXBF": 0, "NMX": int(max_steps), "NPR": 100000, "JAC": 0,
            "EPSL": 1e-9, "EPSU": 1e-9, "EPSS": 1e-7, "ITMX": 20, "ITNW": 8, "NWTN": 4,
            "DS": float(ds), "DSMIN": float(ds_min), "DSMAX": float(ds_max),
            "UZSTOP": {k: v for k, v in stops.items() if v}}


def export_model(aircraft: Aircraft, free: str = "delta_stab", controls: dict | None = None, scale: float = 1.0,
                 x0=None, p_range=(-np.inf, np.inf), name: str = "f4", ds: float = 0.01, ds_min: float = 1e-6,
                 ds_max: float = 0.05, max_steps: int = 500, note: str = "", schedules=()) -> AutoExport:
    """Build the AUTO-07p model of `aircraft` continued in `free` (internal units throughout).

    x0: the start state; by default the trim at `controls` (without schedules). `schedules`
    (`f4bif.tailoring.Schedule`) replace their controls as in `scheduled_system`. Raises ValueError on a
    bad name and `TrimError` when no trim is found."""
    if not name.isidentifier():
        raise ValueError(f"model name {name!r} must be a plain identifier (AUTO file names)")
    schedules = tuple(schedules)
    if any(sc.control == free for sc in schedules):
        raise ValueError(f"{free} is both the free parameter and scheduled")
    system = _system(aircraft, free, controls, scale, schedules)
    jf = system.meta["free_index"]
    par0 = np.array(system.meta["par0"], float)
    u = par0.copy()
    u[jf] *= scale
    x0 = aircraft.trim(u) if x0 is None else np.asarray(x0, float)
    if x0.shape != (aircraft.n,):
        raise ValueError(f"start state has shape {x0.shape}; order {aircraft.order} needs ({aircraft.n},)")
    resid = float(np.max(np.abs(system.rhs(x0, par0))))
    header = "\n".join([
        f"AUTO-07p model '{name}' written by f4bif {__version__} export-auto on "
        f"{_dt.datetime.now(_dt.timezone.utc).strftime('%Y-%m-%d %H:%M UTC')}.",
        f"{aircraft.summary()}",
        f"States U(1..{aircraft.n}): {', '.join(aircraft.state_names)} (rad, rad/s, m/s).",
        "PAR(1..5): " + ", ".join(CONTROL_NAMES) + " (rad, rad, rad, N, rad); "
        f"the free one, PAR({jf + 1}) = {free}, is applied times {scale:g}.",
        f"PAR({PAR_ALPHA_DEG}) (output): alpha in deg; PAR({PAR_CONTROL_DEG}) (output): {free} as applied, in "
        f"{units.display_unit(free) or 'SI'}.",
        f"Start point: max |f| = {resid:.2e}. Outside the tables the end polynomials are extrapolated; the",
        f"constants stop a run at the alpha range through PAR({PAR_ALPHA_DEG}).",
        "Run: see README.txt beside this file." + (f"\n{note}" if note else ""),
    ])
    if schedules:
        header += "\nSchedules: " + "; ".join(
            f"{sc.control}({sc.state}) {sc.kind} from {units.to_display(sc.state, sc.start):.6g} "
            f"{units.display_unit(sc.state)}, held beyond {units.to_display(sc.state, sc.end):.6g}"
            for sc in schedules)
    src = auto_source(aircraft, jf, scale, x0, par0, header=header, free_name=free, schedules=schedules)
    c = base_constants(aircraft, jf, p_range, ds, ds_min, ds_max, max_steps)
    cm = dict(c, DS=-float(ds))
    return AutoExport(name, src, {"": c, "m": cm}, x0, par0, free, jf, float(scale), aircraft,
                      schedules=schedules)


_README = """AUTO-07p model {name}, written by f4bif export-auto.

Files
  {name}.c       the aircraft: tables (piecewise-polynomial coefficients as f4bif computes them), the
                 equations of motion, the start point (STPNT) and output parameters (PVLS)
  c.{name}       constants: equilibria continued with the free parameter increasing from the start
  c.{name}.m     the same, decreasing

Run with the Debian auto-07p package (OMP_NUM_THREADS=1 makes runs deterministic):
  export AUTO_DIR={auto_dir}          # the @r script needs it
  $AUTO_DIR/cmds/@r {name}            # or:  $AUTO_DIR/cmds/@r {name} m   for the decreasing direction
or compile by hand:
  gcc -O2 -I{auto_dir}/include -c {name}.c
  gfortran -fopenmp {name}.o -o {name}.exe {auto_dir}/lib/*.o -L{auto_dir}/lib -lauto_c
  ./{name}.exe < c.{name}
Output: fort.7 (branch), fort.8 (labelled solutions), fort.9 (diagnostics, eigenvalues).
Internal units throughout (rad, rad/s, m/s, N); PAR({pa}) is alpha in degrees and PAR({pc}) the free
control as applied, in display units.
"""


def write_export(exp: AutoExport, out_dir: str | Path) -> list[Path]:
    """Write `<name>.c`, `c.<name>`, `c.<name>.m` and README.txt into out_dir (created if needed)."""
    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    files = [out / f"{exp.name}.c"]
    files[0].write_text(exp.source)
    for suffix, const in exp.constants.items():
        p = out / (f"c.{exp.name}" + (f".{suffix}" if suffix else ""))
        p.write_text(format_constants(const))
        files.append(p)
    readme = out / "README.txt"
    readme.write_text(_README.format(name=exp.name, auto_dir=AUTO_DIR, pa=PAR_ALPHA_DEG, pc=PAR_CONTROL_DEG))
    files.append(readme)
    exp.files = files
    return files
