"""Shared pytest fixtures: a temporary case directory and a writer for case files."""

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
