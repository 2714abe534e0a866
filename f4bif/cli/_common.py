"""Shared CLI plumbing: bad input -> one line on stderr and exit status 2; progress bars on stderr."""

from __future__ import annotations

import functools
import logging
import sys
from typing import Callable

import click

from f4bif.errors import CaseError, DataError

log = logging.getLogger("f4bif")
EXIT_BAD_INPUT = 2
EXIT_INTERRUPTED = 130


def input_errors() -> tuple[type[BaseException], ...]:
    errs: list[type[BaseException]] = [CaseError, DataError]
    try:
        from f4bif.model import OutOfTableRange, TrimError
        errs += [OutOfTableRange, TrimError]
    except ImportError:  # the model package is not importable
        pass
    try:
        from f4bif.continuation.equilibria import StartPointError
        errs.append(StartPointError)
    except ImportError:
        pass
    return tuple(errs)


def handle_errors(fn: Callable) -> Callable:
    """Decorator for commands: CaseError, DataError, OutOfTableRange, TrimError, StartPointError ->
    'error: ...' on stderr and exit status 2, without a traceback (the traceback is logged at debug
    level, -vv)."""

    @functools.wraps(fn)
    def wrapper(*args, **kwargs):
        try:
            return fn(*args, **kwargs)
        except input_errors() as err:
            log.debug("input error", exc_info=True)
            msg = " ".join(str(err).split("\n"))
            click.echo(f"error: {msg}", err=True)
            sys.exit(EXIT_BAD_INPUT)
        except KeyboardInterrupt:
            click.echo("interrupted: no result file was changed", err=True)
            sys.exit(EXIT_INTERRUPTED)

    return wrapper


def quiet(ctx: click.Context | None = None) -> bool:
    ctx = ctx or click.get_current_context(silent=True)
    while ctx is not None:
        if isinstance(ctx.obj, dict) and "quiet" in ctx.obj:
            return bool(ctx.obj["quiet"])
        ctx = ctx.parent
    return False


class Progress:
    """A tqdm bar over named stages on stderr; silent with --quiet or when stderr is not a terminal."""

    def __init__(self, stages: int, desc: str = "", enabled: bool | None = None):
        on = (not quiet()) and sys.stderr.isatty() if enabled is None else enabled
        self._bar = None
        if on:
            from tqdm import tqdm
            self._bar = tqdm(total=stages, desc=desc, file=sys.stderr, leave=False, unit="stage")
        self._started = False

    def __call__(self, stage: str) -> None:
        log.info("%s", stage)
        if self._bar is not None:
            if self._started:
                self._bar.update(1)
            self._started = True
            self._bar.set_postfix_str(stage)

    def close(self) -> None:
        if self._bar is not None:
            self._bar.update(self._bar.total - self._bar.n)
            self._bar.close()

    def __enter__(self):
        return self

    def __exit__(self, *exc) -> None:
        if self._bar is not None:
            self._bar.close()
