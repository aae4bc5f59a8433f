"""Names a package imports only when first asked for (PEP 562), so that importing it stays cheap.

A package lists, for each such name, the submodule that defines it, and sets
``__getattr__ = import_on_first_use(__name__, {...})``; for type checkers it imports the same names
under ``if TYPE_CHECKING:``.
"""

from __future__ import annotations

import importlib
from collections.abc import Callable, Mapping


def import_on_first_use(package: str, module_of_name: Mapping[str, str]) -> Callable[[str], object]:
    """The module-level ``__getattr__`` of ``package`` (its ``__name__``): a name in
    ``module_of_name`` is taken from ``package.<module_of_name[name]>``, imported then (Python
    caches the module); any other name raises AttributeError, as for a plain module."""

    def __getattr__(name: str) -> object:
        module = module_of_name.get(name)
        if module is None:
            raise AttributeError(f"module {package!r} has no attribute {name!r}")
        return getattr(importlib.import_module(f"{package}.{module}"), name)

    return __getattr__
