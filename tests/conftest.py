"""Shared pytest fixtures: a writer for case files, the CLI runner, a stand-in for the aircraft builder, the
synthetic aerodynamic tables and random control vectors."""

from __future__ import annotations

import os
import textwrap

import pytest

os.environ.setdefault("MPLBACKEND", "Agg")


@pytest.fixture
def write_case(tmp_path):
    """write_case(text, name='case.yaml') -> path of a dedented YAML file in a fresh directory."""

    def _write(text: str, name: str = "case.yaml"):
        p = tmp_path / name
        p.write_text(textwrap.dedent(text))
        return p

    return _write


@pytest.fixture
def run_cli():
    """run_cli(args, cwd) -> click Result of `f4bif ARGS` run in directory cwd (exceptions propagate)."""
    from click.testing import CliRunner

    from f4bif.cli import main

    def _run(args, cwd):
        old = os.getcwd()
        os.chdir(cwd)
        try:
            return CliRunner().invoke(main, args, catch_exceptions=False)
        finally:
            os.chdir(old)

    return _run


@pytest.fixture
def use_aircraft(monkeypatch):
    """use_aircraft(make): the run layer builds its aircraft with make() instead of from the case file."""
    from f4bif.runs import build

    def _use(make):
        monkeypatch.setattr(build, "build_aircraft", lambda case: make())

    return _use


@pytest.fixture(scope="module")
def tables(tmp_path_factory):
    """A directory of synthetic aerodynamic tables (`support/synthetic.py`), written once per test module."""
    from support.synthetic import write_synthetic_tables
    return write_synthetic_tables(tmp_path_factory.mktemp("syn"))


@pytest.fixture
def random_controls():
    """random_controls(rng, n) -> (n, 5) control vectors uniform within the travel limits (internal units)."""
    import math

    import numpy as np
    deg = math.pi / 180

    def _random(rng, n):
        lo = np.array([-21 * deg, -0.3, -0.3, 20000.0, -22 * deg])
        hi = np.array([9 * deg, 0.3, 0.3, 80000.0, 22 * deg])
        return rng.uniform(lo, hi, (n, 5))

    return _random
