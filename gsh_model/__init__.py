"""Granular Solid Hydrodynamics (GSH), the minimalist version of Jiang & Liu, EPJE 40:10 (2017).

Public API (names kept stable): :class:`Material`, :func:`critical_state`,
:func:`simulate_homogeneous` and the protocol factories in :mod:`gsh_model.protocols`.
"""

from . import protocols
from .critical import CriticalState, critical_state
from .homogeneous import HomogeneousResult, simulate_homogeneous
from .material import DomainError, Material, MaterialError

__all__ = ["Material", "MaterialError", "DomainError", "critical_state", "CriticalState",
           "simulate_homogeneous", "HomogeneousResult", "protocols"]
