"""`CaseError`: the one error type for bad input, carrying the file, the key path and the offending value."""

from __future__ import annotations


class CaseError(Exception):
    """Bad input (case file, table file, result file, command-line value).

    The CLI prints `str(err)` and exits with status 2, without a traceback and without writing anything.
    """

    def __init__(self, message: str, *, file: str | None = None, key: str | None = None,
                 value: object = None, has_value: bool = False):
        self.file = file
        self.key = key
        self.value = value
        self.has_value = has_value or value is not None
        self.message = message
        super().__init__(self._format())

    def _format(self) -> str:
        where = []
        if self.file:
            where.append(str(self.file))
        if self.key:
            where.append(f"`{self.key}`")
        head = ": ".join(where)
        val = f" (got {self.value!r})" if self.has_value else ""
        return f"{head}: {self.message}{val}" if head else f"{self.message}{val}"
