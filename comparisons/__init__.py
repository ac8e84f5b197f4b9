"""Fits of GSH and the mu(I) rheology to DEM results: models, weighted fits with standard
errors and information criteria, model selection. The names below are imported when first
used (``comparisons.fitting`` needs scipy), so that importing a submodule stays cheap."""

from importlib import import_module
from typing import Any

_LAZY = {"FitError": "fitting", "FitResult": "fitting", "fit": "fitting", "compare": "selection"}


def __getattr__(name: str) -> Any:
    if name in _LAZY:
        return getattr(import_module(f".{_LAZY[name]}", __name__), name)
    raise AttributeError(f"module {__name__!r} has no attribute {name!r}")


__all__ = ["FitError", "FitResult", "fit", "compare"]
