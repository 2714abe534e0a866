"""`f4bif linearize`: the state-space model dx = A dx + B du (C = I, D = 0) at a point of a result, for
MATLAB (linmod convention), NumPy and JSON, with its modal table. Internal units (rad, rad/s, m/s, N)."""

from __future__ import annotations

import json
import os
from dataclasses import dataclass

import numpy as np

from f4bif.errors import CaseError
from f4bif.facts import CONTROL_NAMES, INTERNAL_UNITS
from f4bif.files import atomic_path
from f4bif.io.case import Case
from f4bif.io.hdf5 import read_results
from f4bif.runs import build
from f4bif.runs.common import ShortRepr

FORMATS = {".mat": "mat", ".npz": "npz", ".json": "json"}


@dataclass(repr=False)
class Linearization(ShortRepr):
    """A, B, C, D at one point (internal units), the trim (x0, u0), names and units, and where it went."""

    A: np.ndarray
    B: np.ndarray
    x0: np.ndarray
    u0: np.ndarray
    state_names: tuple[str, ...]
    input_names: tuple[str, ...]
    where: str
    path: str | None = None

    @property
    def C(self) -> np.ndarray:
        return np.eye(self.A.shape[0])

    @property
    def D(self) -> np.ndarray:
        return np.zeros_like(self.B)

    @property
    def state_units(self) -> list[str]:
        return [INTERNAL_UNITS.get(n, "1") for n in self.state_names]

    @property
    def input_units(self) -> list[str]:
        return [INTERNAL_UNITS.get(n, "1") for n in self.input_names]

    def modes(self) -> list[tuple[complex, float, float, float]]:
        """(eigenvalue, frequency |Im| rad/s, natural frequency |lambda| rad/s, damping ratio -Re/|lambda|)
        for each eigenvalue of A, complex pairs once (Im >= 0), sorted by real part, least stable first."""
        out = []
        for lam in sorted(np.linalg.eigvals(self.A), key=lambda z: -z.real):
            if lam.imag < -1e-12 * (1.0 + abs(lam)):
                continue
            wn = abs(lam)
            out.append((complex(lam), abs(lam.imag), wn, -lam.real / wn if wn > 0 else float("nan")))
        return out

    def modal_table(self) -> str:
        lines = [f"{'eigenvalue [1/s]':>26} {'omega [rad/s]':>14} {'omega_n [rad/s]':>16} {'zeta':>9}  mode"]
        for lam, w, wn, z in self.modes():
            kind = "oscillatory" if w > 0 else ("unstable" if lam.real > 0 else "real")
            if w > 0 and lam.real > 0:
                kind = "oscillatory, unstable"
            lines.append(f"{lam.real:>12.5g} {lam.imag:+12.5g}i {w:>14.5g} {wn:>16.5g} {z:>9.4f}  {kind}")
        return "\n".join(lines)

    def as_dict(self) -> dict:
        return {"A": self.A, "B": self.B, "C": self.C, "D": self.D, "x0": self.x0, "u0": self.u0,
                "StateName": list(self.state_names), "InputName": list(self.input_names),
                "OutputName": list(self.state_names), "StateUnit": self.state_units,
                "InputUnit": self.input_units, "where": self.where}

    def _summary(self) -> str:
        return f"{self.A.shape[0]} states, {self.B.shape[1]} inputs at {self.where}, path={self.path!r}"


def write_linearization(lin: Linearization, path: str) -> str:
    """Write .mat (scipy.io.savemat: A, B, C, D, x0, u0 and StateName/InputName/OutputName cell arrays),
    .npz or .json, chosen by the suffix of `path`."""
    fmt = FORMATS.get(os.path.splitext(path)[1].lower())
    if fmt is None:
        raise CaseError(f"unknown suffix; use one of {', '.join(FORMATS)}", key="-o", value=path)
    d = lin.as_dict()
    with atomic_path(path, suffix=os.path.splitext(path)[1]) as tmp:
        if fmt == "mat":
            from scipy.io import savemat  # deferred: scipy.io only for this export
            cells = {k: np.array(v, dtype=object) for k, v in d.items() if isinstance(v, list)}
            savemat(tmp, {**{k: v for k, v in d.items() if not isinstance(v, list)}, **cells})
        elif fmt == "npz":
            with open(tmp, "wb") as fh:
                np.savez(fh, **{k: (np.array(v) if isinstance(v, list) else v) for k, v in d.items()})
        else:
            out = {k: (v.tolist() if isinstance(v, np.ndarray) else v) for k, v in d.items()}
            with open(tmp, "w", encoding="utf-8") as fh:
                json.dump(out, fh, indent=1)
    lin.path = path
    return path


def run_linearize(case: Case, result: str, *, label: int | None = None, index: int | None = None,
                  branch: str | None = None, output: str | None = None) -> Linearization:
    """A and B at the special point with LAB `label` of `result`, or at point `index` of `branch` (default
    the first); the case supplies the model (its schedules closed around A). Written to `output` if given."""
    if (label is None) == (index is None):
        raise CaseError("give either --label N or --index I (with --branch B)", key="--label")
    res = read_results(result)
    if label is not None:
        b, sp = build.point_by_label(result, label, key="--label")
        i = int(sp.index)
        x = np.array(sp.state, dtype=float)
        where = f"LAB {label} ({sp.type.value} on branch {b.label or b.id}, point {i})"
    else:
        b = res.branch(branch) if branch is not None else (res.branches[0] if res.branches else None)
        if b is None:
            raise CaseError("no such branch" if branch else "the result holds no branch", key="--branch",
                            value=branch)
        if not -b.n_points <= index < b.n_points:
            raise CaseError(f"branch {b.id} has {b.n_points} points", key="--index", value=index)
        i = index % b.n_points
        x = np.array(b.states[i], dtype=float)
        where = f"point {i} of branch {b.label or b.id}"
    system = build.system_for_branch(case, b)
    if tuple(system.state_names) != tuple(b.state_names):
        raise CaseError(f"branch {b.id} has states {', '.join(b.state_names)}; the case's model has "
                        f"{', '.join(system.state_names)}", key="--case")
    par = np.array(system.meta["par0"], dtype=float)
    if b.parameter_name in system.par_names:
        par[system.par_index(b.parameter_name)] = float(b.parameter[i])
    ac = system.meta["aircraft"]
    u = par * np.where(np.arange(par.size) == system.meta["free_index"], system.meta["scale"], 1.0)
    A = np.real(np.asarray(system.dfdx(x, par), dtype=float))
    B = np.real(np.asarray(ac.jac_u(x, u), dtype=float))
    lin = Linearization(A, B, x, u, tuple(system.state_names), tuple(CONTROL_NAMES), where)
    if output:
        write_linearization(lin, output)
    return lin
