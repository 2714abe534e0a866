"""`f4bif.files.atomic_path`: a write that fails halfway leaves the old file byte for byte and no temporary."""

import os

import numpy as np
import pytest

from f4bif import files
from f4bif.io.schedule_files import read_schedule, write_schedule
from f4bif.tailoring.schedule import Schedule

DEG = np.pi / 180


def test_atomic_path_replaces_on_success_and_keeps_old_file_on_error(tmp_path):
    p = tmp_path / "sub" / "a.txt"
    assert files.write_text(p, "old\n") == str(p)
    with pytest.raises(KeyboardInterrupt), files.atomic_path(p) as tmp:
        with open(tmp, "w") as fh:
            fh.write("half")
        raise KeyboardInterrupt
    assert p.read_text() == "old\n"
    assert os.listdir(p.parent) == ["a.txt"]
    with files.atomic_path(p, suffix=".png") as tmp, open(tmp, "w") as fh:
        assert tmp.endswith(".png") and os.path.dirname(tmp) == str(p.parent)
        fh.write("new")
    assert p.read_text() == "new" and os.listdir(p.parent) == ["a.txt"]


def _schedule(top=18.0):
    return Schedule("delta_tv", "alpha", np.linspace(18.6, 41, 6) * DEG, np.linspace(0, top, 6) * DEG)


@pytest.mark.parametrize("name", ["s.csv", "s.h5"])
def test_broken_schedule_write_keeps_old_file(tmp_path, monkeypatch, name):
    p = tmp_path / name
    write_schedule(_schedule(), p)
    before = p.read_bytes()

    def boom(fd):
        raise OSError("disk full")

    monkeypatch.setattr(files.os, "fsync", boom)          # the new content is written, not yet renamed
    with pytest.raises(OSError, match="disk full"):
        write_schedule(_schedule(top=10.0), p)
    assert p.read_bytes() == before and os.listdir(tmp_path) == [name]
    monkeypatch.undo()
    assert read_schedule(p).values[-1] == pytest.approx(18 * DEG, rel=1e-14)


def test_hdf5_schedule_group_added_to_an_existing_file(tmp_path):
    p = tmp_path / "r.h5"
    write_schedule(_schedule(), p, group="a")
    write_schedule(_schedule(top=10.0), p, group="b")
    assert read_schedule(p, group="a").values[-1] == pytest.approx(18 * DEG, rel=1e-14)
    assert read_schedule(p, group="b").values[-1] == pytest.approx(10 * DEG, rel=1e-14)
    with pytest.raises(ValueError, match="no group 'schedule'"):
        read_schedule(p)
