"""Lazy attributes of a package (PEP 562), so importing it imports none of its modules.

A package's ``__init__`` holds one table, ``{public name: defining module}``, and hands it
to :func:`attach`; a name's module is imported the first time the name is looked up. A table
entry whose module is the package's submodule of the same name (``"paper": "sgpgrid.paper"``)
stands for the module itself. This is the scheme of scientific-python's ``lazy_loader``
(scikit-image's top level), written out because it is a dozen lines.
"""

from __future__ import annotations

import importlib
import sys


def attach(package: str, table: dict[str, str]):
    """``(__getattr__, __dir__, __all__)`` for ``package``, resolving ``table`` on demand.

    Parameters
    ----------
    package : str
        The package's ``__name__``.
    table : dict of str to str
        Each public name and the module that defines it.

    Returns
    -------
    tuple
        The module-level ``__getattr__`` and ``__dir__`` of PEP 562, and the sorted
        ``__all__``.
    """
    names = sorted(table)

    def __getattr__(name: str):
        if name not in table:
            raise AttributeError(f"module {package!r} has no attribute {name!r}")
        module = importlib.import_module(table[name])
        value = module if table[name] == f"{package}.{name}" else getattr(module, name)
        setattr(sys.modules[package], name, value)  # later look-ups bypass __getattr__
        return value

    def __dir__() -> list[str]:
        return names

    return __getattr__, __dir__, names
