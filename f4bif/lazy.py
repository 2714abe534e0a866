"""Package namespaces whose names are imported from their modules on first use (`lazy_names`), so that
importing one module of a package does not load the package's whole engine."""

from __future__ import annotations

import importlib
from typing import Callable


def lazy_names(package: str, exports: dict[str, str], namespace: dict) -> tuple[Callable, Callable]:
    """`(__getattr__, __dir__)` for a package's `__init__`: `exports` maps a name to the module of the
    package that defines it; a name asked for is imported, cached in `namespace` and returned."""

    def __getattr__(name: str):
        module = exports.get(name)
        if module is None:
            raise AttributeError(f"module {package!r} has no attribute {name!r}")
        value = getattr(importlib.import_module(f"{package}.{module}"), name)
        namespace[name] = value
        return value

    def __dir__() -> list[str]:
        return sorted(set(namespace) | set(exports))

    return __getattr__, __dir__
