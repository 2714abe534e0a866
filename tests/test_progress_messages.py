"""Per-step progress callbacks of the engines, stop reasons in display units, the max_steps line of the CLI."""

import io

import numpy as np
from click.testing import CliRunner

from f4bif.cli import main
from f4bif.cli._common import Progress
from f4bif.continuation.discovery import mirrored_reason
from f4bif.continuation.equilibria import continue_equilibrium
from f4bif.continuation.options import ContinuationOptions
from f4bif.continuation.system import ODESystem
from f4bif.runs.common import step_progress
from f4bif.simulate.integrate import simulate
from f4bif.simulate.integrate_batch import BatchOptions, simulate_batch


def fold():
    return ODESystem(lambda x, p: np.array([p[0] - x[0] ** 2]), 1, 1, state_names=("x",), par_names=("p",))


def test_trace_reports_every_step_and_the_final_count():
    calls = []
    b = continue_equilibrium(fold(), np.array([1.0]), np.array([1.0]), 0,
                             ContinuationOptions(p_min=-1, p_max=2, max_steps=40),
                             progress=lambda done, total: calls.append((done, total)))
    done = [c[0] for c in calls]
    assert all(t == 80 for _, t in calls)                    # 2 directions x max_steps
    assert done == sorted(done) and done[-1] == b.n_points - 1   # the first point is shared
    assert len(set(done)) > 10                                # step by step, not per stage


def test_stop_reasons_plain_without_display_and_in_units_with_it():
    o = ContinuationOptions(p_min=-1, p_max=2, max_steps=200, check_state_bounds=True)
    plain = fold()
    plain.state_bounds = (np.array([-0.5]), np.array([1.2]))
    b = continue_equilibrium(plain, np.array([1.0]), np.array([1.0]), 0, o)
    assert b.stop_reason == "-1: state bound: x = -0.5 reached; +1: state bound: x = 1.2 reached"
    shown = fold()
    shown.state_bounds = plain.state_bounds
    shown.display = lambda name, v: (v * 10.0, "mm") if name == "x" else (v * 100.0, "%")
    b = continue_equilibrium(shown, np.array([1.0]), np.array([1.0]), 0, o.replace(check_state_bounds=False))
    assert b.stop_reason == "-1: p_max (p = 200 %) reached; +1: p_max (p = 200 %) reached"
    b = continue_equilibrium(shown, np.array([1.0]), np.array([1.0]), 0, o)
    assert b.stop_reason == "-1: state bound: x = -5 mm reached; +1: state bound: x = 12 mm reached"


def test_mirror_flips_the_signs_the_symmetry_flips():
    s = ODESystem(lambda x, p: x, 2, 2, state_names=("alpha", "beta"), par_names=("delta_stab", "delta_a"),
                  symmetry=(lambda x: np.array([x[0], -x[1]]), lambda p: np.array([p[0], -p[1]])))
    r = "-1: state bound: beta = -30 deg reached; +1: state bound: alpha = 40 deg reached"
    assert mirrored_reason(r, s, 0) == "-1: state bound: beta = 30 deg reached; +1: state bound: alpha = 40 deg reached"
    assert mirrored_reason("+1: p_min (delta_a = -20 deg) reached", s, 1) == "+1: p_max (delta_a = 20 deg) reached"
    assert mirrored_reason("+1: p_min (-0.3) reached", s, 1) == "+1: p_max (0.3) reached"
    assert mirrored_reason("+1: max_steps (800) reached", s, 1) == "+1: max_steps (800) reached"


class Decay:
    state_names = ("x",)
    control_names = ("u",)

    def f(self, x, u):
        return np.asarray(u)[..., :1] - x


def test_integrators_report_simulated_time():
    calls = []
    simulate(Decay(), np.array([0.0]), np.array([1.0]), (0.0, 5.0), progress=lambda d, t: calls.append((d, t)))
    assert calls[-1] == (5.0, 5.0) and len(calls) > 3 and [c[0] for c in calls] == sorted(c[0] for c in calls)
    calls.clear()
    simulate_batch(Decay(), np.zeros((3, 1)), np.array([1.0]), (0.0, 1.0), options=BatchOptions(method="rk4", dt=0.1),
                   progress=lambda d, t: calls.append((d, t)))
    assert np.isclose(calls[-1][0], 1.0) and len(calls) >= 10


def test_cli_bars_stay_with_their_final_count():
    buf = io.StringIO()
    with Progress(2, desc="continue", enabled=True, file=buf) as bar:
        bar("continuation")
        tell = step_progress(bar, "continuation")
        for k in range(31):
            tell(k, 50)
        bar("plots")
    assert "continuation: 30/50 step" in buf.getvalue().splitlines()[-2] or "30/50 step" in buf.getvalue()
    off = Progress(2, enabled=False)
    assert step_progress(off, "continuation") is None and step_progress(print, "x") is None


def test_max_steps_line(tmp_path):
    case = tmp_path / "c.yaml"
    case.write_text("name: short\nmodel: {order: 8}\ncontrols: {delta_stab: -2, thrust: 60000}\n"
                    "free_parameter: {name: delta_stab, min: -21, max: 9}\n"
                    "start:\n  trim: {alpha_guess_deg: 8, guess: {V: 120}}\n"
                    "continuation: {ds: 0.02, ds_max: 0.5, max_steps: 12, detect: [LP, HB, BP]}\n"
                    f"output: {{h5: {tmp_path / 'short.h5'}}}\n")
    r = CliRunner().invoke(main, ["continue", str(case), "--no-plots"])
    assert r.exit_code == 0, r.output
    lines = [ln for ln in r.output.splitlines() if ln.startswith("branch 0 stopped after 12 steps (max_steps)")]
    assert len(lines) == 2, r.output
    assert "short of its bound -21 deg; raise continuation.max_steps or ds_max" in lines[0]
    assert "short of its bound 9 deg" in lines[1] and " deg, short" in lines[1]
