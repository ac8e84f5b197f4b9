"""Coarse-graining: kernels x coordinates x fields (particle and contact terms apart)."""

from .coarse import CoarseGrainer, Coordinates, invariants, minimum_image
from .kernels import Kernel

__all__ = ["CoarseGrainer", "Coordinates", "Kernel", "invariants", "minimum_image"]
