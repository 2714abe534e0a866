"""`simulate:` case section, `f4bif simulate` end to end on the aircraft, HDF5 round trip and plots."""

import numpy as np
import pytest
from click.testing import CliRunner

from f4bif.cli import main
from f4bif.errors import CaseError, DataError
from f4bif.io import schema_simulate
from f4bif.io.case import load_case
from f4bif.io.hdf5 import read_results
from f4bif.simulate.feedback import CONDITION_OPS, actuators_from_data, feedback_from_data
from f4bif.simulate.integrate import ADAPTIVE_METHODS, STIFF_METHODS, SimulationOptions
from f4bif.simulate.programs import PROGRAM_TYPES, Constant, Doublet, Pulse, Ramp, Sum, programs_from_data
from f4bif.simulate.store import read_simulation

CASE = """
name: sim_small
model: {order: 8}
controls: {delta_stab: -2, thrust: 60000}
start:
  trim: {alpha_guess_deg: 8}
simulate:
  t_end: 3
  sample_rate: 10
  rtol: 1.0e-7
  atol: 1.0e-9
  programs:
    - {control: delta_stab, ramp: {t0: 0.5, t1: 2.5, to: -4}}
    - {control: delta_a, doublet: {t: 0.5, half_width: 0.5, amplitude: 2}}
  feedback:
    - {control: delta_tv, state: q, gain: -0.5, when: {state: q, op: ">=", value: 0.5}}
  actuators:
    - {control: delta_tv, min: -22, max: 22, rate: 60, tau: 0.05}
output: {h5: OUT}
"""


def _case(write_case, tmp_path, text=CASE):
    return write_case(text.replace("OUT", str(tmp_path / "sim.h5")))


def test_section_converts_to_internal_units(write_case, tmp_path):
    c = load_case(_case(write_case, tmp_path))
    sec = c.sections["simulate"]
    assert sec.t_span == (0.0, 3.0)
    # plain data (no engine objects), built into programs, laws and actuators by f4bif.simulate
    assert sec.programs["delta_stab"] == [{"kind": "ramp", "t0": 0.5, "t1": 2.5, "start": pytest.approx(np.radians(-2)),
                                              "end": pytest.approx(np.radians(-4))}]
    progs = programs_from_data(sec.programs)
    ramp = progs["delta_stab"]
    assert isinstance(ramp, Ramp) and ramp.start == pytest.approx(np.radians(-2)) and ramp.end == pytest.approx(np.radians(-4))
    dbl = progs["delta_a"]
    assert isinstance(dbl, Sum) and isinstance(dbl.parts[0], Constant) and isinstance(dbl.parts[1], Doublet)
    assert dbl.value(0.75) == pytest.approx(np.radians(2))
    (law,) = feedback_from_data(sec.feedback)
    assert law.gain == pytest.approx(-0.5) and law.when.threshold == pytest.approx(np.radians(0.5))
    (act,) = actuators_from_data(sec.actuators)
    assert act.hi == pytest.approx(np.radians(22)) and act.rate == pytest.approx(np.radians(60))
    assert SimulationOptions(**sec.options).rtol == 1e-7


def test_a_lone_pulse_rides_on_the_controls_value(write_case, tmp_path):
    text = CASE.replace("{control: delta_a, doublet: {t: 0.5, half_width: 0.5, amplitude: 2}}",
                        "{control: delta_stab, pulse: {t: 0.5, duration: 1, amplitude: 2}}")
    text = text.replace("    - {control: delta_stab, ramp: {t0: 0.5, t1: 2.5, to: -4}}\n", "")
    p = programs_from_data(load_case(_case(write_case, tmp_path, text)).sections["simulate"].programs)
    s = p["delta_stab"]
    assert isinstance(s, Sum) and isinstance(s.parts[1], Pulse)
    assert float(s.value(0.0)) == pytest.approx(np.radians(-2)) and float(s.value(1.0)) == pytest.approx(0.0)


def test_case_vocabulary_is_what_the_integrator_takes():
    # the case schema keeps its own names (it imports nothing of f4bif.simulate): they must agree
    assert set(schema_simulate.METHODS) == set(ADAPTIVE_METHODS + STIFF_METHODS)
    assert set(schema_simulate.PROGRAM_KINDS) == set(PROGRAM_TYPES)
    assert set(schema_simulate.ADDITIVE_KINDS) == {"pulse", "doublet"}
    assert set(schema_simulate.OPS) == set(CONDITION_OPS)
    d = SimulationOptions()
    f = schema_simulate.SIMULATE.fields
    assert f["method"].default == d.method and f["rtol"].default == d.rtol and f["atol"].default == d.atol
    assert f["sample_rate"].default == d.sample_rate
    assert np.radians(f["range_margin"].default) == pytest.approx(d.range_margin, rel=1e-15)


def test_missing_time_history_is_a_data_error(tmp_path):
    from f4bif.io.hdf5 import write_results
    write_results(tmp_path / "e.h5")
    with pytest.raises(DataError, match="no time history 'simulation' in the result file") as err:
        read_simulation(read_results(tmp_path / "e.h5"))
    assert str(tmp_path / "e.h5") in str(err.value)


@pytest.mark.parametrize("patch, key", [
    (("t_end: 3", "t_end: 3\n  t_ends: 4"), "simulate.t_ends"),
    (("{t0: 0.5, t1: 2.5, to: -4}", "{t0: 2.5, t1: 0.5, to: -4}"), "simulate.programs[0].ramp.t1"),
    (("state: q, gain", "state: qq, gain"), "simulate.feedback[0].state"),
    (("rate: 60", "rate: -60"), "simulate.actuators[0].rate"),
    (("start:\n  trim: {alpha_guess_deg: 8}\n", ""), "simulate"),
])
def test_bad_sections_name_the_key(write_case, tmp_path, patch, key):
    text = CASE.replace(*patch)
    with pytest.raises(CaseError) as err:
        load_case(_case(write_case, tmp_path, text))
    assert f"`{key}`" in str(err.value)


def test_cli_end_to_end_and_round_trip(write_case, tmp_path):
    p = _case(write_case, tmp_path)
    r = CliRunner().invoke(main, ["simulate", str(p)])
    assert r.exit_code == 0, r.output
    assert "31 samples" in r.output and "end time reached" in r.output and "feedback[0]" in r.output
    back = read_simulation(read_results(tmp_path / "sim.h5"))
    assert back.t.size == 31 and back.status == 0
    a = back.state("alpha")
    from f4bif.model import Aircraft
    ac = Aircraft.from_config(order=8)
    x_trim = ac.trim(ac.controls({"delta_stab": np.radians(-2)}), ac.default_state(alpha=np.radians(8)))
    assert np.allclose(back.x[0], x_trim, atol=1e-9)                  # starts on the trim at -2 deg
    assert np.max(np.abs(ac.f(back.x[0], back.u[0]))) < 1e-9
    assert np.degrees(back.control("delta_stab")[-1]) == pytest.approx(-4.0)
    assert np.degrees(back.control("delta_a")[[7, 12, 16]]) == pytest.approx([2.0, -2.0, 0.0])  # the doublet
    assert {"n_z", "gamma", "h_dot"} <= set(back.derived)
    # wings-level trimmed start: gamma = theta - alpha
    assert np.degrees(back.derived["gamma"][0]) == pytest.approx(np.degrees(back.state("theta")[0] - a[0]), abs=1e-6)
    assert back.events[0].kind == "engage"
    assert (tmp_path / "sim_time_history.png").stat().st_size > 10_000


def test_baseline_flag_and_start_from_equilibrium_result(write_case, tmp_path):
    from f4bif.io.hdf5 import write_results
    from f4bif.model import Aircraft
    from f4bif.results import Branch
    ac = Aircraft.from_config(order=8)
    u = ac.controls({"delta_stab": np.radians(-3)})
    x = ac.trim(u, ac.default_state(alpha=np.radians(9)))
    b = Branch("0", "delta_stab", ac.state_names, np.array([np.radians(-3)]), x[None, :], np.zeros(1),
               stable=np.array([True]), n_unstable=np.array([0]))
    eq = tmp_path / "eq.h5"
    write_results(eq, [b])
    text = CASE.replace("start:\n  trim: {alpha_guess_deg: 8}\n", f"start:\n  from_result: {{file: {eq}, index: 0}}\n")
    text = text.replace("    - {control: delta_stab, ramp: {t0: 0.5, t1: 2.5, to: -4}}\n", "")
    p = _case(write_case, tmp_path, text)
    r = CliRunner().invoke(main, ["simulate", str(p), "--no-plots"])
    assert r.exit_code == 0, r.output
    back = read_simulation(read_results(tmp_path / "sim.h5"))
    # the branch's delta_stab (-3 deg) replaces the controls value; the run starts on the equilibrium
    assert np.degrees(back.control("delta_stab")[0]) == pytest.approx(-3.0)
    assert np.allclose(back.x[0], x, atol=1e-12)


def test_start_from_periodic_orbit_phase(write_case, tmp_path):
    from f4bif.io.hdf5 import write_results
    from f4bif.model import Aircraft
    from f4bif.results import PeriodicBranch
    from f4bif.runs.simulate import initial_state
    ac = Aircraft.from_config(order=8)
    u = ac.controls({"delta_stab": np.radians(-9)})
    x = ac.trim(u, ac.default_state(alpha=np.radians(20)))
    M = 21
    mesh = np.linspace(0, 1, M)
    prof = np.tile(x, (M, 1))
    prof[:, 0] = np.radians(10) * np.sin(2 * np.pi * mesh)      # a roll-rate oscillation
    pb = PeriodicBranch("A:HB0", "delta_stab", ac.state_names, np.array([np.radians(-9)]), np.array([1.2]),
                        np.zeros(1), mesh[None], prof[None], prof.max(0)[None], prof.min(0)[None],
                        np.ones((1, 8), complex), np.array([True]), np.zeros(1))
    f = tmp_path / "po.h5"
    write_results(f, periodic=[pb])
    text = CASE.replace("start:\n  trim: {alpha_guess_deg: 8}\n", "")
    text = text.replace("  t_end: 3\n", f"  t_end: 3\n  from_periodic: {{file: {f}, index: 0, phase: 0.25}}\n")
    c = load_case(_case(write_case, tmp_path, text))
    x0, u0 = initial_state(c, ac, [], np.array([c.controls[k] for k in ac.control_names]), c.sections["simulate"])
    assert x0[0] == pytest.approx(np.radians(10) * np.interp(0.25, mesh, np.sin(2 * np.pi * mesh)))
    assert u0[0] == pytest.approx(np.radians(-9))


def test_range_stop_message_through_the_cli(write_case, tmp_path):
    # a large nose-up stabilator step with the nozzle at full travel pitches past the table's alpha range
    text = CASE.replace("    - {control: delta_stab, ramp: {t0: 0.5, t1: 2.5, to: -4}}\n",
                        "    - {control: delta_stab, step: {t: 0.1, to: -21}}\n    - {control: delta_tv, constant: 22}\n")
    text = text.replace("t_end: 3", "t_end: 40").replace("  feedback:\n    - {control: delta_tv, state: q, gain: -0.5, when: {state: q, op: \">=\", value: 0.5}}\n", "")
    p = _case(write_case, tmp_path, text)
    r = CliRunner().invoke(main, ["simulate", str(p), "--no-plots"])
    assert r.exit_code == 0, r.output
    assert "aerodynamic table range" in r.output and "alpha = 109.9 deg" in r.output


def test_perturbation_schedules_off_and_projection_plot(write_case, tmp_path):
    from f4bif.io.hdf5 import write_results
    from f4bif.model import Aircraft
    from f4bif.results import Branch
    ac = Aircraft.from_config(order=8)
    pts = []
    for ds in np.radians([-1.0, -2.0, -3.0, -4.0]):
        u = ac.controls({"delta_stab": ds})
        pts.append(ac.trim(u, ac.default_state(alpha=np.radians(8))))
    b = Branch("0", "delta_stab", ac.state_names, np.radians([-1.0, -2.0, -3.0, -4.0]), np.array(pts),
               np.arange(4.0), stable=np.ones(4, bool), n_unstable=np.zeros(4, int), label="A")
    eq = tmp_path / "eq.h5"
    write_results(eq, [b])
    sched = tmp_path / "s.csv"
    sched.write_text("alpha,delta_tv\n0,5\n90,5\n")           # would hold delta_tv at 5 deg if applied
    text = CASE.replace("start:", f"schedules:\n  - {{control: delta_tv, state: alpha, table: {sched}}}\nstart:")
    text = text.replace("  t_end: 3\n", f"  t_end: 3\n  schedules: false\n  perturb: {{beta: 2}}\n"
                                       f"  plots: {{equilibria: {eq}, states: [alpha, beta, n_z, gamma]}}\n")
    p = _case(write_case, tmp_path, text)
    r = CliRunner().invoke(main, ["simulate", str(p)])
    assert r.exit_code == 0, r.output
    back = read_simulation(read_results(tmp_path / "sim.h5"))
    assert np.degrees(back.state("beta")[0]) == pytest.approx(2.0, abs=1e-9)
    assert np.degrees(back.control("delta_tv")[0]) == pytest.approx(0.0)          # schedule not applied
    assert (tmp_path / "sim_alpha_vs_delta_stab.png").stat().st_size > 10_000
    assert (tmp_path / "sim_time_history.png").stat().st_size > 10_000
    # the same case with the schedule on: delta_tv = 5 deg from the start
    r = CliRunner().invoke(main, ["simulate", str(_case(write_case, tmp_path, text.replace("schedules: false", "schedules: true"))),
                                  "--no-plots"])
    assert r.exit_code == 0, r.output
    assert np.degrees(read_simulation(read_results(tmp_path / "sim.h5")).control("delta_tv")[0]) == pytest.approx(5.0)
