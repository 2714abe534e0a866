"""Output paths, resolved and checked before any computation.

A case file names where its results go (`output.h5`, `output.dir`, `name`, plot files, a schedule CSV);
a hostile or mistaken case must not make a run write outside where the user expects, nor compute for
minutes and then fail on a path. `check_outputs` resolves every path a command will write and checks it
before the run starts: not a directory, its folder creatable and writable, a plot suffix matplotlib
writes (.png, .pdf, .svg), not locked by another writer, and, for paths that come from the case file,
inside the working directory or the case file's folder (unless the user says otherwise with
`output_dir`, where everything goes, or `allow_outside`). A path given on the command line (`-o`) is the
user's own and may go anywhere.
"""

from __future__ import annotations

import os
from dataclasses import dataclass, field

from f4bif.errors import CaseError
from f4bif.files import lock_holder
from f4bif.io.case import Case
from f4bif.runs.common import plot_file

PLOT_SUFFIXES = (".png", ".pdf", ".svg")
RESULT_SUFFIXES = (".h5", ".hdf5")


@dataclass(frozen=True)
class Outputs:
    """The checked paths of a run: the HDF5 result (to pass as `output=`) and every other file."""

    h5: str
    csv: str | None = None                      # tailor: the schedule CSV (to pass as `schedule_csv=`)
    others: tuple[str, ...] = field(default_factory=tuple)


def _inside(path: str, roots: list[str]) -> bool:
    real = os.path.realpath(path)
    return any(real == r or real.startswith(r.rstrip(os.sep) + os.sep) for r in roots)


def _writable(path: str, key: str, case: Case, *, what: str) -> None:
    """`path` can be written atomically: not a directory, its nearest existing folder writable."""
    if os.path.isdir(path):
        raise CaseError(f"the {what} path is a directory", file=case.path, key=key, value=path)
    folder = os.path.dirname(os.path.abspath(path))
    probe = folder
    while not os.path.exists(probe):
        parent = os.path.dirname(probe)
        if parent == probe:
            break
        probe = parent
    if not os.path.isdir(probe):
        raise CaseError(f"cannot write the {what}: {probe} is not a directory", file=case.path, key=key,
                        value=path)
    if not os.access(probe, os.W_OK | os.X_OK):
        raise CaseError(f"cannot write the {what}: no write permission in {probe}", file=case.path, key=key,
                        value=path)
    if os.path.exists(path) and not os.path.isfile(path):
        raise CaseError(f"the {what} path is not a regular file", file=case.path, key=key, value=path)
    owner = lock_holder(path)
    if owner is not None:
        raise CaseError(f"is being written by another f4bif process (pid {owner})", file=path)


def check_outputs(case: Case, command: str, *, output: str | None = None, output_dir: str | None = None,
                  allow_outside: bool = False, plots: bool = True) -> Outputs:
    """Resolve and check every path `command` (continue, periodic, simulate, tailor; check: all of them)
    writes for `case`;
    raises `CaseError` naming the case key on the first bad one. Nothing is created."""
    roots = [os.path.realpath(os.getcwd())]
    if case.path:
        roots.append(os.path.realpath(os.path.dirname(os.path.abspath(case.path))))
    if output_dir is not None:
        if os.path.exists(output_dir) and not os.path.isdir(output_dir):
            raise CaseError("is not a directory", key="--output-dir", value=output_dir)
        roots = [os.path.realpath(output_dir)]
    guarded = not allow_outside

    def untrusted(path: str, key: str) -> None:
        if guarded and not _inside(path, roots):
            where = "the --output-dir" if output_dir is not None else \
                "the working directory or the case file's folder"
            raise CaseError(f"writes outside {where} ({os.path.realpath(path)}); pass --allow-outside "
                            "or --output-dir to allow it", file=case.path, key=key, value=path)

    if output is not None:
        h5 = output
    elif output_dir is not None:
        h5 = os.path.join(output_dir, os.path.basename(case.output_h5))
    else:
        h5 = case.output_h5
        key = "output.h5" if case.settings.get("output", {}).get("h5") else "output.dir"
        if not h5.lower().endswith(RESULT_SUFFIXES):
            raise CaseError(f"a result file must end with {' or '.join(RESULT_SUFFIXES)}", file=case.path,
                            key=key, value=h5)
        untrusted(h5, key)
    h5_key = "--output" if output is not None else "output.h5"
    _writable(h5, h5_key, case, what="result file")
    others: list[str] = []

    def plot(spec: dict, key: str, stem: str) -> None:
        path = plot_file(h5, spec, stem)
        if spec.get("file"):
            if os.path.splitext(path)[1].lower() not in PLOT_SUFFIXES:
                raise CaseError(f"a plot file must end with {', '.join(PLOT_SUFFIXES)}", file=case.path,
                                key=key, value=spec["file"])
            untrusted(path, key)
        _writable(path, key, case, what="plot file")
        others.append(path)

    if plots and command in ("continue", "check"):
        for i, p in enumerate(case.plots):
            plot(p, f"output.plots[{i}].file", f"{p['y']}_vs_{p['x']}")
    if plots and command in ("periodic", "check") and case.periodic is not None:
        for i, p in enumerate(case.periodic.portraits):
            plot(p, f"periodic.portraits[{i}].file", f"{p['y']}_vs_{p['x']}")
    csv = None
    if command in ("tailor", "check") and case.tailor is not None and case.tailor.schedule_csv:
        csv = case.tailor.schedule_csv
        if not csv.lower().endswith(".csv"):
            raise CaseError("must end with .csv", file=case.path, key="tailor.schedule_csv", value=csv)
        if output_dir is not None:
            csv = os.path.join(output_dir, os.path.basename(csv))
        untrusted(csv, "tailor.schedule_csv")
        _writable(csv, "tailor.schedule_csv", case, what="schedule file")
    return Outputs(h5, csv, tuple(others))


def check_paths(case: Case, paths: dict[str, str]) -> None:
    """Each of `paths` (key -> path; the key is what the error names) can be written: not a directory,
    its folder writable, not locked by another run. Checked before any computation."""
    for key, path in paths.items():
        _writable(path, key, case, what="output")
