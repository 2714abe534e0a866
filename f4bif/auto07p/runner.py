"""Compile an AUTO-07p model (Fortran or C source) once and run it non-interactively, timing compile and runs apart."""

from __future__ import annotations

import os
import resource
import shutil
import subprocess
import tempfile
import time
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, Mapping

from f4bif.auto07p.constants import format_constants
from f4bif.auto07p.parser import AutoOutput, read_output

AUTO_DIR = Path(os.environ.get("AUTO_DIR", "/usr/lib/auto-07p"))
_LANG_SUFFIX = {"f90": ".f90", "c": ".c"}


class AutoNotFound(RuntimeError):
    """AUTO-07p (its library objects under AUTO_DIR/lib) or its compilers are not installed."""


class AutoRunError(RuntimeError):
    """An AUTO-07p run ended with a non-zero status or wrote no output."""


def auto_available() -> bool:
    """True when the `auto-07p` command, AUTO's library objects and gfortran are all installed."""
    return (shutil.which("auto-07p") is not None and shutil.which("gfortran") is not None
            and (AUTO_DIR / "lib").is_dir() and any((AUTO_DIR / "lib").glob("*.o")))


def _auto_objects() -> list[str]:
    objs = sorted(str(p) for p in (AUTO_DIR / "lib").glob("*.o"))
    if not objs:
        raise AutoNotFound(f"no AUTO-07p library objects in {AUTO_DIR / 'lib'} (install the Debian package auto-07p)")
    return objs


def _check(cmd: list[str], cwd: Path, what: str) -> None:
    proc = subprocess.run(cmd, cwd=cwd, capture_output=True, text=True)
    if proc.returncode != 0:
        raise AutoRunError(f"{what} failed ({' '.join(cmd[:3])} ...):\n{proc.stdout}\n{proc.stderr}")


@dataclass
class AutoRun:
    """One AUTO-07p run: the constants used, parsed b./s./d. output, wall time and AUTO's console output."""

    name: str
    constants: dict[str, Any]
    output: AutoOutput
    wall_time: float
    stdout: str
    files: dict[str, Path] = field(default_factory=dict)
    cpu_time: float = 0.0          # user + system CPU seconds of the AUTO-07p process

    @property
    def special_points(self):
        return self.output.special_points()


class AutoSession:
    """A temporary directory holding one compiled AUTO-07p model; `run` calls it with a constants dict.

    The model is compiled once (`compile_time`, seconds, gcc/gfortran plus link); every `run` is timed on
    its own (`AutoRun.wall_time`), so benchmarks can exclude the compile. Runs are named; a later run may
    restart from a labelled solution of an earlier one (`restart=(run_name, label)`), as AUTO's `IRS`.
    """

    def __init__(self, name: str, source: str, language: str = "f90", workdir: str | Path | None = None,
                 keep: bool = False, cflags: tuple[str, ...] = ("-O2",)):
        if language not in _LANG_SUFFIX:
            raise ValueError(f"language {language!r} must be one of {sorted(_LANG_SUFFIX)}")
        if not name.isidentifier():
            raise ValueError(f"model name {name!r} must be a plain identifier (used for file names)")
        if not auto_available():
            raise AutoNotFound("AUTO-07p is not installed: need `auto-07p`, gfortran and "
                               f"{AUTO_DIR}/lib/*.o (Debian: apt-get install auto-07p gfortran)")
        self.name = name
        self.language = language
        self._tmp = None
        if workdir is None:
            self._tmp = tempfile.TemporaryDirectory(prefix=f"f4bif-auto-{name}-")
            self.dir = Path(self._tmp.name)
        else:
            self.dir = Path(workdir)
            self.dir.mkdir(parents=True, exist_ok=True)
        self.keep = keep
        self.runs: dict[str, AutoRun] = {}
        src = self.dir / f"{name}{_LANG_SUFFIX[language]}"
        src.write_text(source)
        t0 = time.perf_counter()
        obj = f"{name}.o"
        if language == "f90":
            _check(["gfortran", *cflags, "-std=legacy", "-fopenmp", "-c", src.name, "-o", obj], self.dir, "gfortran")
            _check(["gfortran", "-fopenmp", obj, "-o", f"{name}.exe", *_auto_objects()], self.dir, "link")
        else:
            _check(["gcc", *cflags, "-fPIC", f"-I{AUTO_DIR / 'include'}", "-c", src.name, "-o", obj], self.dir, "gcc")
            _check(["gfortran", "-fopenmp", obj, "-o", f"{name}.exe", *_auto_objects(),
                    f"-L{AUTO_DIR / 'lib'}", "-lauto_c", "-lm"], self.dir, "link")
        self.compile_time = time.perf_counter() - t0
        self.exe = self.dir / f"{name}.exe"

    def run(self, constants: Mapping[str, Any], run_name: str | None = None,
            restart: tuple[str, int | str] | None = None, timeout: float = 300.0) -> AutoRun:
        """Run AUTO-07p with `constants` (AUTO's names: NDIM, IPS, ICP, ...); returns the parsed output.

        `restart=(earlier_run_name, label)` restarts from that run's solution with label `label` (an int
        LAB, or a type such as 'HB' meaning the first of that type); it sets IRS accordingly.
        """
        const = dict(constants)
        run_name = run_name or f"r{len(self.runs) + 1}"
        if not run_name.isidentifier():
            raise ValueError(f"run name {run_name!r} must be a plain identifier")
        stdin = ""
        if restart is not None:
            prev_name, label = restart
            if prev_name not in self.runs:
                raise KeyError(f"restart run {prev_name!r} not found; have {sorted(self.runs)}")
            prev = self.runs[prev_name]
            if isinstance(label, str):
                hits = [s for s in prev.output.solutions if s.type == label]
                if not hits:
                    raise KeyError(f"run {prev_name!r} has no solution of type {label!r}")
                label = hits[0].label
            const["IRS"] = int(label)
            stdin = f"s='{prev_name}'\n"
        const.setdefault("IRS", 0)
        text = stdin + format_constants(const)
        (self.dir / f"c.{run_name}").write_text(text)
        for f in ("fort.7", "fort.8", "fort.9"):
            (self.dir / f).unlink(missing_ok=True)
        env = dict(os.environ, OMP_NUM_THREADS="1")
        ru0 = resource.getrusage(resource.RUSAGE_CHILDREN)
        t0 = time.perf_counter()
        try:
            proc = subprocess.run([str(self.exe)], input=text, cwd=self.dir, capture_output=True, text=True,
                                  env=env, timeout=timeout)
        except subprocess.TimeoutExpired as err:
            raise AutoRunError(f"AUTO-07p run {run_name!r} of {self.name!r} exceeded {timeout} s") from err
        wall = time.perf_counter() - t0
        ru1 = resource.getrusage(resource.RUSAGE_CHILDREN)
        cpu = (ru1.ru_utime - ru0.ru_utime) + (ru1.ru_stime - ru0.ru_stime)
        if proc.returncode != 0 or not (self.dir / "fort.7").exists():
            raise AutoRunError(f"AUTO-07p run {run_name!r} of {self.name!r} failed (status {proc.returncode}):\n"
                               f"{proc.stdout[-3000:]}\n{proc.stderr[-3000:]}")
        files = {}
        for src, pre in (("fort.7", "b"), ("fort.8", "s"), ("fort.9", "d")):
            dst = self.dir / f"{pre}.{run_name}"
            if (self.dir / src).exists():
                shutil.move(self.dir / src, dst)
                files[pre] = dst
        out = read_output(files["b"], files.get("s"), files.get("d"))
        result = AutoRun(run_name, const, out, wall, proc.stdout, files, cpu)
        self.runs[run_name] = result
        return result

    def close(self) -> None:
        if self._tmp is not None and not self.keep:
            self._tmp.cleanup()
            self._tmp = None

    def __enter__(self) -> "AutoSession":
        return self

    def __exit__(self, *exc) -> None:
        self.close()
