"""The worked example of docs/basins.md runs as written: continue, basins and a sweep of Cn_beta."""

from __future__ import annotations

import pathlib
import re
import shlex

import h5py
import numpy as np

ROOT = pathlib.Path(__file__).resolve().parents[1]


def _example():
    text = (ROOT / "docs" / "basins.md").read_text()
    part = text.split("## Worked example", 1)[1].split("\n## ", 1)[0]
    files = {m.group(1): m.group(2) for m in re.finditer(r"```yaml\n# (\S+)\n(.*?)```", part, re.S)}
    (commands,) = re.findall(r"```sh\n(.*?)```", part, re.S)
    return files, [shlex.split(c) for c in commands.strip().splitlines()]


def test_basins_example_runs_as_written(tmp_path, run_cli):
    files, commands = _example()
    assert set(files) == {"trim.yaml", "basins.yaml"} and len(commands) == 3
    for name, body in files.items():
        (tmp_path / name).write_text(body)
    for cmd in commands:
        assert cmd[0] == "f4bif"
        r = run_cli(cmd[1:], tmp_path)
        assert r.exit_code == 0, (cmd, r.output)
    with h5py.File(tmp_path / "results" / "trim_basins.h5", "r") as f:
        names = [n.decode() if isinstance(n, bytes) else str(n) for n in f["basins/label_names"][()]]
        fractions = np.asarray(f["basins/fractions"][()], float)
    assert abs(fractions.sum() - 1.0) < 1e-12 and fractions[names.index("trim")] > 0.5
    assert (tmp_path / "results" / "trim_sweep.png").stat().st_size > 10_000
    assert "HB at -8.5" in r.output
