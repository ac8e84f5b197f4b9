"""GSH material coefficients (Jiang & Liu, EPJE 40:10, 2017, appendix A).

Units: SI. ``rho`` is the **mass density** in kg/m^3 (the paper's rho; for grains of material
density ``rho_p`` the packing fraction is ``rho / rho_p``). ``T_g`` is measured in 1/s, so that
``T_g = f v_s`` with a dimensionless ``f``; then ``lam``, ``lam1``, ``alpha1`` and ``R_T`` are
dimensionless, ``xi_T`` is a length (m), ``eta1`` is in Pa s^2 (the shear viscosity is
``eta1 T_g``), ``B0`` in Pa, and ``b0``, ``b1`` in Pa s^2 m^3/kg (``w_T = rho b T_g^2 / 2``).

Static coefficients:

* ``B(rho) = B0 [(rho - rho_bar) / (rho_cp - rho)]^0.15`` with
  ``rho_bar = (20 rho_lp - 11 rho_cp) / 9`` (eq. 2b-4); ``A = B / B_over_A`` (eq. 2b-3: B/A
  constant). ``B`` is real only for ``rho_bar < rho < rho_cp``; outside, a
  :class:`DomainError` is raised (never NaN).
* ``b(rho) = b1 / rho + b0 (1 - rho / rho_cp)^a`` (first expression of eq. 2b-5).

Transport coefficients ``lam, lam1, alpha1, R_T, xi_T, eta1`` are constants by default; each may
instead be a callable of ``rho``. ``f = sqrt(eta1 / (R_T b rho))`` (eq. ath-f) and
``u_c = 1 / (lam f)`` are derived, never set. ``alpha1`` may be given through the critical
compression ``Delta_c`` instead: ``Delta_c / u_c = alpha1 / (lam1 f)`` (eq. eqD2).

``dilatancy_stress=True`` adds the Onsager partner of the dilatancy term to the Cauchy stress,
``-alpha1 P_Delta u*_ij`` (derived in :mod:`gsh_model.energy`); the default ``False`` is the
paper's minimal model, whose stress omits it.

Density derivatives (for the Jacobian) are analytic for the static coefficients and for ``f``;
a callable transport coefficient is differentiated by central differences whose step stays
inside the density window (:meth:`Material.rho_step`), so no derivative ever evaluates a
coefficient at ``rho >= rho_cp`` or ``rho <= rho_bar``.
"""

from __future__ import annotations

import math
import numbers
from collections.abc import Callable
from dataclasses import MISSING, dataclass, field, replace
from typing import Any

Coefficient = float | Callable[[float], float]
EXP_B = 0.15
#: the paper's B/A (eq. 2b-3 and below): the value the fits assume where the data cannot fix it
B_OVER_A_PAPER = 5.0 / 3.0


def rho_bar_of(rho_lp, rho_cp):
    """``rho_bar = (20 rho_lp - 11 rho_cp) / 9`` (eq. 2b-4), where ``B`` vanishes; any unit of
    density (packing fractions too: the relation is linear and homogeneous).

    >>> round(rho_bar_of(0.58, 0.64), 12), round(rho_lp_of(rho_bar_of(0.58, 0.64), 0.64), 12)
    (0.506666666667, 0.58)
    """
    return (20.0 * rho_lp - 11.0 * rho_cp) / 9.0


def rho_lp_of(rho_bar, rho_cp):
    """The inverse of :func:`rho_bar_of`: ``rho_lp = (9 rho_bar + 11 rho_cp) / 20``."""
    return (9.0 * rho_bar + 11.0 * rho_cp) / 20.0


def B_shape(rho, rho_lp, rho_cp):
    """``B(rho) / B0 = [(rho - rho_bar) / (rho_cp - rho)]^0.15`` (eq. 2b-4), for
    ``rho_bar < rho < rho_cp`` (no check here: :meth:`Material.B` checks); densities in any
    one unit (packing fractions too).

    >>> round(B_shape(0.6, 0.58, 0.64), 9)   # x = (0.6 - 0.50667) / 0.04
    1.135524523
    """
    return ((rho - rho_bar_of(rho_lp, rho_cp)) / (rho_cp - rho)) ** EXP_B


class DomainError(ValueError):
    """A state outside the domain of the model (e.g. rho <= rho_bar where B is not real)."""


class MaterialError(ValueError):
    """Inconsistent material coefficients."""


def _value(c: Coefficient, rho: float) -> float:
    return float(c(rho)) if callable(c) else float(c)



def b_of_rho(rho, b0: float, b1: float, a: float, rho_cp: float):
    """eq. 2b-5, first form: ``b(rho) = b1/rho + b0 (1 - rho/rho_cp)^a`` (floats or arrays,
    ``0 < rho < rho_cp``; :meth:`Material.b` checks the domain). The one home of the law, so
    that a fit over many densities need not build a Material per evaluation.

    >>> round(float(b_of_rho(1500.0, 0.0, 3.0, 0.5, 1600.0)), 12)
    0.002
    """
    return b1 / rho + b0 * (1.0 - rho / rho_cp) ** a


def db_drho_of_rho(rho, b0: float, b1: float, a: float, rho_cp: float):
    """``db/drho`` of :func:`b_of_rho`, analytic."""
    return -b1 / rho**2 - b0 * a / rho_cp * (1.0 - rho / rho_cp) ** (a - 1.0)


def g_p_of_rho(rho, db_drho):
    """``g_p = P_T / T_g^2 = -(rho^2 / 2) db/drho`` (eq. 2b-5-2; :meth:`Material.g_p`)."""
    return -0.5 * rho**2 * db_drho

@dataclass(frozen=True)
class Material:
    """Coefficients of the minimalist GSH.

    >>> m = Material.default()
    >>> round(m.rho_bar, 3), m.rho_lp < m.rho_cp
    (1266.667, True)
    >>> Material.default().replace(rho_lp=1700.0)
    Traceback (most recent call last):
    ...
    gsh_model.material.MaterialError: rho_lp = 1700 must be below rho_cp = 1600
    """

    B0: float
    B_over_A: float
    rho_lp: float
    rho_cp: float
    b0: float
    b1: float
    a: float
    lam: Coefficient
    lam1: Coefficient
    R_T: Coefficient
    xi_T: Coefficient
    eta1: Coefficient
    alpha1: Coefficient | None = None
    Delta_c: float | None = field(default=None)
    dilatancy_stress: bool = False

    def __post_init__(self) -> None:
        for name in self.__dataclass_fields__:  # before any comparison: a str is no number
            v = getattr(self, name)
            if name == "dilatancy_stress" or v is None or callable(v):
                continue
            if isinstance(v, bool) or not isinstance(v, numbers.Real) or not math.isfinite(v):
                raise MaterialError(f"{name} = {v!r}; allowed: a finite number")
        if not self.rho_lp < self.rho_cp:
            raise MaterialError(f"rho_lp = {self.rho_lp:g} must be below rho_cp = "
                                f"{self.rho_cp:g}")
        for name in ("B0", "B_over_A", "rho_lp", "rho_cp", "a"):
            if not getattr(self, name) > 0:
                raise MaterialError(f"{name} = {getattr(self, name)!r} must be positive")
        for name in ("b0", "b1"):
            if getattr(self, name) < 0:
                raise MaterialError(f"{name} = {getattr(self, name)!r} must be >= 0")
        if self.b0 == 0 and self.b1 == 0:
            raise MaterialError("b0 and b1 cannot both vanish (no granular heat)")
        if not self.a < 1:
            raise MaterialError(f"a = {self.a!r} must be below 1 (eq. 2b-5)")
        for name in ("lam", "lam1", "R_T", "eta1"):
            c = getattr(self, name)
            if not callable(c) and not c > 0:
                raise MaterialError(f"{name} = {c!r} must be positive")
        if not callable(self.xi_T) and self.xi_T < 0:
            raise MaterialError(f"xi_T = {self.xi_T!r} must be >= 0")
        if (self.alpha1 is None) == (self.Delta_c is None):
            raise MaterialError("give exactly one of alpha1 and Delta_c")
        if self.Delta_c is not None and not self.Delta_c > 0:
            raise MaterialError(f"Delta_c = {self.Delta_c!r} must be positive")
        if self.alpha1 is not None and not callable(self.alpha1) and self.alpha1 < 0:
            raise MaterialError(f"alpha1 = {self.alpha1!r} must be >= 0")
        if not isinstance(self.dilatancy_stress, bool):
            raise MaterialError(f"dilatancy_stress = {self.dilatancy_stress!r} must be a bool")

    @classmethod
    def default(cls) -> Material:
        """Illustrative coefficients for glass-like beads (rho_p = 2500 kg/m^3).

        Chosen so that rho_lp, rho_cp correspond to packing fractions 0.58 and 0.64, the
        critical state at rho = 1500 kg/m^3 has Delta_c = 1e-4 and mu1 = pi_c / P_c ~ 0.55
        (sigma_s / P), and the rate-dependent part has e_p ~ 0.01 Pa s^2, mu2 ~ 0.9.
        """
        return cls(B0=7.0e9, B_over_A=B_OVER_A_PAPER, rho_lp=1450.0, rho_cp=1600.0, b0=2.4e-5,
                   b1=1.0e-4, a=0.1, lam=2.9e4, lam1=2.9e3, R_T=1.0, xi_T=0.01, eta1=0.0133,
                   Delta_c=1.0e-4)

    @classmethod
    def from_toml(cls, path, **overrides: Any) -> Material:
        """The ``[material]`` table of a TOML file (``workbench fit --material`` writes one),
        with ``overrides`` on top (they may also supply what the file lacks).

        A coefficient the file leaves out is an error that names it, and says why when the
        file's ``[parameters.<name>]`` table has a ``status`` (a fitted material leaves out
        what the data did not determine rather than writing a default):

        >>> import tempfile, pathlib
        >>> with tempfile.TemporaryDirectory() as d:
        ...     p = pathlib.Path(d) / "m.toml"
        ...     _ = p.write_text(Material.default().to_toml())
        ...     Material.from_toml(p) == Material.default()
        True
        """
        import tomllib
        from pathlib import Path

        path = Path(path)
        try:
            data = tomllib.loads(path.read_text())
        except (OSError, tomllib.TOMLDecodeError) as exc:
            raise MaterialError(f"{path}: cannot read a material ({exc})") from None
        table = data.get("material")
        if not isinstance(table, dict):
            raise MaterialError(f"{path}: no [material] table")
        fields = cls.__dataclass_fields__
        unknown = sorted((set(table) | set(overrides)) - set(fields))
        if unknown:
            raise MaterialError(f"{path}: unknown material key(s) {unknown}; allowed: "
                                + ", ".join(fields))
        values = {**table, **overrides}
        if "alpha1" in overrides and "Delta_c" not in overrides:
            values.pop("Delta_c", None)
        if "Delta_c" in overrides and "alpha1" not in overrides:
            values.pop("alpha1", None)
        required = [n for n, f in fields.items() if f.default is MISSING]
        if "alpha1" not in values and "Delta_c" not in values:
            required.append("Delta_c")
        missing = [n for n in required if n not in values]
        if missing:
            info = data.get("parameters", {})
            why = "; ".join(f"{n}: {info[n].get('status')}"
                            + (f" ({info[n]['needs']})" if info[n].get("needs") else "")
                            for n in missing if isinstance(info.get(n), dict))
            raise MaterialError(f"{path}: the material lacks {missing}"
                                + (f" -- {why}" if why else "")
                                + "; give them as overrides (a scene's [material] table)")
        return cls(**values)

    def to_toml(self, comments: dict[str, str] | None = None, header: str = "",
                extra: dict[str, Any] | None = None, omit: tuple[str, ...] = ()) -> str:
        """This material as the ``[material]`` table of a TOML text (read by
        :meth:`from_toml`); ``comments`` per coefficient, further tables in ``extra``,
        coefficients in ``omit`` left out (e.g. what a fit did not determine). Callable
        coefficients cannot be written and are refused."""
        from .toml_io import dumps

        table: dict[str, Any] = {}
        for name in self.__dataclass_fields__:
            v = getattr(self, name)
            if name in omit or v is None:
                continue
            if callable(v):
                raise MaterialError(f"{name} is a function of rho; a TOML material holds "
                                    "constants only")
            table[name] = v if isinstance(v, bool) else float(v)
        notes = {("material", k): v for k, v in (comments or {}).items()}
        return dumps({"material": table, **(extra or {})}, comments=notes, header=header)

    def replace(self, **changes) -> Material:
        """A copy with some coefficients changed (validated again)."""
        if "alpha1" in changes and "Delta_c" not in changes:
            changes["Delta_c"] = None
        if "Delta_c" in changes and "alpha1" not in changes:
            changes["alpha1"] = None
        return replace(self, **changes)

    @property
    def constant_coefficients(self) -> bool:
        return not any(callable(getattr(self, n)) for n in
                       ("lam", "lam1", "R_T", "xi_T", "eta1", "alpha1"))

    # ---- static coefficients -----------------------------------------------------------
    @property
    def rho_bar(self) -> float:
        """``(20 rho_lp - 11 rho_cp) / 9`` (eq. 2b-4)."""
        return rho_bar_of(self.rho_lp, self.rho_cp)

    def check_rho(self, rho: float) -> None:
        """Raise :class:`DomainError` unless ``rho_bar < rho < rho_cp``."""
        if not self.rho_bar < rho < self.rho_cp:
            raise DomainError(f"rho = {rho:.6g} kg/m^3 is outside the domain of B(rho): "
                              f"{self.rho_bar:.6g} < rho < {self.rho_cp:.6g}")

    def B(self, rho: float) -> float:
        """Compressional coefficient ``B(rho)`` (Pa), eq. 2b-4."""
        self.check_rho(rho)
        return self.B0 * B_shape(rho, self.rho_lp, self.rho_cp)

    def dB_drho(self, rho: float) -> float:
        """``dB/drho`` (Pa m^3/kg), analytic."""
        self.check_rho(rho)
        x = (rho - self.rho_bar) / (self.rho_cp - rho)
        dx = (self.rho_cp - self.rho_bar) / (self.rho_cp - rho) ** 2
        return self.B0 * EXP_B * x ** (EXP_B - 1.0) * dx

    def A(self, rho: float) -> float:
        """Shear coefficient ``A = B / (B/A)`` (Pa)."""
        return self.B(rho) / self.B_over_A

    def b(self, rho: float) -> float:
        """``b(rho) = b1/rho + b0 (1 - rho/rho_cp)^a`` (eq. 2b-5, first form)."""
        if not 0 < rho < self.rho_cp:
            raise DomainError(f"rho = {rho:.6g} outside 0 < rho < rho_cp = {self.rho_cp:.6g}")
        return b_of_rho(rho, self.b0, self.b1, self.a, self.rho_cp)

    def db_drho(self, rho: float) -> float:
        """``db/drho``, analytic."""
        if not 0 < rho < self.rho_cp:
            raise DomainError(f"rho = {rho:.6g} outside 0 < rho < rho_cp = {self.rho_cp:.6g}")
        return db_drho_of_rho(rho, self.b0, self.b1, self.a, self.rho_cp)

    def g_p(self, rho: float) -> float:
        """``P_T / T_g^2 = -(rho^2 / 2) db/drho`` (eq. 2b-5-2).

        Expanded: ``(rho^2/2) [b1/rho^2 + (a b0 / rho_cp^a) (rho_cp - rho)^(a-1)]``; the
        paper's eq. 2b-5 writes ``b0`` for ``a b0 / rho_cp^a`` (the constant is absorbed).
        """
        return g_p_of_rho(rho, self.db_drho(rho))

    def dg_p_drho(self, rho: float) -> float:
        """``dg_p/drho``, analytic."""
        a, cp = self.a, self.rho_cp
        d2b = 2 * self.b1 / rho**3 + self.b0 * a * (a - 1.0) / cp**2 * (1 - rho / cp) ** (a - 2)
        return -rho * self.db_drho(rho) - 0.5 * rho**2 * d2b

    # ---- transport coefficients ----------------------------------------------------------
    def coeff(self, name: str, rho: float) -> float:
        """A transport coefficient at density ``rho``; ``alpha1`` may derive from Delta_c."""
        if name == "alpha1" and self.alpha1 is None:
            return self.Delta_c * self.coeff("lam1", rho) * self.f(rho) / self.u_c(rho)
        return _value(getattr(self, name), rho)

    def f(self, rho: float) -> float:
        """``f = sqrt(eta1 / (R_T b rho))`` (eq. ath-f): T_g = f v_s in steady shear."""
        return math.sqrt(self.coeff("eta1", rho) / (self.coeff("R_T", rho) * self.b(rho) * rho))

    def u_c(self, rho: float) -> float:
        """Critical shear strain ``u_c = 1 / (lam f)``."""
        return 1.0 / (self.coeff("lam", rho) * self.f(rho))

    def Delta_crit(self, rho: float) -> float:
        """Critical compression ``Delta_c = alpha1 u_c / (lam1 f)``."""
        if self.alpha1 is None:
            return float(self.Delta_c)
        return self.coeff("alpha1", rho) * self.u_c(rho) / (self.coeff("lam1", rho)
                                                            * self.f(rho))

    # ---- density derivatives (Jacobian) ---------------------------------------------------
    def rho_step(self, rho: float) -> float:
        """A central-difference step in ``rho`` that keeps ``rho +- h`` inside
        ``(rho_bar, rho_cp)``: ``1e-6 rho``, or a quarter of the distance to the nearer edge.

        >>> m = Material.default()
        >>> m.rho_step(1500.0) == 1.5e-3, m.rho_step(m.rho_cp * (1 - 1e-12)) < 1e-9
        (True, True)
        """
        self.check_rho(rho)
        return min(1e-6 * abs(rho), 0.25 * (self.rho_cp - rho), 0.25 * (rho - self.rho_bar))

    def dcoeff_drho(self, name: str, rho: float) -> float:
        """``d(coefficient)/drho``: 0 for a constant, analytic for ``f`` and for ``alpha1``
        derived from ``Delta_c`` (``alpha1 = Delta_c lam1 lam f^2``), central differences
        inside the window (:meth:`rho_step`) for a callable."""
        if name == "f":
            return self.df_drho(rho)
        if name == "alpha1" and self.alpha1 is None:
            a1 = self.coeff("alpha1", rho)
            return a1 * (self.dcoeff_drho("lam1", rho) / self.coeff("lam1", rho)
                         + self.dcoeff_drho("lam", rho) / self.coeff("lam", rho)
                         + 2.0 * self.df_drho(rho) / self.f(rho))
        c = getattr(self, name)
        if not callable(c):
            return 0.0
        h = self.rho_step(rho)
        return (float(c(rho + h)) - float(c(rho - h))) / (2.0 * h)

    def df_drho(self, rho: float) -> float:
        """``df/drho`` from ``f = sqrt(eta1 / (R_T b rho))``:
        ``f/2 (eta1'/eta1 - R_T'/R_T - b'/b - 1/rho)``, with ``b'`` analytic."""
        f = self.f(rho)
        dlog = (self.dcoeff_drho("eta1", rho) / self.coeff("eta1", rho)
                - self.dcoeff_drho("R_T", rho) / self.coeff("R_T", rho)
                - self.db_drho(rho) / self.b(rho) - 1.0 / rho)
        return 0.5 * f * dlog
