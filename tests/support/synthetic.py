"""A small smooth synthetic table set in the f4bif format, for the tests (not an aircraft's data)."""

from __future__ import annotations

from pathlib import Path

import numpy as np

from f4bif.model.tables import COEFFICIENTS, write_table


def _curves(a: np.ndarray, b: np.ndarray) -> dict:
    s, c = np.sin(a), np.cos(a)
    return {
        "CL_0": 0.1 * c + 1.5 * np.sin(2 * a), "CL_de": 0.4 * c, "CL_q": 3.0 * c,
        "CD_0": 0.03 + 1.6 * s ** 2, "CD_de": 0.05 * s,
        "CY_beta": -0.6 * c - 0.1, "CY_da": 0.01 + 0 * a, "CY_dr": 0.1 * c, "CY_p": 0.1 * s, "CY_r": 0.5 * c,
        "Cl_beta": (-0.08 - 0.05 * s)[:, None] * (1.0 - 0.5 * b[None, :] ** 2) + 0.2 * s[:, None] * b[None, :] ** 2,
        "Cl_da": 0.04 * c ** 2, "Cl_dr": 0.01 * c, "Cl_p": -0.3 + 0.1 * s, "Cl_r": 0.05 + 0.2 * s,
        "Cm_0": -0.02 - 0.3 * s, "Cm_de": -0.5 * c - 0.1, "Cm_q": -4.0 - 2.0 * s ** 2, "Cm_adot": -1.0 * c,
        "Cn_beta": 0.12 * c - 0.02 * s, "Cn_da": -0.01 * s, "Cn_dr": -0.07 * c, "Cn_p": -0.03 - 0.05 * s,
        "Cn_r": -0.3 + 0.05 * s,
    }


def write_synthetic_tables(directory, alpha_step_deg: float = 5.0, beta_step_deg: float = 10.0) -> Path:
    """Write the 24 `<NAME>.csv` of a smooth synthetic set (alpha -90...110 deg, beta -30...30 deg)."""
    root = Path(directory)
    root.mkdir(parents=True, exist_ok=True)
    alpha_deg = np.arange(-90.0, 110.0 + 1e-9, alpha_step_deg)
    beta_deg = np.arange(-30.0, 30.0 + 1e-9, beta_step_deg)
    curves = _curves(np.radians(alpha_deg), np.radians(beta_deg))
    for name in COEFFICIENTS:
        units = "1" if name in ("CL_0", "CD_0", "Cm_0") else "1/rad"
        write_table(root / f"{name}.csv", name, alpha_deg, curves[name], units=units,
                    provenance="synthetic smooth test set (tests/support/synthetic.py)",
                    beta_deg=beta_deg if name == "Cl_beta" else None)
    return root
