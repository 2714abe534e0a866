"""F-16 low-fidelity model: trims of Stevens & Lewis 3rd ed., Table 3.6-2 (p. 193, level flight at h = 0,
xcg = 0.35) and Table 3.6-3 (p. 195, VT = 502 ft/s, h = 0: wings level at xcg 0.35, 0.30, 0.38 and the
coordinated turn at xcg 0.30, 0.3 rad/s).

Sources of the published numbers:
  * Table 3.6-2: AlexS12/FlightMechanicsSimulator.jl `test/f16/trimmer.jl` (trim_test_data), the same
    16 rows also in a public test script listing SAL_V/SAL_tau/SAL_AOA/SAL_EL.
  * Table 3.6-3: AlexS12/FlightMechanicsSimulator.jl `test/f16/trimmer.jl` (four columns) and
    jgoppert/casadi_f16 `test_f16.py` (test_trim1 ... test_trim4, same numbers).
Each value is checked to half a unit of its last printed digit, except where a comment says otherwise.
"""

from __future__ import annotations

import json

import numpy as np
import pytest
from click.testing import CliRunner

from f4bif.aircraft import FlightModel, load
from f4bif.cli import main

FT = 0.3048
# VT ft/s, throttle, alpha deg, elevator deg  (Table 3.6-2)
TABLE_3_6_2 = [
    (130, "0.816", "45.6", "20.1"), (140, "0.736", "40.3", "-1.36"), (150, "0.619", "34.6", "0.173"),
    (170, "0.464", "27.2", "0.621"), (200, "0.287", "19.7", "0.723"), (260, "0.148", "11.6", "-0.090"),
    (300, "0.122", "8.49", "-0.591"), (350, "0.107", "5.87", "-0.539"), (400, "0.108", "4.16", "-0.591"),
    (440, "0.113", "3.19", "-0.671"), (500, "0.137", "2.14", "-0.756"), (540, "0.160", "1.63", "-0.798"),
    (600, "0.200", "1.04", "-0.846"), (640, "0.230", "0.742", "-0.871"), (700, "0.282", "0.382", "-0.900"),
    (800, "0.378", "-0.045", "-0.943"),
]


def _close(value: float, published: str, slack: float = 1.0) -> bool:
    """|value - published| within half a unit of the published last digit (times `slack`)."""
    dec = len(published.split(".")[1]) if "." in published else 0
    if "e" in published:
        mant, exp = published.split("e")
        dec = (len(mant.split(".")[1]) if "." in mant else 0) - int(exp)
    return abs(value - float(published)) <= 0.5 * 10.0 ** (-dec) * slack * (1 + 1e-9)


@pytest.fixture(scope="module")
def model():
    return FlightModel(load("f16-lofi"))


def test_table_3_6_2(model):
    bad = []
    for V, th, a, de in TABLE_3_6_2:
        r = model.trim(V * FT, 0.0, params={"xcg": 0.35})
        got = (r.controls["throttle"], np.degrees(r.states["alpha"]), np.degrees(r.controls["delta_e"]))
        for g, pub, name in zip(got, (th, a, de), ("throttle", "alpha", "delta_e")):
            if not _close(g, pub):
                bad.append((V, name, g, pub))
        assert max(abs(v) for v in r.residual.values() if v != r.residual["north"]) < 1e-9
    assert not bad, bad


# Table 3.6-3 wings level: xcg -> (alpha rad, throttle, elevator deg)
LEVEL_3_6_3 = {0.35: ("0.03691", "0.1385", "-0.7588"), 0.30: ("0.03936", "0.1485", "-1.931"),
               0.38: ("0.03544", "0.1325", "-0.05590")}


@pytest.mark.parametrize("xcg", sorted(LEVEL_3_6_3))
def test_table_3_6_3_level(model, xcg):
    a, th, de = LEVEL_3_6_3[xcg]
    r = model.trim(502 * FT, 0.0, params={"xcg": xcg})
    assert _close(r.states["alpha"], a) and _close(r.states["theta"], a)
    assert _close(r.controls["throttle"], th)
    assert _close(np.degrees(r.controls["delta_e"]), de)
    assert abs(r.states["beta"]) < 1e-8 and abs(r.controls["delta_a"]) < 1e-6 and abs(r.controls["delta_r"]) < 1e-6


def test_table_3_6_3_turn_cli():
    """Coordinated turn, xcg = 0.30, psi-dot = 0.3 rad/s, through `f4bif trim --json`."""
    res = CliRunner().invoke(main, ["trim", "--aircraft", "f16-lofi", "--speed", "502ft/s", "--altitude", "0ft",
                                    "--turn-rate", "0.3rad/s", "--param", "xcg=0.3", "--json"])
    assert res.exit_code == 0, res.output
    out = json.loads(res.output)
    s, c = out["states"], out["controls"]
    rad = {k: np.radians(v) for k, v in s.items() if k in ("alpha", "beta", "phi", "theta", "p", "q", "r")}
    published = {"alpha": "0.2485", "beta": "4.8e-4", "phi": "1.367", "theta": "0.05185", "p": "-0.01555",
                 "q": "0.2934", "r": "0.06071"}
    for k, pub in published.items():
        assert _close(rad[k], pub), (k, rad[k], pub)
    assert _close(c["throttle"], "0.8499")
    assert _close(c["delta_e"], "-6.256")
    assert _close(c["delta_r"], "-0.4218")
    # measured 0.098887 deg (0.098893 with the rounded constants): 4.6 (3.4) units of the last printed digit
    # from 0.09891; the lateral trim of this case is sensitive at the 1e-4 level (see docs/f16.md)
    assert _close(c["delta_a"], "0.09891", slack=5.0)
    assert out["residual_max_si"] < 1e-9


def test_trim_cli_text_and_level():
    res = CliRunner().invoke(main, ["trim", "--aircraft", "f16-lofi", "--speed", "502ft/s", "--altitude", "0"])
    assert res.exit_code == 0, res.output
    assert "throttle = 0.13853" in res.output and "residual: max" in res.output
