"""The errors of bad input: `CaseError` (a case file, a command-line value) and `DataError` (bad data met
below the case layer). Both carry the file, the key path and the offending value.

Also the engines' input errors the command line catches (`OutOfTableRange`, `TrimError`,
`StartPointError`), defined here so that catching them loads none of the engines; their own modules
(`model.interp`, `model.trim`, `continuation.equilibria`) re-export them."""

from __future__ import annotations

import numpy as np

from f4bif.units import display_unit, to_display


_REPR_MAX = 200      # characters of an offending value quoted in a message


def _short_repr(value: object) -> str:
    """`repr(value)`, cut to `_REPR_MAX` characters (a hostile input can be megabytes long); a huge
    container is not even rendered in full."""
    if isinstance(value, (list, tuple, dict, set)) and len(value) > 50:
        return f"<{type(value).__name__} of {len(value)} items>"
    if isinstance(value, (str, bytes)) and len(value) > _REPR_MAX:
        return repr(value[:_REPR_MAX - 20]) + f"... ({len(value)} characters)"
    r = repr(value)
    return r if len(r) <= _REPR_MAX else r[:_REPR_MAX - 3] + "..."


class _Located:
    """The file, key and value an input error names, and the one line that says it."""

    def _locate(self, message: str, file: str | None, key: str | None, value: object, has_value: bool) -> str:
        self.file = file
        self.key = key
        self.value = value
        self.has_value = has_value or value is not None
        self.message = message
        return self.message_line

    @property
    def message_line(self) -> str:
        """The one line the CLI prints: ``file: `key`: message (got value)``."""
        where = []
        if self.file:
            where.append(str(self.file))
        if self.key:
            where.append(f"`{self.key}`")
        head = ": ".join(where)
        val = f" (got {_short_repr(self.value)})" if self.has_value else ""
        return f"{head}: {self.message}{val}" if head else f"{self.message}{val}"


class CaseError(_Located, Exception):
    """Bad input (case file, table file, result file, command-line value).

    The CLI prints `str(err)` and exits with status 2, without a traceback and without writing anything.
    """

    def __init__(self, message: str, *, file: str | None = None, key: str | None = None,
                 value: object = None, has_value: bool = False):
        super().__init__(self._locate(message, file, key, value, has_value))

    @classmethod
    def wrap(cls, err: "DataError", *, file: str | None = None, prefix: str | None = None) -> "CaseError":
        """A `CaseError` for a `DataError` met while running a case: the error's own file wins (a table
        file, say); otherwise `file` (the case file) and the key under `prefix` (e.g. ``model``)."""
        key = err.key
        if prefix and not err.file:
            key = f"{prefix}.{key}" if key else prefix
        return cls(err.message, file=err.file or file, key=key, value=err.value, has_value=err.has_value)


class DataError(_Located, ValueError):
    """Bad data met below the case layer: a table or aircraft file, a model setting, a result file.

    Raised by the model, the engines, io readers and plots, which know nothing of case files. It names
    what it can (`file`, a `key` relative to its own data, e.g. ``sas.washout_tau``, and the `value`);
    the run layer turns it into a `CaseError` with the case file and the full key (`CaseError.wrap`).
    """

    def __init__(self, message: str, *, file: str | None = None, key: str | None = None,
                 value: object = None, has_value: bool = False):
        super().__init__(self._locate(message, file, key, value, has_value))


class OutOfTableRange(ValueError):
    """A table was asked for a value outside its breakpoints (internal units in the attributes)."""

    def __init__(self, variable: str, value: float, lo: float, hi: float):
        self.variable = variable
        self.value = float(np.real(value))
        self.lo = float(lo)
        self.hi = float(hi)
        unit = display_unit(variable)
        v, a, b = (to_display(variable, z) for z in (self.value, self.lo, self.hi))
        sp = f" {unit}" if unit else ""
        super().__init__(f"{variable} = {v:.6g}{sp} is outside the table range [{a:.6g}, {b:.6g}]{sp}")


class TrimError(RuntimeError):
    """Newton did not find an equilibrium; the message says how far it got.

    `residual` (max|f| where Newton stopped, None when the start was outside the tables) and `z` (the
    unknowns there) let a caller that tries several starts compare them."""

    def __init__(self, message: str, residual: float | None = None, z=None):
        super().__init__(message)
        self.residual = residual
        self.z = None if z is None else np.array(z, dtype=float)


class StartPointError(ValueError):
    """The start guess of a branch could not be corrected onto an equilibrium."""


class Terminated(KeyboardInterrupt):
    """SIGTERM, raised like Ctrl-C (the command line's handler raises it) so that every cleanup runs."""


def stop_words(err: BaseException) -> str:
    """How a run was stopped, for an incomplete result's `incomplete_reason`: "interrupted by Ctrl-C"
    or "terminated (SIGTERM)"."""
    return "terminated (SIGTERM)" if isinstance(err, Terminated) else "interrupted by Ctrl-C"
