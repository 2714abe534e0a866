"""docs/tutorial.md works as written: its case files are saved and its commands run, in order, in an empty
directory; each picture it names is written."""

import pathlib
import re

from click.testing import CliRunner

from f4bif.cli import main

ROOT = pathlib.Path(__file__).resolve().parents[1]
TEXT = (ROOT / "docs" / "tutorial.md").read_text()


def test_tutorial_commands_run_and_write_their_pictures(tmp_path, monkeypatch):
    files = re.findall(r"<!-- file: (\S+) -->\n```yaml\n(.*?)```", TEXT, re.S)
    commands = re.findall(r"^\$ f4bif (.+)$", TEXT, re.M)
    assert len(files) == 3 and len(commands) == 5
    monkeypatch.chdir(tmp_path)
    (tmp_path / "results").mkdir()
    for name, body in files:
        (tmp_path / name).parent.mkdir(exist_ok=True)
        (tmp_path / name).write_text(body)
    runner = CliRunner()
    for cmd in commands:
        r = runner.invoke(main, cmd.split())
        assert r.exit_code == 0, f"f4bif {cmd}:\n{r.output}"
        if cmd.startswith("continue"):
            assert "HB" in r.output and "p_min (delta_stab = -21 deg) reached" in r.output
    pictures = re.findall(r"`(results/[\w.]+\.png)`", TEXT)
    assert len(pictures) == 5
    for png in pictures:
        assert (tmp_path / png).stat().st_size > 1000, png
