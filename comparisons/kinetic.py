"""The DEM pressure against the kinetic-theory pressure (paper Sec. 3.1: ``P_T ~ T_g^2 ~ T_k``).

``P_KT = rho_p phi T_k [1 + 2 (1 + e) phi g0(phi)]`` with the Carnahan-Starling ``g0``
(``models.kinetic_theory_pressure``; ``T_k`` the velocity variance per unit mass, m^2/s^2).
Kinetic theory holds for collisional flow, i.e. at large ``I``; in the quasi-static regime the
ratio ``P / P_KT`` grows without bound because the enduring contacts carry ``P_c``.
"""

from __future__ import annotations

import numpy as np
import pandas as pd

from .models import kinetic_theory_pressure


def pressure_ratio(df: pd.DataFrame) -> pd.DataFrame:
    """Per run: ``P_KT`` (Pa), ``ratio = P / P_KT`` and its error (from P, T_k and phi)."""
    p_kt = kinetic_theory_pressure(df["phi"], df["T_k"], df["rho_p"], df["restitution"])
    ratio = df["P"] / p_kt
    # d ln P_KT / d ln phi, numerically; T_k enters linearly
    h = 1e-6
    dlnp_dlnphi = (np.log(kinetic_theory_pressure(df["phi"] * (1 + h), df["T_k"], df["rho_p"],
                                                  df["restitution"])) - np.log(p_kt)) / h
    rel = np.sqrt((df["P_err"] / df["P"]) ** 2 + (df["T_k_err"] / df["T_k"]) ** 2
                  + (dlnp_dlnphi * df["phi_err"] / df["phi"]) ** 2)
    return pd.DataFrame({"run_id": df["run_id"], "phi": df["phi"], "I": df["I"],
                         "P": df["P"], "P_KT": p_kt, "ratio": ratio, "ratio_err": ratio * rel})
