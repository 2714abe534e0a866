"""The level-flight branch of a declarative aircraft: the wings-level trims continued in the airspeed
(throttle, alpha and the pitch control the unknowns, `FlightModel.trim_system`), the stability of every
trim from the eigenvalues of the aircraft at the trimmed controls, and the trims at given speeds.

The case gives the aircraft, the altitude, the parameters and the start (`start.trim.speed`, `gamma`).
"""

from __future__ import annotations

import time
from dataclasses import dataclass, field

import numpy as np

from f4bif.continuation.equilibria import continue_equilibrium
from f4bif.continuation.options import ContinuationOptions
from f4bif.errors import CaseError
from f4bif.io.case import Case
from f4bif.io.hdf5 import write_results
from f4bif.results import Branch, PointType
from f4bif.runs import build
from f4bif.runs.common import ShortRepr


@dataclass(repr=False)
class LevelFlightResult(ShortRepr):
    """The trim branch (parameter V, states the trim unknowns, SI), the dynamic stability along it, the
    changes of stability (V, kind, eigenvalue) and the trims at the requested speeds."""

    branch: Branch
    changes: list[dict]
    trims: list[dict]
    h5_path: str | None
    runtime_s: float = 0.0
    notes: list = field(default_factory=list)

    def _summary(self) -> str:
        return (f"{self.branch.n_points} trims, V {self.branch.parameter.min():.4g} ... "
                f"{self.branch.parameter.max():.4g} m/s, {len(self.changes)} stability change(s), "
                f"h5={self.h5_path!r}, {self.runtime_s:.2f} s")


def _dynamics(ac, z, V):
    """Eigenvalues of the aircraft at the trim z of the trim system at airspeed V."""
    m = ac.model
    x13, c = m.trim_point(z, V, ac.h, ac.gamma)
    sys = m.as_system(m.engine.control, controls=c, params=ac.params, h=ac.h, order=ac.order)
    idx = [list(m.state_names(13)).index(n) for n in sys.state_names]
    x = x13[idx]
    return np.linalg.eigvals(sys.dfdx(x, np.array([c[m.engine.control]]))), x, c


def run_level_flight(case: Case, v_min: float, v_max: float, *, speeds=(), output: str | None = None,
                     ds: float = 0.5, max_steps: int = 2000) -> LevelFlightResult:
    """Continue the case's wings-level trim in V over [v_min, v_max] (m/s); trims at `speeds` (m/s)."""
    if not case.declarative or case.start is None or case.start.kind != "trim":
        raise CaseError("the level-flight branch needs a declarative aircraft and a `start.trim`",
                        file=case.path, key="start")
    t0 = time.perf_counter()
    ac = build.build_aircraft(case)
    ac.gamma = case.start.trim["gamma"]
    m = ac.model
    sysT = m.trim_system(ac.h, ac.gamma, params=ac.params, controls=ac.controls_si)
    r = ac.trim_result
    z0 = np.array([r.controls[m.engine.control], r.states["alpha"], r.states["beta"],
                   r.controls[m.roles["pitch"]], r.controls[m.roles["roll"]], r.controls[m.roles["yaw"]]])
    opts = ContinuationOptions(ds=ds, ds_min=1e-6, ds_max=4 * ds, max_steps=max_steps, p_min=v_min, p_max=v_max,
                               detect=frozenset({PointType.LP}))
    b = continue_equilibrium(sysT, z0, np.array([case.start.trim["speed"]]), "V", opts, branch_id="level")
    n_un = np.zeros(b.n_points, dtype=int)
    eigs = []
    for i in range(b.n_points):
        lam, _, _ = _dynamics(ac, b.states[i], b.parameter[i])
        eigs.append(lam)
        n_un[i] = int(np.sum(lam.real > 0))
    b.extra["n_unstable_dynamic"] = n_un
    b.n_unstable = n_un
    b.stable = n_un == 0
    b.eigenvalues = None
    b.label = "level flight"
    b.options["scale"] = 1.0
    changes = []
    for i in np.nonzero(np.diff(n_un))[0]:
        lam0, lam1 = eigs[i], eigs[i + 1]
        crossing = lam1[np.argmax(lam1.real)] if n_un[i + 1] > n_un[i] else lam0[np.argmax(lam0.real)]
        kind = "Hopf (complex pair)" if abs(crossing.imag) > 1e-6 else "real eigenvalue"
        changes.append({"V": 0.5 * (b.parameter[i] + b.parameter[i + 1]), "between": (i, i + 1),
                        "n_unstable": (int(n_un[i]), int(n_un[i + 1])), "kind": kind,
                        "eigenvalue": complex(crossing)})
    trims = []
    for V in speeds:
        t = m.trim(V, ac.h, gamma=ac.gamma, params=ac.params, controls=ac.controls_si)
        lam, _, _ = _dynamics(ac, np.array([t.controls[m.engine.control], t.states["alpha"], t.states["beta"],
                                            t.controls[m.roles["pitch"]], t.controls[m.roles["roll"]],
                                            t.controls[m.roles["yaw"]]]), V)
        k = np.argsort(b.parameter)
        on_branch = {n: float(np.interp(V, b.parameter[k], b.states[k, j])) for j, n in enumerate(b.state_names)}
        trims.append({"V": V, "controls": t.controls, "states": t.states, "n_unstable": int(np.sum(lam.real > 0)),
                      "eigenvalues": lam, "branch": on_branch})
    h5 = output or case.output_h5
    write_results(h5, branches=[b], case_text=case.text, settings=case.settings,
                  meta={"case_name": case.name, "command": "level-flight", "runtime_s": time.perf_counter() - t0})
    return LevelFlightResult(b, changes, trims, h5, time.perf_counter() - t0)
