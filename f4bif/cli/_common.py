"""Shared CLI plumbing: bad input -> one line on stderr and exit status 2, I/O failures -> one line and
exit status 3, Ctrl-C and SIGTERM -> a clean stop; the output options; progress bars on stderr.

Exit statuses (README, "Exit status"): 0 done as asked; 1 a simulation that failed numerically; 2 bad
input (case, table, result file, command-line value, output path); 3 an I/O failure while writing (disk
full, file-size limit, output locked by another run); 4 finished early on a numerical stop, the partial
result written; 130 interrupted (Ctrl-C); 143 terminated (SIGTERM).
"""

from __future__ import annotations

import errno
import functools
import gc
import logging
import signal
import sys
import threading
from typing import Callable

import click

from f4bif.errors import Terminated
from f4bif.runs.common import INPUT_ERRORS, numerical_stop

log = logging.getLogger("f4bif")
EXIT_BAD_INPUT = 2
EXIT_IO = 3
EXIT_NUMERICAL_STOP = 4
EXIT_INTERRUPTED = 130
EXIT_TERMINATED = 143


def _on_sigterm(signum, frame):
    raise Terminated()


def _io_message(err: OSError) -> str:
    """One line for an OS error while writing: what failed and where."""
    what = err.strerror or str(err)
    if err.errno == errno.EFBIG:
        what = "file too large (file-size limit reached)"
    where = err.filename or ""
    if not where:
        return " ".join(str(err).split())
    return f"{where}: {what}"


def input_errors() -> tuple[type[BaseException], ...]:
    """The exception types that mean bad input (exit status 2, one line, no traceback)."""
    return INPUT_ERRORS


def handle_errors(fn: Callable) -> Callable:
    """Decorator for commands: CaseError, OutOfTableRange, TrimError, StartPointError -> 'error: ...' on
    stderr and exit status 2, without a traceback (the traceback is logged at debug level, -vv)."""

    @functools.wraps(fn)
    def wrapper(*args, **kwargs):
        old = None
        if threading.current_thread() is threading.main_thread():
            old = signal.signal(signal.SIGTERM, _on_sigterm)
        code = 0
        try:
            return fn(*args, **kwargs)
        except input_errors() as err:
            log.debug("input error", exc_info=True)
            msg = " ".join(str(err).split("\n"))
            click.echo(f"error: {msg}", err=True)
            code = EXIT_BAD_INPUT
        except KeyboardInterrupt as err:
            # `kept`: what the run layer wrote before it let the interrupt through (an incomplete result)
            what = "terminated" if isinstance(err, Terminated) else "interrupted"
            click.echo(f"{what}: {getattr(err, 'kept', None) or 'no result file was changed'}", err=True)
            code = EXIT_TERMINATED if isinstance(err, Terminated) else EXIT_INTERRUPTED
        except OSError as err:
            log.debug("I/O error", exc_info=True)
            click.echo(f"error: {_io_message(err)}", err=True)
            code = EXIT_IO
        finally:
            if old is not None:
                signal.signal(signal.SIGTERM, old)
        # Out of the except blocks: the exception, its traceback and every object its frames held
        # (open h5py files among them) are gone before the interpreter shuts down.
        gc.collect()
        sys.exit(code)

    return wrapper


def output_options(fn: Callable) -> Callable:
    """--output-dir and --allow-outside for the commands that write results."""
    fn = click.option("--allow-outside", is_flag=True,
                      help="Let the case file write outside the working directory and its own folder.")(fn)
    fn = click.option("--output-dir", type=click.Path(file_okay=False), default=None,
                      help="Write every output of the case into this directory (overrides output.dir).")(fn)
    return fn


def numerical_exit(reasons) -> None:
    """Exit status 4 (after the result is written) when a stop reason is a numerical failure."""
    bad = [r for r in reasons if numerical_stop(r)]
    if bad:
        click.echo(f"warning: finished early on a numerical stop ({bad[0]}); the partial result was written",
                   err=True)
        sys.exit(EXIT_NUMERICAL_STOP)


def quiet(ctx: click.Context | None = None) -> bool:
    ctx = ctx or click.get_current_context(silent=True)
    while ctx is not None:
        if isinstance(ctx.obj, dict) and "quiet" in ctx.obj:
            return bool(ctx.obj["quiet"])
        ctx = ctx.parent
    return False


class Progress:
    """Progress on stderr: a tqdm bar over the named stages of a run (cleared at the end) and, for the
    stages the engines report step by step (continuation steps, orbits, simulated seconds), one bar each
    that stays on screen with its final count. Silent with --quiet or when stderr is not a terminal;
    `file` (default sys.stderr) is where the bars go."""

    def __init__(self, stages: int, desc: str = "", enabled: bool | None = None, file=None):
        self._file = file if file is not None else sys.stderr
        on = (not quiet()) and self._file.isatty() if enabled is None else enabled
        self._bar = None
        self._on = bool(on)
        if on:
            from tqdm import tqdm  # deferred: the progress bar only under a terminal
            self._bar = tqdm(total=stages, desc=desc, file=self._file, leave=False, unit="stage")
        self._started = False
        self._step_bar = None

    def __call__(self, stage: str) -> None:
        log.info("%s", stage)
        self._end_steps()
        if self._bar is not None:
            if self._started:
                self._bar.update(1)
            self._started = True
            self._bar.set_postfix_str(stage)

    def steps(self, stage: str, unit: str = "step") -> Callable[[float, float], None] | None:
        """The per-step callback `(done, total)` for `stage` (see `f4bif.runs.common.step_progress`):
        a bar of its own, left on screen with the final count; None when the bars are off."""
        if not self._on:
            return None
        self._end_steps()
        from tqdm import tqdm  # deferred: the progress bar only under a terminal
        bar = tqdm(total=None, desc=f"  {stage}", file=self._file, leave=True, unit=unit,
                   bar_format="{desc}: {n_fmt}/{total_fmt} " + unit + " [{elapsed}]")
        self._step_bar = bar
        whole = unit != "s"

        def tell(done: float, total: float) -> None:
            if bar.total != total:
                bar.total = int(total) if whole else round(float(total), 1)
            bar.n = int(done) if whole else round(float(done), 1)
            bar.refresh() if bar.n >= (bar.total or 0) else bar.update(0)
        return tell

    def _end_steps(self) -> None:
        if self._step_bar is not None:
            self._step_bar.refresh()
            self._step_bar.close()
            self._step_bar = None

    def close(self) -> None:
        self._end_steps()
        if self._bar is not None:
            self._bar.update(self._bar.total - self._bar.n)
            self._bar.close()

    def __enter__(self):
        return self

    def __exit__(self, *exc) -> None:
        self._end_steps()
        if self._bar is not None:
            self._bar.close()
