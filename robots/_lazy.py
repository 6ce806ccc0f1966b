"""Lazy package exports (PEP 562), one implementation for every package's ``__init__``.

A package lists its public names with the submodule each lives in; ``lazy_exports`` gives the
module-level ``__getattr__`` and ``__dir__`` that import a name's submodule on its first use and
keep the name in the package's namespace afterwards (so later lookups cost nothing). It lives in
``robots``, the lowest layer, so that ``planners`` and ``problems`` can use it without pointing
upwards.
"""

from __future__ import annotations

import importlib
from collections.abc import Callable


def lazy_exports(package: str, exports: dict[str, str],
                 namespace: dict[str, object]) -> tuple[Callable[[str], object], Callable[[], list[str]]]:
    """``(__getattr__, __dir__)`` for ``package`` (its ``__name__``): ``exports`` maps each public
    name to its submodule, relative to the package; ``namespace`` is the package's ``globals()``."""

    def __getattr__(name: str) -> object:
        module = exports.get(name)
        if module is None:
            raise AttributeError(f"module {package!r} has no attribute {name!r}")
        value = getattr(importlib.import_module(f".{module}", package), name)
        namespace[name] = value
        return value

    def __dir__() -> list[str]:
        return sorted({*namespace, *exports})

    return __getattr__, __dir__
