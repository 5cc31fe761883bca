"""A package's entry points, imported when first used.

A stage's package (`dissect.fab`, `dissect.sim`, ...) names its entry points
in `__all__`, but importing them when the package is imported would load
numpy, the solvers and the mesh libraries for every `dissect --help` (which
reads the parameter declarations in the same packages). `entry_points`
gives the package a module `__getattr__` (PEP 562) that imports each name
from its module on first use, and a `__dir__` that lists them.
"""

from __future__ import annotations

import importlib


def entry_points(package: str, names: dict[str, str]):
    """(__getattr__, __dir__) for `package`: `names` maps an attribute to
    "module:attribute", the module relative to the package (".printjob:fabricate")."""

    def __getattr__(name: str):
        target = names.get(name)
        if target is None:
            raise AttributeError(f"module {package!r} has no attribute {name!r}")
        module, _, attr = target.partition(":")
        return getattr(importlib.import_module(module, package), attr)

    def __dir__() -> list[str]:
        return sorted(set(vars(importlib.import_module(package))) | set(names))

    return __getattr__, __dir__
