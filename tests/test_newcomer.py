"""Trim search and flight-condition trims, LAB naming, linearize/export, partial and scaled tables."""

import json
import shutil

import numpy as np
import pytest
from click.testing import CliRunner

from f4bif.cli import main
from f4bif.io import hdf5
from f4bif.io.case import load_case
from f4bif.io.points import label_map, points_table
from f4bif.model import Aircraft, TrimError
from f4bif.model.aircraft import DATA_DIR
from f4bif.model.tables import load_tables

DEG = np.pi / 180


def test_trim_failure_says_what_is_infeasible():
    ac = Aircraft.from_config(order=7, fixed_states={"V": 130.0})
    u = ac.controls({"delta_stab": -6 * DEG})
    with pytest.raises(TrimError) as e:
        ac.trim(u, ac.default_state(alpha=15 * DEG, u=u), search=True)
    msg = str(e.value)
    assert "tried 7 starts" in msg and "closest residual" in msg
    assert "V = 130 m/s cannot be trimmed at delta_stab = -6 deg" in msg and "more nose-up" in msg


def test_trim_search_keeps_first_attempt_and_finds_others():
    ac = Aircraft.from_config(order=8)
    u = ac.controls()
    g = ac.default_state(alpha=8 * DEG, u=u)
    g[5] = 120.0
    assert np.array_equal(ac.trim(u, g), ac.trim(u, g, search=True))
    ac7 = Aircraft.from_config(order=7, fixed_states={"V": 130.0})
    u7 = ac7.controls({"delta_stab": 2 * DEG})
    x = ac7.trim(u7, ac7.default_state(alpha=15 * DEG, u=u7), search=True)
    assert np.max(np.abs(ac7.f(x, u7))) < 1e-9


def test_trim_condition():
    ac = Aircraft.from_config(order=8)
    x, u, solved = ac.trim_condition(V=130.0, gamma=3 * DEG)
    assert solved == ["delta_stab", "thrust"]
    assert x[5] == pytest.approx(130.0) and x[7] - x[3] == pytest.approx(3 * DEG)
    assert np.max(np.abs(ac.f(x, u))) < 1e-9
    ac7 = Aircraft.from_config(order=7, fixed_states={"V": 130.0})
    x, u, solved = ac7.trim_condition(ac7.controls({"delta_stab": -6 * DEG}), gamma=0.0)
    assert solved == ["delta_stab"] and x[6] == pytest.approx(x[3])


def _case(tmp_path, start, extra=""):
    p = tmp_path / "c.yaml"
    p.write_text(f"""model: {{order: 7, fixed_states: {{V: 130}}}}
controls: {{delta_stab: -6}}
free_parameter: {{name: delta_stab, min: -21, max: 9}}
start: {start}
continuation: {{max_steps: 30}}
output: {{h5: {tmp_path}/c.h5}}
{extra}""")
    return str(p)


def test_case_gamma_trim_runs(tmp_path):
    r = CliRunner().invoke(main, ["continue", _case(tmp_path, "{trim: {alpha_guess_deg: 15, gamma_deg: 0}}"),
                                  "--no-plots"])
    assert r.exit_code == 0, r.output
    res = hdf5.read_results(tmp_path / "c.h5")
    b = res.branches[0]
    sha = res.meta["table_sha256"]
    assert len(json.loads(sha) if isinstance(sha, str) else sha) == 24
    r = CliRunner().invoke(main, ["continue", _case(tmp_path, "{trim: {alpha_guess_deg: 15}}"), "--no-plots"])
    assert r.exit_code != 0 and "cannot be trimmed" in r.output
    # points: EP rows and stable LABs
    out = CliRunner().invoke(main, ["points", str(tmp_path / "c.h5")]).output
    assert " EP " in out
    assert b.n_points > 0


def test_labels_linearize_export(tmp_path):
    case = _case(tmp_path, "{trim: {alpha_guess_deg: 15, gamma_deg: 0}}")
    assert CliRunner().invoke(main, ["continue", case, "--no-plots"]).exit_code == 0
    src = str(tmp_path / "c.h5")
    res = hdf5.read_results(src)
    labs = label_map(res.branches, res.periodic)
    assert sorted(labs.values()) == list(range(1, len(labs) + 1))
    r = CliRunner().invoke(main, ["linearize", src, "--case", case, "--label", "1",
                                  "-o", str(tmp_path / "a.mat")])
    assert r.exit_code == 0, r.output
    from scipy.io import loadmat
    m = loadmat(tmp_path / "a.mat")
    assert m["A"].shape == (7, 7) and m["B"].shape == (7, 5) and np.array_equal(m["C"], np.eye(7))
    assert "zeta" in r.output
    r = CliRunner().invoke(main, ["linearize", src, "--case", case, "--index", "0",
                                  "-o", str(tmp_path / "a.json")])
    assert r.exit_code == 0 and json.loads((tmp_path / "a.json").read_text())["StateName"][0] == "p"
    r = CliRunner().invoke(main, ["export", src, "--format", "csv", "-o", str(tmp_path / "csv")])
    assert r.exit_code == 0, r.output
    head = (tmp_path / "csv" / "points.csv").read_text().splitlines()[0]
    assert head.startswith("LAB,type") and "alpha [deg]" in head
    r = CliRunner().invoke(main, ["export", src, "--format", "mat", "-o", str(tmp_path / "r.mat")])
    assert r.exit_code == 0 and "branches" in loadmat(tmp_path / "r.mat")


def test_partial_and_scaled_tables(tmp_path):
    d = tmp_path / "t"
    d.mkdir()
    shutil.copy(DATA_DIR / "Cn_beta.csv", d)
    t = load_tables(d, fallback=DATA_DIR, scale={"Cn_beta": 1.1})
    assert "Cn_beta" not in t.fallbacks and len(t.fallbacks) == 23
    ref = load_tables(DATA_DIR)
    assert np.allclose(t["Cn_beta"].values, 1.1 * ref["Cn_beta"].values)
    with pytest.raises(ValueError):
        load_tables(d)
    r = CliRunner().invoke(main, ["info", "--tables", str(d)])
    assert r.exit_code == 0 and "your tables" in r.output and "Cn_da" in r.output


def test_start_label_and_periodic_label_schema(tmp_path):
    h5 = tmp_path / "e.h5"
    p = _case(tmp_path, f"{{from_result: {{file: {h5}, label: 1}}}}")
    (tmp_path / "e.h5").write_bytes(b"")
    c = load_case(p)
    assert c.start.label == 1
    text = points_table([], [])
    assert text == "no special points"


def test_every_run_records_the_table_hashes(tmp_path, run_cli):
    """A simulate result names its tables by SHA-256 too, as continue does (the same 24 hashes)."""
    from f4bif.model import Aircraft
    from f4bif.runs.build import table_meta
    meta = table_meta(Aircraft.from_config(order=8))
    assert len(meta["table_sha256"]) == 24 and all(len(v) == 64 for v in meta["table_sha256"].values())
    case = tmp_path / "s.yaml"
    case.write_text("name: s\ncontrols: {delta_stab: -2}\nstart: {trim: {alpha_guess_deg: 8}}\n"
                    "simulate: {t_end: 0.5}\n")
    r = run_cli(["simulate", str(case), "--no-plots"], tmp_path)
    assert r.exit_code == 0, r.output
    stored = hdf5.read_results(tmp_path / "results" / "s.h5").meta["table_sha256"]
    assert (json.loads(stored) if isinstance(stored, str) else stored) == meta["table_sha256"]
