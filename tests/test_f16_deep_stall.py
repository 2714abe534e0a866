"""The deep-stall pitching-moment increment of the F-16 high-fidelity definition: a switched slot (parameter
`deep_stall`, off by default, table `delta_Cm_ds` optional) for a user-supplied table; the package ships none."""

from __future__ import annotations

import shutil

import numpy as np
import pytest

from f4bif.aircraft import FlightModel, load
from f4bif.errors import DataError

D = np.pi / 180
TABLE = """# a small made-up deep-stall increment for the test
alpha_deg,delta_h_deg,dCm_ds
0,-25,0.0
0,25,0.0
30,-25,0.01
30,25,-0.02
60,-25,0.05
60,25,-0.04
90,-25,0.02
90,25,0.03
"""


def _x(alpha, V=150.0):
    return [V, alpha, 0.02, 0.0, alpha, 0.0, 0.1, 0.05, -0.1, 0.0, 0.0, 3000.0]


def test_off_by_default_and_no_table_shipped():
    d = load("f16-hifi")
    assert d.parameters["deep_stall"] == 0
    assert "delta_Cm_ds" not in d.tables and "delta_Cm_ds" in d.switches
    m = FlightModel(d)
    c = m.controls({"thrust": 5000 * 4.4482216152605, "delta_h": -5 * D})
    m.rhs(_x(20 * D), c)
    with pytest.raises(DataError, match="delta_Cm_ds.csv.*switched on by deep_stall"):
        m.rhs(_x(20 * D), c, m.params({"deep_stall": 1}))


def test_switching_on_adds_exactly_the_table(tmp_path):
    src = load("f16-hifi").path
    dst = tmp_path / "f16-hifi-ds"
    shutil.copytree(src, dst)
    (dst / "delta_Cm_ds.csv").write_text(TABLE, encoding="utf-8")
    m = FlightModel(load(str(dst)))
    t = m.d.tables["delta_Cm_ds"]
    c = m.controls({"thrust": 5000 * 4.4482216152605})
    for alpha_deg, dh_deg in ((10.0, -5.0), (30.0, 25.0), (47.3, 3.0), (60.0, -25.0), (75.0, 12.5)):
        c["delta_h"] = dh_deg * D
        off = m.params({"deep_stall": 0})
        on = m.params({"deep_stall": 1})
        env_off = m.environment(_x(alpha_deg * D), c, off)
        env_on = m.environment(_x(alpha_deg * D), c, on)
        c_off, c_on = m.coefficients(env_off), m.coefficients(env_on)
        expected = t(alpha_deg * D, dh_deg * D)
        assert abs((c_on["Cm"] - c_off["Cm"]) - expected) <= 1e-15
        for k in ("CX", "CY", "CZ", "Cl", "Cn"):
            assert c_on[k] == c_off[k]
    # at a grid node the increment is the CSV value; bilinear in between
    assert t(30 * D, 25 * D) == pytest.approx(-0.02, abs=1e-16)
    assert t(45 * D, 0.0) == pytest.approx(0.25 * (0.01 - 0.02 + 0.05 - 0.04), abs=1e-16)
    # the shipped definition (switch off) is unchanged by the copy's extra file
    m0 = FlightModel(load("f16-hifi"))
    x = _x(30 * D)
    assert np.array_equal(m0.rhs(x, c), m.rhs(x, c))
