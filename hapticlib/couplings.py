"""Virtual coupling networks: transfer functions and step-by-step implementations.

Impedance display (section IV): a shunt spring–damper, eq. (4),

.. math:: Z_{c_i}(z) = b_c + k_c \\frac{T z}{z - 1},

implemented in hybrid form (5) against a penalty (impedance) environment and in impedance
form (6) against a constraint (admittance) environment.

Admittance display: the dual, a mass ``m_c`` in series with a damper ``b_c``, eq. (16),

.. math:: Y_{c_A}(z) = \\frac{1}{b_c} + \\frac{T z}{m_c (z - 1)}, \\qquad Z_{c_A} = 1 / Y_{c_A},

implemented in admittance form (17) against a penalty environment and in alternate hybrid
form (18) against a constraint environment.

The step-by-step classes are what a controller (and :mod:`hapticlib`'s simulator) runs once per
sample. Each keeps one state variable: the spring deflection of the spring–damper
(integrated by the rectangular rule of eq. 4, ``Δx_k = Δx_{k-1} + T Δv_k``) or the momentum of
the coupling mass (``p_k = p_{k-1} + T ΔF_k``, the rule ``T z/(z - 1)`` of eq. 16). They are
mutable by nature (they carry state) but expose it only through ``state`` and ``reset``.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from .discretize import z_of

__all__ = [
    "SpringDamperCoupling",
    "MassDamperCoupling",
    "HybridCouplingImplementation",
    "ImpedanceCouplingImplementation",
    "AdmittanceCouplingImplementation",
    "AlternateHybridCouplingImplementation",
]


def _gain(name: str, value, *, allow_zero: bool, unit: str) -> float:
    try:
        x = float(value)
    except (TypeError, ValueError):
        raise ValueError(f"{name} must be a number ({unit}), got {value!r}") from None
    if not math.isfinite(x) or x < 0 or (x == 0 and not allow_zero):
        what = "non-negative" if allow_zero else "positive"
        raise ValueError(f"{name} must be a finite {what} number ({unit}), got {value!r}")
    return x


@dataclass(frozen=True)
class SpringDamperCoupling:
    """The shunt virtual coupling of the impedance display, eqs. (3)–(4).

    Parameters
    ----------
    k_c : float
        Coupling stiffness in N/m (``>= 0``).
    b_c : float
        Coupling damping in N·s/m (``>= 0``; ``k_c`` and ``b_c`` not both zero).
    """

    k_c: float
    b_c: float

    def __post_init__(self):
        object.__setattr__(self, "k_c", _gain("k_c", self.k_c, allow_zero=True, unit="N/m"))
        object.__setattr__(self, "b_c", _gain("b_c", self.b_c, allow_zero=True, unit="N·s/m"))
        if self.k_c == 0 and self.b_c == 0:
            raise ValueError("k_c and b_c cannot both be zero (the coupling would be a short circuit)")

    def impedance(self, w, sample_time: float) -> np.ndarray:
        """``Z_ci(z) = b_c + k_c T z/(z - 1)`` at ``z = exp(j w T)``, eq. (4); shape ``(nw,)``."""
        z = z_of(w, sample_time)
        return self.b_c + self.k_c * sample_time * z / (z - 1.0)

    def filter_coefficients(self, sample_time: float):
        """``(num, den)`` of ``Z_ci`` in powers of ``z^{-1}``: ``(b_c + k_c T - b_c z^-1)/(1 - z^-1)``."""
        T = sample_time
        return np.array([self.b_c + self.k_c * T, -self.b_c]), np.array([1.0, -1.0])


@dataclass(frozen=True)
class MassDamperCoupling:
    """The series virtual coupling of the admittance display, eqs. (15)–(16).

    Parameters
    ----------
    m_c : float
        Coupling mass in kg (``> 0``).
    b_c : float
        Coupling damping in N·s/m (``> 0``).
    """

    m_c: float
    b_c: float

    def __post_init__(self):
        object.__setattr__(self, "m_c", _gain("m_c", self.m_c, allow_zero=False, unit="kg"))
        object.__setattr__(self, "b_c", _gain("b_c", self.b_c, allow_zero=False, unit="N·s/m"))

    def admittance(self, w, sample_time: float) -> np.ndarray:
        """``Y_cA(z) = 1/b_c + T z / (m_c (z - 1))``, eq. (16) with ``s -> (z-1)/(Tz)``."""
        z = z_of(w, sample_time)
        return 1.0 / self.b_c + sample_time * z / (self.m_c * (z - 1.0))

    def impedance(self, w, sample_time: float) -> np.ndarray:
        """``Z_cA(z) = 1 / Y_cA(z)``, shape ``(nw,)``."""
        return 1.0 / self.admittance(w, sample_time)

    def filter_coefficients(self, sample_time: float):
        """``(num, den)`` of ``Y_cA`` in powers of ``z^{-1}``."""
        T, b, m = sample_time, self.b_c, self.m_c
        return np.array([1.0 / b + T / m, -1.0 / b]), np.array([1.0, -1.0])


class _Stateful:
    def __init__(self, coupling, sample_time: float):
        self.coupling = coupling
        self.T = _gain("sample_time", sample_time, allow_zero=False, unit="s")
        self.state = 0.0

    def reset(self, state=0.0) -> None:
        """Set the internal state (spring deflection in m, or coupling momentum in N·s).

        A scalar, or an array to run several axes or trials at once: ``step`` is elementwise.
        """
        self.state = np.array(state, dtype=float) if np.ndim(state) else float(state)


class ImpedanceCouplingImplementation(_Stateful):
    """Eq. (6): the spring–damper coupling in impedance form, for a constraint environment.

    Each sample takes the device velocity ``v_d`` and the environment velocity ``v_e`` and
    returns ``(F_d, F_e)`` with ``F_d = F_e = Z_ci(z)(v_d - v_e)``. ``state`` is the spring
    deflection ``Δx`` in m.
    """

    def __init__(self, coupling: SpringDamperCoupling, sample_time: float):
        super().__init__(coupling, sample_time)

    def step(self, v_d, v_e):
        dv = v_d - v_e
        self.state = self.state + self.T * dv
        F = self.coupling.b_c * dv + self.coupling.k_c * self.state
        return F, F


class HybridCouplingImplementation(_Stateful):
    """Eq. (5): the spring–damper coupling in hybrid form, for a penalty environment.

    Each sample takes the device velocity ``v_d`` and the environment force ``F_e`` and returns
    ``(F_d, v_e)``: the force passes through (``F_d = F_e``) and the environment moves with
    ``v_e = v_d - F_e / Z_ci(z)``. Inverting eq. (4) one sample at a time,
    ``F_k = (b_c + k_c T) Δv_k + k_c Δx_{k-1}``, gives ``Δv_k``. ``state`` is ``Δx`` in m.
    """

    def __init__(self, coupling: SpringDamperCoupling, sample_time: float):
        super().__init__(coupling, sample_time)

    def deflection_rate(self, F_e):
        """``Δv_k`` that the coupling takes under a force ``F_e`` this sample (no state change)."""
        c = self.coupling
        return (F_e - c.k_c * self.state) / (c.b_c + c.k_c * self.T)

    def step(self, v_d, F_e):
        dv = self.deflection_rate(F_e)
        self.state = self.state + self.T * dv
        return F_e, v_d - dv


class AdmittanceCouplingImplementation(_Stateful):
    """Eq. (17): the mass–damper coupling in admittance form, for a penalty environment.

    Each sample takes the measured force ``F_meas`` and the environment force ``F_e`` and
    returns ``(v_com, v_e)``, both equal to ``Y_cA(z)(F_meas - F_e)``. ``state`` is the momentum
    ``p`` of the coupling mass in N·s.
    """

    def __init__(self, coupling: MassDamperCoupling, sample_time: float):
        super().__init__(coupling, sample_time)

    def step(self, F_meas, F_e):
        dF = F_meas - F_e
        self.state = self.state + self.T * dF
        v = dF / self.coupling.b_c + self.state / self.coupling.m_c
        return v, v


class AlternateHybridCouplingImplementation(_Stateful):
    """Eq. (18): the mass–damper coupling in alternate hybrid form, for a constraint environment.

    Each sample takes the measured force ``F_meas`` and the environment velocity ``v_e`` and
    returns ``(v_com, F_e)`` with ``v_com = v_e`` and ``F_e = F_meas - Z_cA(z) v_e``. Inverting
    eq. (16) one sample at a time, ``v_k = ΔF_k (1/b_c + T/m_c) + p_{k-1}/m_c``, gives ``ΔF_k``.
    ``state`` is the momentum ``p`` in N·s.
    """

    def __init__(self, coupling: MassDamperCoupling, sample_time: float):
        super().__init__(coupling, sample_time)

    def force_difference(self, v_e):
        """``ΔF_k = F_meas - F_e`` that moves the coupling at ``v_e`` this sample (no state change)."""
        c = self.coupling
        return (v_e - self.state / c.m_c) / (1.0 / c.b_c + self.T / c.m_c)

    def step(self, F_meas, v_e):
        dF = self.force_difference(v_e)
        self.state = self.state + self.T * dF
        return v_e, F_meas - dF
