"""Read and check a declarative aircraft definition: a directory with `aircraft.yaml` and CSV tables.

The format is documented in docs/aircraft-format.md. Everything is converted to SI (m, kg, s, N, rad)
once, here; bad data raise `DataError(message, file=, key=, value=)` naming the file, the key and the value.
"""

from __future__ import annotations

import re
from dataclasses import dataclass, field
from importlib import resources
from pathlib import Path

import yaml

from f4bif.aircraft import quantity as qty
from f4bif.aircraft.atmosphere import atmosphere
from f4bif.aircraft.tables import (
    EXTRAPOLATION,
    KINDS,
    Table,
    grid_from_rows,
    grid_from_wide,
    read_csv,
)
from f4bif.errors import DataError

FORMAT = "f4bif-aircraft/1"
STATES = ("V", "alpha", "beta", "phi", "theta", "psi", "p", "q", "r", "north", "east", "h", "power")
STATE_DIMS = {"V": qty.SPEED, "alpha": qty.ANGLE, "beta": qty.ANGLE, "phi": qty.ANGLE, "theta": qty.ANGLE,
              "psi": qty.ANGLE, "p": qty.RATE, "q": qty.RATE, "r": qty.RATE, "north": qty.LENGTH,
              "east": qty.LENGTH, "h": qty.LENGTH, "power": qty.DIMENSIONLESS}
# Variables a build-up may name besides the states, the controls and the parameters.
DERIVED_DIMS = {"mach": qty.DIMENSIONLESS, "qbar": (-1, 1, -2, 0, 0), "ps": (-1, 1, -2, 0, 0),
                "phat": qty.DIMENSIONLESS,
                "qhat": qty.DIMENSIONLESS, "rhat": qty.DIMENSIONLESS,
                "alphadot": qty.RATE, "alphadot_hat": qty.DIMENSIONLESS}
# alpha-dot (rad/s) and alphadot_hat = alphadot*cbar/(2V): from the alpha equation itself, so usable only
# as multipliers of the build-up (linearly in the force coefficients), never as a table axis, in `at`, in a
# derived variable or in a state's input.
ALPHADOT = ("alphadot", "alphadot_hat")
BODY = ("CX", "CY", "CZ", "Cl", "Cm", "Cn")
STABILITY = ("CD", "CY", "CL", "Cl", "Cm", "Cn")
FORCES = ("CX", "CY", "CZ", "CD", "CL")
AXES = ("body", "stability", "wind")
# States a declared order must carry or hold (psi, north, east and h are held by default).
RIGID = ("V", "alpha", "beta", "phi", "theta", "p", "q", "r")
# States whose sign flips under the mirror image in the plane of symmetry.
MIRROR = ("beta", "phi", "psi", "p", "r", "east")
ENGINES = ("thrust", "stevens-lewis")
ROLES = ("pitch", "roll", "yaw")
_MULT = re.compile(r"^\s*(?:(sign|abs)\(\s*(\w+)\s*\)|(table:)?(\w+)(?:\s*/\s*(.+))?)\s*$")


@dataclass
class Control:
    name: str
    unit: str
    to_si: float                  # factor display unit -> SI
    dim: tuple
    travel: tuple[float, float]   # SI
    rate: float | None            # SI per s
    default: float                # SI
    role: str | None = None       # pitch, roll, yaw (the trim's unknowns), or None


@dataclass
class Multiplier:
    """One factor of a term: a variable (optionally divided by a normalising quantity), sign() or abs() of
    one, or another table."""

    text: str
    var: str
    scale: float = 1.0
    func: str | None = None       # 'sign', 'abs', 'table', 'ratio' (var / den)
    den: str | None = None        # the divisor variable of a ratio


@dataclass
class Term:
    table: str | None
    constant: float
    times: list[Multiplier]
    at: dict[str, float]
    key: str
    when: str | None = None       # a parameter: the term counts only where it is non-zero


@dataclass
class DerivedSpec:
    """A declared variable: the sum of its terms, in `unit`, optionally limited to [lo, hi] (SI)."""

    name: str
    unit: str
    to_si: float
    dim: tuple
    terms: list                   # [Term]
    limit: tuple                  # (lo, hi) SI, either None


@dataclass
class EngineSpec:
    model: str
    control: str
    tables: dict = field(default_factory=dict)       # idle/military/maximum -> table name
    gearing: dict = field(default_factory=dict)
    lag: dict = field(default_factory=dict)
    angular_momentum: float = 0.0                    # kg m^2/s along +x body
    nozzle_x: float = 0.0                            # m, body x of the thrust's point of action from the c.g.
    nozzle_z: float = 0.0                            # m, body z (positive down)
    deflection: str | None = None                    # the control turning the thrust line in the x-z plane


@dataclass
class StateSpec:
    """A declared extra dynamic state: a first-order lag x' = (input - x)/tau, input a sum of terms in `unit`;
    with `replaces`, the build-up sees the state in place of that control."""

    name: str
    unit: str
    to_si: float
    dim: tuple
    input: list                   # [Term]
    tau: float | None             # s, or None when tau_param names a parameter
    tau_param: str | None
    replaces: str | None
    mirror: bool
    initial: float = 0.0          # SI; None: the replaced control's value


@dataclass
class OrderSpec:
    """A declared model order: its state vector, and the values (SI) of the states it holds."""

    order: int
    states: tuple
    held: dict


@dataclass
class TableSpec:
    name: str
    file: str
    column: str | None
    axes: list[str]              # variable names ('abs(beta)' allowed)
    axis_units: list[str]
    unit: str
    interpolation: list[str]
    extrapolate: list[str]
    provenance: str
    layout: str = "long"          # long (one row per node) or wide (2-D, axis-1 breakpoints in the header)
    optional: bool = False        # a missing file leaves the table out (terms with it need `when`)


@dataclass
class Definition:
    """An aircraft definition in SI units (see docs/aircraft-format.md)."""

    name: str
    title: str
    path: Path
    provenance: str
    mass: float
    inertia: dict                 # Ixx, Iyy, Izz, Ixz (kg m^2)
    S: float
    b: float
    cbar: float
    g: float
    atmosphere: str
    cg_reference: float
    cg_parameter: str
    parameters: dict              # name -> default
    controls: dict                # name -> Control
    engine: EngineSpec
    force_axes: str               # body, stability or wind
    coefficients: dict            # coefficient -> [Term]
    table_specs: dict             # name -> TableSpec
    tables: dict                  # name -> Table
    condition: dict               # default flight condition {h, V} (SI)
    rounded: dict | None = None   # optional published rounded constants c1..c9, inverse_mass (SI)
    notes: list = field(default_factory=list)
    derived: dict = field(default_factory=dict)   # name -> DerivedSpec, in evaluation order
    states: dict = field(default_factory=dict)    # name -> StateSpec: declared extra dynamic states
    orders: dict = field(default_factory=dict)    # int -> OrderSpec: declared state vectors
    switches: dict = field(default_factory=dict)  # table name -> missing optional table's file (None: present)

    @property
    def yaml_file(self) -> str:
        return str(self.path / "aircraft.yaml")

    def variable_dims(self) -> dict:
        dims = dict(STATE_DIMS)
        dims.update(DERIVED_DIMS)
        dims.update({c.name: c.dim for c in self.controls.values()})
        dims.update({p: qty.DIMENSIONLESS for p in self.parameters})
        dims.update({n: v.dim for n, v in self.derived.items()})
        return dims


def packaged_root() -> Path:
    return Path(str(resources.files("f4bif") / "data" / "aircraft"))


def installed() -> list[str]:
    """Names of the aircraft shipped with f4bif (directories holding an aircraft.yaml)."""
    root = packaged_root()
    return sorted(p.name for p in root.iterdir() if (p / "aircraft.yaml").is_file()) if root.is_dir() else []


def resolve(name_or_path: str) -> Path:
    """A shipped aircraft's directory by name, or a directory (or its aircraft.yaml) by path."""
    p = Path(name_or_path)
    if p.name == "aircraft.yaml":
        p = p.parent
    if (p / "aircraft.yaml").is_file():
        return p
    q = packaged_root() / name_or_path
    if (q / "aircraft.yaml").is_file():
        return q
    raise DataError(f"no such aircraft (installed: {', '.join(installed()) or 'none'}; or give a directory "
                    "holding an aircraft.yaml)", key="--aircraft", value=name_or_path)


def load(name_or_path: str, interpolation: str | None = None) -> Definition:
    """Read, check and convert an aircraft definition; `interpolation` overrides every table's kind."""
    path = resolve(name_or_path)
    return _Reader(path, interpolation).read()


class _Reader:
    def __init__(self, path: Path, interpolation: str | None):
        self.path = path
        self.file = str(path / "aircraft.yaml")
        self.override = interpolation
        if interpolation is not None and interpolation not in KINDS:
            raise DataError(f"interpolation must be one of {', '.join(KINDS)}", key="--interpolation",
                            value=interpolation)

    def err(self, message: str, key: str, value=None, has_value: bool = False) -> DataError:
        return DataError(message, file=self.file, key=key, value=value, has_value=has_value)

    def need(self, d: dict, key: str, where: str):
        if not isinstance(d, dict) or key not in d:
            raise self.err("missing", f"{where}.{key}" if where else key)
        return d[key]

    def q(self, value, dim, key: str, default_unit: str | None = None) -> float:
        return qty.to_si(value, dim, default_unit=default_unit, file=self.file, key=key)

    def num(self, value, key: str) -> float:
        if isinstance(value, bool) or not isinstance(value, (int, float)):
            raise self.err("must be a number", key, value, True)
        return float(value)

    def read(self) -> Definition:
        try:
            d = yaml.safe_load(Path(self.file).read_text(encoding="utf-8"))
        except OSError as err:
            raise DataError(f"cannot be read ({err.__class__.__name__})", file=self.file) from None
        except yaml.YAMLError as err:
            mark = getattr(err, "problem_mark", None)
            where = f"line {mark.line + 1}" if mark is not None else None
            raise DataError(f"not valid YAML ({getattr(err, 'problem', err)})", file=self.file, key=where) from None
        if not isinstance(d, dict):
            raise self.err("must be a mapping", "(top level)")
        fmt = d.get("format", FORMAT)
        if fmt != FORMAT:
            raise self.err(f"unknown format (this f4bif reads {FORMAT})", "format", fmt)
        known = {"format", "name", "title", "provenance", "mass", "weight", "inertia", "geometry", "gravity",
                 "atmosphere", "cg", "parameters", "controls", "engine", "tables", "aerodynamics", "condition",
                 "notes", "rounded_constants", "derived", "states", "orders"}
        for k in d:
            if k not in known:
                raise self.err(f"unknown key (known: {', '.join(sorted(known))})", str(k))
        g = self.q(self.need(d, "gravity", ""), qty.ACCEL, "gravity")
        if "mass" in d:
            mass = self.q(d["mass"], qty.MASS, "mass")
        elif "weight" in d:
            mass = self.q(d["weight"], qty.FORCE, "weight") / g
        else:
            raise self.err("missing (give mass or weight)", "mass")
        if mass <= 0:
            raise self.err("must be positive", "mass", d.get("mass", d.get("weight")))
        inertia_in = self.need(d, "inertia", "")
        inertia = {}
        for k in ("Ixx", "Iyy", "Izz", "Ixz"):
            inertia[k] = self.q(self.need(inertia_in, k, "inertia"), qty.INERTIA, f"inertia.{k}")
        geo = self.need(d, "geometry", "")
        S = self.q(self.need(geo, "S", "geometry"), qty.AREA, "geometry.S")
        b = self.q(self.need(geo, "b", "geometry"), qty.LENGTH, "geometry.b")
        cbar = self.q(self.need(geo, "cbar", "geometry"), qty.LENGTH, "geometry.cbar")
        atm = str(self.need(d, "atmosphere", ""))
        atmosphere(atm, file=self.file)
        cg = self.need(d, "cg", "")
        cg_ref = self.num(self.need(cg, "reference", "cg"), "cg.reference")
        cg_par = str(cg.get("parameter", "xcg"))
        params = {cg_par: self.num(cg.get("default", cg_ref), "cg.default")}
        for k, v in (d.get("parameters") or {}).items():
            params[str(k)] = self.num(v, f"parameters.{k}")
        controls = self.controls(self.need(d, "controls", ""))
        self.params_known = params
        tables_in = self.need(d, "tables", "")
        if not isinstance(tables_in, dict) or not tables_in:
            raise self.err("must map table names to table entries", "tables")
        specs = {str(k): self.table_spec(str(k), v) for k, v in tables_in.items()}
        dims = dict(STATE_DIMS)
        dims.update(DERIVED_DIMS)
        dims.update({c.name: c.dim for c in controls.values()})
        dims.update({p: qty.DIMENSIONLESS for p in params})
        derived_in = d.get("derived") or {}
        if not isinstance(derived_in, dict):
            raise self.err("must map variable names to {unit, terms, limit}", "derived", derived_in, True)
        taken = set(STATES) | set(DERIVED_DIMS) | set(controls) | set(params)
        pending = {}
        for name, v in derived_in.items():
            if str(name) in taken:
                raise self.err("a derived variable cannot take the name of a state, control or parameter",
                               f"derived.{name}", name)
            unit = str(self.need(v, "unit", f"derived.{name}"))
            try:
                f, dim = qty.parse_unit(unit)
            except ValueError as err:
                raise self.err(str(err), f"derived.{name}.unit", unit) from None
            dims[str(name)] = dim
            pending[str(name)] = (v, unit, f, dim)
        tables = {}
        switches = {}
        for name, s in specs.items():
            if s.optional and not (self.path / s.file).is_file():
                switches[name] = str(self.path / s.file)
                continue
            tables[name] = self.build_table(s, dims)
        self.missing = switches
        derived = {}
        for name, (v, unit, f, dim) in pending.items():
            key = f"derived.{name}"
            for k in v:
                if k not in ("unit", "terms", "limit"):
                    raise self.err("unknown key (unit, terms, limit)", f"{key}.{k}")
            terms_in = self.need(v, "terms", key)
            if not isinstance(terms_in, list) or not terms_in:
                raise self.err("must be a list of terms", f"{key}.terms", terms_in, True)
            # a derived variable may use the variables declared before it, never itself or later ones
            later = set(list(pending)[list(pending).index(name):])
            known = {k: dd for k, dd in dims.items() if k not in later}
            terms = [self.term(t, f"{key}.terms[{i}]", tables, known) for i, t in enumerate(terms_in)]
            for t in terms:
                if t.table is not None and any(a.replace("abs(", "").rstrip(")") in later
                                               for a in tables[t.table].variables):
                    raise self.err("a table of this term depends on this or a later derived variable",
                                   f"{key}.terms", t.table)
            lim = v.get("limit")
            if lim is None:
                limit = (None, None)
            elif isinstance(lim, list) and len(lim) == 2:
                limit = tuple(None if x is None else self.num(x, f"{key}.limit") * f for x in lim)
                if None not in limit and not limit[0] < limit[1]:
                    raise self.err("min must be below max", f"{key}.limit", lim)
            else:
                raise self.err("must be [min, max] in the variable's unit (null for no bound)", f"{key}.limit",
                               lim, True)
            derived[name] = DerivedSpec(name, unit, f, dim, terms, limit)
        engine = self.engine(self.need(d, "engine", ""), controls, tables)
        aero = self.need(d, "aerodynamics", "")
        axes = str(aero.get("axes", "body"))
        if axes not in AXES:
            raise self.err("must be body (CX, CY, CZ), stability or wind (CL, CD, CY)", "aerodynamics.axes", axes)
        names = BODY if axes == "body" else STABILITY
        coeffs_in = self.need(aero, "coefficients", "aerodynamics")
        for k in coeffs_in:
            if k not in names:
                raise self.err(f"not a coefficient of {axes} axes ({', '.join(names)})",
                               f"aerodynamics.coefficients.{k}")
        coeffs = {}
        for cname in names:
            terms = coeffs_in.get(cname) or []
            if not isinstance(terms, list):
                raise self.err("must be a list of terms", f"aerodynamics.coefficients.{cname}")
            coeffs[cname] = [self.term(t, f"aerodynamics.coefficients.{cname}[{i}]", tables, dims,
                                       alphadot="linear" if cname in FORCES else "yes")
                             for i, t in enumerate(terms)]
        states = self.states(d.get("states"), {k: v for k, v in dims.items() if k not in derived}, tables,
                             controls, params)
        orders = self.orders(d.get("orders"), states)
        cond_in = d.get("condition") or {}
        condition = {"h": self.q(cond_in.get("altitude", "0 m"), qty.LENGTH, "condition.altitude"),
                     "V": self.q(cond_in.get("speed", "150 m/s"), qty.SPEED, "condition.speed")}
        return Definition(
            name=str(d.get("name", self.path.name)), title=str(d.get("title", "")), path=self.path,
            provenance=str(d.get("provenance", "")).strip(), mass=mass, inertia=inertia, S=S, b=b, cbar=cbar,
            g=g, atmosphere=atm, cg_reference=cg_ref, cg_parameter=cg_par, parameters=params,
            controls=controls, engine=engine, force_axes=axes, coefficients=coeffs, table_specs=specs,
            tables=tables, condition=condition, notes=list(d.get("notes") or []),
            rounded=self.rounded(d.get("rounded_constants")), derived=derived, states=states, orders=orders,
            switches=switches)

    def states(self, sin, dims: dict, tables: dict, controls: dict, params: dict) -> dict:
        """The declared extra dynamic states (first-order lags)."""
        if sin is None:
            return {}
        if not isinstance(sin, dict):
            raise self.err("must map state names to {unit, lag, replaces, mirror}", "states", sin, True)
        out = {}
        known = dict(dims)
        for name, v in sin.items():
            name = str(name)
            key = f"states.{name}"
            if name in known:
                raise self.err("a state cannot take the name of a state, control, parameter or variable", key, name)
            if not isinstance(v, dict):
                raise self.err("must be a mapping {unit, lag: {tau, input}, replaces, mirror}", key, v, True)
            for k in v:
                if k not in ("unit", "lag", "replaces", "mirror", "initial"):
                    raise self.err("unknown key (unit, lag, replaces, mirror, initial)", f"{key}.{k}")
            unit = str(self.need(v, "unit", key))
            try:
                f, dim = qty.parse_unit(unit)
            except ValueError as err:
                raise self.err(str(err), f"{key}.unit", unit) from None
            known[name] = dim
        for name, v in sin.items():
            name = str(name)
            key = f"states.{name}"
            unit = str(v["unit"])
            f, dim = qty.parse_unit(unit)
            lag = self.need(v, "lag", key)
            for k in lag if isinstance(lag, dict) else ():
                if k not in ("tau", "input"):
                    raise self.err("unknown key (tau, input)", f"{key}.lag.{k}")
            tau_in = self.need(lag, "tau", f"{key}.lag")
            tau, tau_param = None, None
            if isinstance(tau_in, str) and tau_in in params:
                tau_param = tau_in
            else:
                tau = self.q(tau_in, (0, 0, 1, 0, 0), f"{key}.lag.tau")
                if not tau > 0:
                    raise self.err("must be a positive time", f"{key}.lag.tau", tau_in)
            terms_in = self.need(lag, "input", f"{key}.lag")
            if not isinstance(terms_in, list) or not terms_in:
                raise self.err("must be a list of terms (in the state's unit)", f"{key}.lag.input", terms_in, True)
            terms = [self.term(t, f"{key}.lag.input[{i}]", tables, known, alphadot="no")
                     for i, t in enumerate(terms_in)]
            for t in terms:
                if t.table is not None and any(a.replace("abs(", "").rstrip(")") not in known
                                               for a in tables[t.table].variables):
                    raise self.err("a state's input cannot use a table of a derived variable", f"{key}.lag.input",
                                   t.table)
            rep_ = v.get("replaces")
            if rep_ is not None:
                rep_ = str(rep_)
                if rep_ not in controls:
                    raise self.err("not a control of this aircraft", f"{key}.replaces", rep_)
                if tuple(controls[rep_].dim) != tuple(dim):
                    raise self.err(f"the state is {qty.dimension_name(dim)}, {rep_} is "
                                   f"{qty.dimension_name(controls[rep_].dim)}", f"{key}.replaces", rep_)
                if rep_ in [o.replaces for o in out.values()]:
                    raise self.err("two states replace the same control", f"{key}.replaces", rep_)
            mirror = v.get("mirror", False)
            if not isinstance(mirror, bool):
                raise self.err("must be true or false", f"{key}.mirror", mirror)
            init = v.get("initial")
            initial = None if init is None and rep_ is not None else self.q(init if init is not None else 0.0, dim,
                                                                            f"{key}.initial", default_unit=unit)
            out[name] = StateSpec(name, unit, f, dim, terms, tau, tau_param, rep_, mirror, initial)
        return out

    def orders(self, oin, states: dict) -> dict:
        """The declared model orders: state vectors and held values."""
        if oin is None:
            return {}
        if not isinstance(oin, dict) or not oin:
            raise self.err("must map order numbers to {states, held}", "orders", oin, True)
        out = {}
        for k, v in oin.items():
            key = f"orders.{k}"
            if isinstance(k, bool) or not isinstance(k, int) or k < 1 or k in (12, 13):
                raise self.err("an order is a whole number other than 12 and 13 (the full state vectors)", key, k)
            if not isinstance(v, dict):
                raise self.err("must be a mapping {states, held}", key, v, True)
            for kk in v:
                if kk not in ("states", "held"):
                    raise self.err("unknown key (states, held)", f"{key}.{kk}")
            names = self.need(v, "states", key)
            if not isinstance(names, list) or not names:
                raise self.err("must be a list of state names", f"{key}.states", names, True)
            names = tuple(str(n) for n in names)
            for n in names:
                if n not in STATES and n not in states:
                    raise self.err(f"unknown state (states: {', '.join(STATES + tuple(states))})", f"{key}.states", n)
            if len(set(names)) != len(names):
                raise self.err("a state is listed twice", f"{key}.states", list(names))
            held = {}
            for n, val in (v.get("held") or {}).items():
                n = str(n)
                if n not in STATES:
                    raise self.err(f"only the rigid-body states can be held ({', '.join(STATES)})",
                                   f"{key}.held.{n}", val)
                if n in names:
                    raise self.err("a state cannot be both carried and held", f"{key}.held.{n}", val)
                held[n] = self.q(val, STATE_DIMS[n], f"{key}.held.{n}")
            for n in RIGID:
                if n not in names and n not in held:
                    raise self.err(f"{n} must be carried (states) or held (held: {{{n}: VALUE}})", key)
            out[int(k)] = OrderSpec(int(k), names, held)
        return out

    def rounded(self, rc) -> dict | None:
        if rc is None:
            return None
        key = "rounded_constants"
        per_inertia = (-2, -1, 0, 0, 0)
        out = {"inverse_mass": self.q(self.need(rc, "inverse_mass", key), (0, -1, 0, 0, 0), f"{key}.inverse_mass")}
        for i in range(1, 10):
            k = f"c{i}"
            dim = per_inertia if i in (3, 4, 7, 9) else qty.DIMENSIONLESS
            out[k] = self.q(self.need(rc, k, key), dim, f"{key}.{k}")
        return out

    def controls(self, cin) -> dict:
        if not isinstance(cin, dict) or not cin:
            raise self.err("must map control names to entries", "controls")
        out = {}
        for name, c in cin.items():
            key = f"controls.{name}"
            if name in STATES or name in DERIVED_DIMS:
                raise self.err("a control cannot take the name of a state or derived variable", key, name)
            unit = str(self.need(c, "unit", key))
            try:
                f, dim = qty.parse_unit(unit)
            except ValueError as err:
                raise self.err(str(err), f"{key}.unit", unit) from None
            travel = c.get("travel")
            if travel is None or not isinstance(travel, list) or len(travel) != 2:
                raise self.err("must be [min, max] in the control's unit", f"{key}.travel", travel, True)
            lo, hi = (self.num(v, f"{key}.travel") * f for v in travel)
            if not lo < hi:
                raise self.err("min must be below max", f"{key}.travel", travel)
            rate = c.get("rate")
            rate_si = None
            if rate is not None:
                rdim = tuple(a - b for a, b in zip(dim, (0, 0, 1, 0, 0)))
                rate_si = self.q(rate, rdim, f"{key}.rate")
            default = self.num(c.get("default", 0.0), f"{key}.default") * f
            role = c.get("role")
            if role is not None and role not in ROLES:
                raise self.err(f"must be one of {', '.join(ROLES)}", f"{key}.role", role)
            if role is not None and role in [o.role for o in out.values()]:
                raise self.err("two controls with the same role", f"{key}.role", role)
            out[str(name)] = Control(str(name), unit, f, dim, (lo, hi), rate_si, default, role)
        return out

    def table_spec(self, name: str, t) -> TableSpec:
        key = f"tables.{name}"
        if not isinstance(t, dict):
            raise self.err("must be a mapping with file and axes", key, t, True)
        file = str(self.need(t, "file", key))
        axes = self.need(t, "axes", key)
        if not isinstance(axes, dict) or not axes:
            raise self.err("must map each breakpoint column's variable to its unit, e.g. {alpha: deg}",
                           f"{key}.axes", axes, True)
        names = [str(a) for a in axes]
        units = []
        for a, u in axes.items():
            if u is None or str(u).strip() == "":
                raise self.err("missing unit (write 1 for a dimensionless axis)", f"{key}.axes.{a}")
            units.append(str(u))
        unit = str(t.get("unit", "1"))
        interp = t.get("interpolation", "linear")
        extra = t.get("extrapolate", "none")
        interp_l = self.per_axis(interp, names, KINDS, f"{key}.interpolation")
        if self.override:
            interp_l = [self.override] * len(names)
        extra_l = self.per_axis(extra, names, EXTRAPOLATION, f"{key}.extrapolate")
        for k in t:
            if k not in ("file", "column", "axes", "unit", "interpolation", "extrapolate", "provenance", "layout",
                         "optional"):
                raise self.err("unknown key (file, column, axes, unit, interpolation, extrapolate, provenance, "
                               "layout, optional)", f"{key}.{k}")
        layout = str(t.get("layout", "long"))
        if layout not in ("long", "wide"):
            raise self.err("must be long (one row per grid node) or wide (2-D: one row per first-axis "
                           "breakpoint, a column per second-axis breakpoint)", f"{key}.layout", layout)
        if layout == "wide" and (len(names) != 2 or t.get("column") is not None):
            raise self.err("a wide table has exactly two axes and no column", f"{key}.layout", layout)
        optional = t.get("optional", False)
        if not isinstance(optional, bool):
            raise self.err("must be true or false", f"{key}.optional", optional)
        return TableSpec(name, file, t.get("column"), names, units, unit, interp_l, extra_l,
                         str(t.get("provenance", "")).strip(), layout, optional)

    def per_axis(self, v, names, allowed, key) -> list[str]:
        if isinstance(v, str):
            vals = {n: v for n in names}
        elif isinstance(v, dict):
            for k in v:
                if k not in names:
                    raise self.err(f"not an axis of this table ({', '.join(names)})", f"{key}.{k}")
            vals = {n: str(v.get(n, "linear" if allowed is KINDS else "none")) for n in names}
        else:
            raise self.err(f"must be one of {', '.join(allowed)} or a mapping per axis", key, v, True)
        for n, x in vals.items():
            if x not in allowed:
                raise self.err(f"must be one of {', '.join(allowed)}", f"{key}.{n}" if isinstance(v, dict) else key, x)
        return [vals[n] for n in names]

    def build_table(self, s: TableSpec, dims: dict) -> Table:
        key = f"tables.{s.name}"
        variables, factors, disp = [], [], []
        for a, u in zip(s.axes, s.axis_units):
            m = re.fullmatch(r"\s*(?:abs\(\s*(\w+)\s*\)|(\w+))\s*", a)
            var = (m.group(1) or m.group(2)) if m else None
            if var in ALPHADOT:
                raise self.err("alphadot comes from the alpha equation; it cannot be a table axis", f"{key}.axes", a)
            if var is None or var not in dims:
                raise self.err(f"unknown variable (known: {', '.join(sorted(dims))}; abs(NAME) allowed)",
                               f"{key}.axes", a)
            try:
                f, dim = qty.parse_unit(u)
            except ValueError as err:
                raise self.err(str(err), f"{key}.axes.{a}", u) from None
            if tuple(dim) != tuple(dims[var]):
                raise self.err(f"{u!r} is {qty.dimension_name(dim)}, {var} is {qty.dimension_name(dims[var])}",
                               f"{key}.axes.{a}", u)
            variables.append(a.replace(" ", ""))
            factors.append(f)
            disp.append(u)
        try:
            vf, _ = qty.parse_unit(s.unit)
        except ValueError as err:
            raise self.err(str(err), f"{key}.unit", s.unit) from None
        csv = self.path / s.file
        data = read_csv(csv)
        if s.layout == "wide":
            axes, values = grid_from_wide(data)
        else:
            axes, values, _ = grid_from_rows(data, len(s.axes), s.column)
        axes_si = [a * f for a, f in zip(axes, factors)]
        return Table(s.name, axes_si, values * vf, s.interpolation, s.extrapolate, variables=variables,
                     file=str(csv), units=disp, to_display=[1.0 / f for f in factors])

    def multiplier(self, text, key: str, tables: dict, dims: dict) -> Multiplier:
        m = _MULT.match(str(text))
        if not m:
            raise self.err("not a multiplier (NAME, NAME/QUANTITY, NAME/NAME, sign(NAME), abs(NAME), table:NAME)",
                           key, text)
        func, fvar, is_table, var, denom = m.groups()
        if func:
            if fvar not in dims:
                raise self.err(f"unknown variable (known: {', '.join(sorted(dims))})", key, text)
            if func == "abs" and tuple(dims[fvar]) not in (qty.DIMENSIONLESS, qty.ANGLE):
                raise self.err("abs() of a quantity with units; normalise it first", key, text)
            return Multiplier(str(text), fvar, 1.0, func)
        if is_table:
            if var not in tables:
                raise self.err(f"unknown table (tables: {', '.join(sorted(tables))})", key, text)
            return Multiplier(str(text), var, 1.0, "table")
        if var not in dims:
            hint = f"; for a table write table:{var}" if var in tables else ""
            raise self.err(f"unknown variable (known: {', '.join(sorted(dims))}){hint}", key, text)
        if denom is not None and denom.strip() in dims:
            den = denom.strip()
            if tuple(dims[den]) != tuple(dims[var]):
                raise self.err(f"{var} is {qty.dimension_name(dims[var])}, {den} is "
                               f"{qty.dimension_name(dims[den])}; a ratio needs the same dimension", key, text)
            return Multiplier(str(text), var, 1.0, "ratio", den)
        if denom is None:
            if tuple(dims[var]) not in (qty.DIMENSIONLESS, qty.ANGLE):
                raise self.err(f"{var} is {qty.dimension_name(dims[var])}; normalise it, e.g. {var}/{qty._example(dims[var]).replace(' ', '')}",
                               key, text)
            return Multiplier(str(text), var, 1.0)
        scale = qty.to_si(denom, dims[var], file=self.file, key=key,
                          default_unit="" if tuple(dims[var]) == qty.DIMENSIONLESS else None)
        if scale == 0:
            raise self.err("division by zero", key, text)
        return Multiplier(str(text), var, 1.0 / scale)

    def term(self, t, key: str, tables: dict, dims: dict, alphadot: str = "no") -> Term:
        """One term; `alphadot`: 'no' (alphadot, alphadot_hat not allowed), 'yes', or 'linear' (at most one
        alphadot factor, as the force coefficients need so that the alpha equation can be solved)."""
        if isinstance(t, str):
            t = {"table": t}
        if not isinstance(t, dict):
            raise self.err("a term is a table name or a mapping {table, constant, times, at, when}", key, t, True)
        for k in t:
            if k not in ("table", "constant", "times", "at", "when"):
                raise self.err("unknown key (table, constant, times, at, when)", f"{key}.{k}")
        when = t.get("when")
        if when is not None and str(when) not in self.params_known:
            raise self.err(f"must name a parameter ({', '.join(self.params_known)})", f"{key}.when", when)
        table = t.get("table")
        missing = getattr(self, "missing", {})
        if table is not None and str(table) in missing and when is None:
            raise self.err("an optional table (its file may be missing) needs a switch: when: PARAMETER",
                           f"{key}.when", table)
        if table is not None and str(table) not in tables and str(table) not in missing:
            raise self.err(f"unknown table (tables: {', '.join(sorted(tables))})", f"{key}.table", table)
        if table is None and "constant" not in t and not t.get("times"):
            raise self.err("a term needs a table, a constant or multipliers", key)
        const = self.num(t.get("constant", 1.0), f"{key}.constant")
        times = t.get("times") or []
        if not isinstance(times, list):
            times = [times]
        mults = [self.multiplier(x, f"{key}.times[{i}]", tables, dims) for i, x in enumerate(times)]
        nad = 0
        for i, m in enumerate(mults):
            if m.var in ALPHADOT or m.den in ALPHADOT:
                if alphadot == "no" or m.func in ("table", "ratio") or (m.func is not None and alphadot == "linear"):
                    raise self.err("alphadot and alphadot_hat are multipliers of the build-up only (a factor "
                                   "NAME or NAME/QUANTITY)", f"{key}.times[{i}]", m.text)
                nad += 1
        if alphadot == "linear" and nad > 1:
            raise self.err("a force coefficient may hold alphadot only linearly (one factor per term), so that "
                           "the alpha equation is solved exactly", f"{key}.times", times)
        if table is not None and str(table) in tables and any(v.replace("abs(", "").rstrip(")") in ALPHADOT
                                     for v in tables[str(table)].variables):
            raise self.err("a table of alphadot cannot be looked up (alphadot comes from the alpha equation)",
                           f"{key}.table", table)
        at = {}
        for k, v in (t.get("at") or {}).items():
            if k not in dims or k in ALPHADOT:
                raise self.err("unknown variable", f"{key}.at.{k}")
            at[str(k)] = qty.to_si(v, dims[k], file=self.file, key=f"{key}.at.{k}",
                                   default_unit="" if tuple(dims[k]) == qty.DIMENSIONLESS else None)
        return Term(None if table is None else str(table), const, mults, at, key,
                    None if when is None else str(when))

    def engine(self, e, controls: dict, tables: dict) -> EngineSpec:
        if not isinstance(e, dict):
            raise self.err("must be a mapping with model", "engine", e, True)
        model = str(self.need(e, "model", "engine"))
        if model not in ENGINES:
            raise self.err(f"unknown engine model (known: {', '.join(ENGINES)})", "engine.model", model)
        ctl = str(self.need(e, "control", "engine"))
        if ctl not in controls:
            raise self.err("not a control of this aircraft", "engine.control", ctl)
        hx = self.q(e.get("angular_momentum", "0 kg*m^2/s"), qty.ANG_MOMENTUM, "engine.angular_momentum")
        spec = EngineSpec(model, ctl, angular_momentum=hx)
        noz = e.get("nozzle")
        if noz is not None:
            if not isinstance(noz, dict):
                raise self.err("must be a mapping {x, z, deflection}", "engine.nozzle", noz, True)
            for k in noz:
                if k not in ("x", "z", "deflection"):
                    raise self.err("unknown key (x, z, deflection)", f"engine.nozzle.{k}")
            spec.nozzle_x = self.q(noz.get("x", "0 m"), qty.LENGTH, "engine.nozzle.x")
            spec.nozzle_z = self.q(noz.get("z", "0 m"), qty.LENGTH, "engine.nozzle.z")
            dfl = noz.get("deflection")
            if dfl is not None:
                dfl = str(dfl)
                if dfl not in controls:
                    raise self.err("not a control of this aircraft", "engine.nozzle.deflection", dfl)
                if tuple(controls[dfl].dim) != qty.ANGLE:
                    raise self.err("the nozzle deflection must be an angle control", "engine.nozzle.deflection", dfl)
                spec.deflection = dfl
        if model == "thrust":
            if tuple(controls[ctl].dim) != qty.FORCE:
                raise self.err("the thrust control must have a force unit (N, lbf)", f"controls.{ctl}.unit",
                               controls[ctl].unit)
            return spec
        th = self.need(e, "thrust", "engine")
        for k in ("idle", "military", "maximum"):
            tn = str(self.need(th, k, "engine.thrust"))
            if tn not in tables:
                raise self.err("unknown table", f"engine.thrust.{k}", tn)
            spec.tables[k] = tn
        gear = self.need(e, "gearing", "engine")
        for k in ("break", "slope_low", "slope_high", "offset_high"):
            spec.gearing[k] = self.num(self.need(gear, k, "engine.gearing"), f"engine.gearing.{k}")
        lag = self.need(e, "lag", "engine")
        spec.lag["rate"] = self.q(self.need(lag, "rate", "engine.lag"), (0, 0, -1, 0, 0), "engine.lag.rate")
        for k in ("military", "target_above", "target_below", "rtau_dp1", "rtau_dp2", "rtau_slope",
                  "rtau_intercept", "rtau_near", "rtau_far"):
            spec.lag[k] = self.num(self.need(lag, k, "engine.lag"), f"engine.lag.{k}")
        return spec
