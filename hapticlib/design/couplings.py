"""Virtual coupling networks: transfer functions and step-by-step implementations.

Impedance display (section IV): a shunt spring–damper, eq. (4),

.. math:: Z_{c_i}(z) = b_c + k_c \\frac{T z}{z - 1},

implemented in hybrid form (5) against a penalty (impedance) environment and in impedance
form (6) against a constraint (admittance) environment.

Admittance display: the dual, a mass ``m_c`` in series with a damper ``b_c``, eq. (16),

.. math:: Y_{c_A}(z) = \\frac{1}{b_c} + \\frac{T z}{m_c (z - 1)}, \\qquad Z_{c_A} = 1 / Y_{c_A},

implemented in admittance form (17) against a penalty environment and in alternate hybrid
form (18) against a constraint environment.

The PD position loop of the admittance display, eqs. (13) and (30), lives here too: it has
the form of eq. (4), ``K_d(z) = k_p T z/(z - 1) + k_d``.

**Step rules, in one place.** What a controller runs once per sample is written once, as
plain functions of floats (or arrays, elementwise): :func:`impedance_form_step` (eq. 6),
:func:`hybrid_form_step` (eq. 5), :func:`admittance_form_step` (eq. 17),
:func:`alternate_hybrid_form_step` (eq. 18) and :func:`pd_step` (eq. 30). Each takes the one
state variable of its network and returns the new one: the spring deflection of the
spring–damper (the rectangular rule of eq. 4, ``Δx_k = Δx_{k-1} + T Δv_k``), the momentum of
the coupling mass (``p_k = p_{k-1} + T ΔF_k``, the rule ``T z/(z - 1)`` of eq. 16), or the
position error of the PD loop. The step-by-step classes below, the compiled simulator
(:mod:`hapticlib.sim.kernel` compiles these very functions) and the exact sampled loops
(:mod:`hapticlib.verify.exact`) all call them. The classes are mutable by nature (they carry
state) but expose it only through ``state`` and ``reset``.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import ClassVar

import numpy as np

from .. import _checks
from ..errors import InputError
from ..model.zdomain import rectangular_integrator
from .network import register
from .steps import (
    admittance_form_step,
    admittance_wall_affine,
    alternate_hybrid_form_step,
    god_object_velocity_admittance,
    god_object_velocity_impedance,
    hybrid_form_step,
    hybrid_wall_affine,
    impedance_form_step,
    object_velocity,
    pd_step,
)

__all__ = [
    "SpringDamperCoupling",
    "MassDamperCoupling",
    "PDController",
    "largest_gain",
    "impedance_form_step",
    "hybrid_form_step",
    "admittance_form_step",
    "alternate_hybrid_form_step",
    "pd_step",
    "hybrid_wall_affine",
    "admittance_wall_affine",
    "god_object_velocity_impedance",
    "god_object_velocity_admittance",
    "object_velocity",
    "HybridCouplingImplementation",
    "ImpedanceCouplingImplementation",
    "AdmittanceCouplingImplementation",
    "AlternateHybridCouplingImplementation",
]


@register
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

    display: ClassVar[str] = "impedance"
    gain_names: ClassVar[tuple] = ("k_c", "b_c")
    gain_units: ClassVar[tuple] = ("N/m", "N·s/m")
    gain_keys: ClassVar[tuple] = ("k_c_Npm", "b_c_Nspm")
    designs_largest: ClassVar[bool] = True
    state_names: ClassVar[tuple] = ("dx",)
    needs_controller: ClassVar[bool] = False
    paper_environment: ClassVar[str] = "penalty"
    reads: ClassVar[str] = "v_d"

    def __post_init__(self):
        object.__setattr__(self, "k_c", _checks.number("k_c", self.k_c, "N/m", nonnegative=True))
        object.__setattr__(self, "b_c", _checks.number("b_c", self.b_c, "N·s/m", nonnegative=True))
        if self.k_c == 0 and self.b_c == 0:
            raise InputError(
                "k_c and b_c cannot both be zero (the coupling would be a short circuit)"
            )

    def impedance(self, w, sample_time: float) -> np.ndarray:
        """``Z_ci(z) = b_c + k_c T z/(z - 1)`` at ``z = exp(j w T)``, eq. (4); shape ``(nw,)``."""
        return self.b_c + self.k_c * rectangular_integrator(w, sample_time)

    def filter_coefficients(self, sample_time: float):
        """``(num, den)`` of ``Z_ci`` in powers of ``z^{-1}``:
        ``(b_c + k_c T - b_c z^-1)/(1 - z^-1)``."""
        T = sample_time
        return np.array([self.b_c + self.k_c * T, -self.b_c]), np.array([1.0, -1.0])

    @property
    def gains(self) -> tuple:
        """``(k_c, b_c)``."""
        return self.k_c, self.b_c

    def scaled(self, g: float) -> SpringDamperCoupling:
        """The coupling ``g`` times as far toward instability: ``k_c g``, ``b_c`` fixed."""
        return SpringDamperCoupling(self.k_c * g, self.b_c)

    @staticmethod
    def loop_block(c):
        """One sample of eqs. (5)–(6) in the exact sampled loop (:class:`Coupling`), against
        each environment ``c.environment`` (:mod:`hapticlib.verify.loop`)."""
        k_c, b_c = c.gains
        T, used, out = c.T, c.used, None
        fb = b_c * c.dvf  # the damper on the filtered velocity (0 for the first difference)
        dx, v_d = c.state("dx"), c.v_d
        if c.environment == "pinned":  # eq. (6) with v_e = 0
            dx1, F = impedance_form_step(dx, v_d, k_c, b_c, T, fb)
        elif c.environment == "wall":
            x_e = c.state("x_e")
            if used is None:  # eq. (5), O_e on the spring wall, solved with the coupling
                a, s = hybrid_wall_affine(x_e, v_d, dx, k_c, b_c, T, fb)
                x_new = a / (1.0 + s * c.k_wall)  # x = a + s f_w with f_w = -k_wall x
                F = c.k_wall * x_new
                dx1, _ = hybrid_form_step(dx, F, k_c, b_c, T, fb)
            else:  # eq. (5) with the wall's force of N samples ago, then the wall
                dx1, dv = hybrid_form_step(dx, used, k_c, b_c, T, fb)
                x_new = x_e + T * (v_d - dv)
                F, out = used, c.k_wall * x_new
            c.put("x_e", x_new)
        elif c.environment == "free_penalty":  # eq. (5) with F_e = 0
            dx1, _ = hybrid_form_step(dx, 0.0, k_c, b_c, T, fb)
            F = np.zeros_like(dx)
        else:  # eq. (6), the god-object of mass m_e (or the object m_o on k_o), backward Euler
            v_e, x_e, spring = c.object()
            if used is None:
                v_new = god_object_velocity_impedance(
                    v_e, v_d, dx, k_c, b_c, c.m_o, T, spring, x_e, fb
                )
                dx1, F = impedance_form_step(dx, v_d - v_new, k_c, b_c, T, fb)
            else:  # the coupling with the object's velocity of N samples ago, then the object
                dx1, F = impedance_form_step(dx, v_d - used, k_c, b_c, T, fb)
                v_new = object_velocity(v_e, F, c.m_o, T, spring, x_e)
                out = v_new
            c.move_object(v_new, x_e)
        c.put("dx", dx1)
        return F, out


@register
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

    display: ClassVar[str] = "admittance"
    gain_names: ClassVar[tuple] = ("m_c", "b_c")
    gain_units: ClassVar[tuple] = ("kg", "N·s/m")
    gain_keys: ClassVar[tuple] = ("m_c_kg", "b_c_Nspm")
    designs_largest: ClassVar[bool] = False
    state_names: ClassVar[tuple] = ("p", "e")
    needs_controller: ClassVar[bool] = True
    paper_environment: ClassVar[str] = "constraint"
    reads: ClassVar[str] = "F_meas"

    def __post_init__(self):
        object.__setattr__(self, "m_c", _checks.number("m_c", self.m_c, "kg", positive=True))
        object.__setattr__(self, "b_c", _checks.number("b_c", self.b_c, "N·s/m", positive=True))

    def admittance(self, w, sample_time: float) -> np.ndarray:
        """``Y_cA(z) = 1/b_c + T z / (m_c (z - 1))``, eq. (16) with ``s -> (z-1)/(Tz)``."""
        return 1.0 / self.b_c + rectangular_integrator(w, sample_time) / self.m_c

    def impedance(self, w, sample_time: float) -> np.ndarray:
        """``Z_cA(z) = 1 / Y_cA(z)``, shape ``(nw,)``."""
        return 1.0 / self.admittance(w, sample_time)

    def filter_coefficients(self, sample_time: float):
        """``(num, den)`` of ``Y_cA`` in powers of ``z^{-1}``."""
        T, b, m = sample_time, self.b_c, self.m_c
        return np.array([1.0 / b + T / m, -1.0 / b]), np.array([1.0, -1.0])

    @property
    def gains(self) -> tuple:
        """``(m_c, b_c)``."""
        return self.m_c, self.b_c

    def scaled(self, g: float) -> MassDamperCoupling:
        """The coupling ``g`` times as far toward instability: ``m_c / g``, ``b_c`` fixed."""
        return MassDamperCoupling(self.m_c / g, self.b_c)

    @staticmethod
    def loop_block(c):
        """One sample of eqs. (17)–(18) and the PD loop (30) in the exact sampled loop
        (:class:`Coupling`), against each environment ``c.environment``."""
        m_c, b_c = c.gains
        T, used, out, z, dev = c.T, c.used, None, c.z, c.device
        e_lc, n = dev.load_cell - 1, dev.n
        k1, b1 = dev.stiffness[e_lc], dev.damping[e_lc]
        F_meas = k1 * (z[:, e_lc, :] - z[:, e_lc + 1, :]) + b1 * (
            z[:, n + e_lc, :] - z[:, n + e_lc + 1, :]
        )
        p = c.state("p")
        if c.environment == "pinned":  # eq. (18) with v_e = 0: the coupling holds still
            p1, _ = alternate_hybrid_form_step(p, 0.0, m_c, b_c, T)
            v_com = np.zeros_like(p)
        elif c.environment == "wall":
            x_e = c.state("x_e")
            if used is None:  # eq. (17), O_e on the spring wall, solved with the coupling
                a, s = admittance_wall_affine(x_e, F_meas, p, m_c, b_c, T)
                x_new = a / (1.0 + s * c.k_wall)
                p1, v_com = admittance_form_step(p, F_meas - c.k_wall * x_new, m_c, b_c, T)
            else:  # eq. (17) with the wall's force of N samples ago, then the wall
                p1, v_com = admittance_form_step(p, F_meas - used, m_c, b_c, T)
                x_new = x_e + T * v_com
                out = c.k_wall * x_new
            c.put("x_e", x_new)
        elif c.environment == "free_penalty":  # eq. (17) with F_e = 0
            p1, v_com = admittance_form_step(p, F_meas, m_c, b_c, T)
        else:  # eq. (18), the god-object of mass m_e (or the object m_o on k_o)
            v_e, x_e, spring = c.object()
            if used is None:
                v_new = god_object_velocity_admittance(
                    v_e, F_meas, p, m_c, b_c, c.m_o, T, spring, x_e
                )
                p1, _ = alternate_hybrid_form_step(p, v_new, m_c, b_c, T)
                v_com = v_new
            else:
                p1, dF = alternate_hybrid_form_step(p, used, m_c, b_c, T)
                v_com = used
                v_new = object_velocity(v_e, F_meas - dF, c.m_o, T, spring, x_e)
                out = v_new
            c.move_object(v_new, x_e)
        c.put("p", p1)
        k_p, k_d = c.controller.k_p, c.controller.k_d
        # the loop's damper on the filtered velocity
        e1, F = pd_step(c.state("e"), c.v_d - v_com, k_p, k_d, T, k_d * c.dvf)
        c.put("e", e1)
        return F, out


@dataclass(frozen=True)
class PDController:
    """The displacement control law of the admittance display, eqs. (13) and (30).

    ``F_d = K_d(z)(v_d - v_com)`` with ``K_d(z) = k_p T z/(z - 1) + k_d`` (proportional on the
    position error, integrated by the same rectangular rule as eq. 4; derivative on the
    velocity error). ``k_p`` in N/m, ``k_d`` in N·s/m.
    """

    k_p: float
    k_d: float

    def __post_init__(self):
        k_p = _checks.number("k_p", self.k_p, "N/m", nonnegative=True)
        if (
            k_p == 0
        ):  # without it the device and the coupling's mass drift together: no loop holds them
            raise InputError(
                "k_p must be positive (N/m): without a proportional gain the PD loop does not hold "
                "the device's position, and the admittance display's loop has a double eigenvalue "
                "at z = 1"
            )
        object.__setattr__(self, "k_p", k_p)
        object.__setattr__(self, "k_d", _checks.number("k_d", self.k_d, "N·s/m", nonnegative=True))

    def gain(self, w, sample_time: float) -> np.ndarray:
        """``K_d(z)`` of eq. (30) at ``z = exp(j w T)``, shape ``(nw,)``."""
        return SpringDamperCoupling(self.k_p, self.k_d).impedance(w, sample_time)


# ----------------------------------------------------------------------------------------------
# The real part of a coupling against its gain (the design in closed form, eqs. 9 and 21)
# ----------------------------------------------------------------------------------------------


def largest_gain(L, c0, a, c) -> np.ndarray:
    """Largest ``x >= 0`` with ``Re 1/(c0 + a x + j c x) >= L``, elementwise.

    With ``c0 >= 0, a > 0`` the real part ``R/(R^2 + X^2)`` decreases in ``x``, so the set of
    admissible gains is ``[0, x*]``. Returns ``x*`` (``inf`` where ``L <= 0``: every gain
    meets the bound, ``-inf`` where even ``x = 0`` fails, i.e. ``L > 1/c0``).

    ``x*`` is the larger root of ``L((c0 + a x)^2 + c^2 x^2) - (c0 + a x) = 0``, taken in the
    form that avoids cancellation.
    """
    L, c0, a, c = np.broadcast_arrays(*(np.asarray(v, dtype=float) for v in (L, c0, a, c)))
    with np.errstate(all="ignore"):  # extreme gains overflow to inf, which the masks below handle
        A = L * (a * a + c * c)
        B = 2.0 * L * a * c0 - a
        C = L * c0 * c0 - c0
        disc = B * B - 4.0 * A * C
        sq = np.sqrt(np.maximum(disc, 0.0))
        root = np.where(B <= 0, (-B + sq) / (2.0 * A), 2.0 * C / (-B - sq))
    out = np.where(L <= 0, np.inf, root)
    out = np.where((L > 0) & ((C > 0) | (disc < 0)), -np.inf, out)
    return out


# ----------------------------------------------------------------------------------------------
# Step-by-step implementations (what a controller runs)
# ----------------------------------------------------------------------------------------------


class _Stateful:
    def __init__(self, coupling, sample_time: float, kind):
        self.coupling = _checks.instance("coupling", coupling, kind)
        self.T = _checks.number("sample_time", sample_time, "s", positive=True)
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
        super().__init__(coupling, sample_time, SpringDamperCoupling)

    def step(self, v_d, v_e):
        self.state, F = impedance_form_step(
            self.state, v_d - v_e, self.coupling.k_c, self.coupling.b_c, self.T
        )
        return F, F


class HybridCouplingImplementation(_Stateful):
    """Eq. (5): the spring–damper coupling in hybrid form, for a penalty environment.

    Each sample takes the device velocity ``v_d`` and the environment force ``F_e`` and returns
    ``(F_d, v_e)``: the force passes through (``F_d = F_e``) and the environment moves with
    ``v_e = v_d - F_e / Z_ci(z)``. ``state`` is ``Δx`` in m.
    """

    def __init__(self, coupling: SpringDamperCoupling, sample_time: float):
        super().__init__(coupling, sample_time, SpringDamperCoupling)

    def step(self, v_d, F_e):
        self.state, dv = hybrid_form_step(
            self.state, F_e, self.coupling.k_c, self.coupling.b_c, self.T
        )
        return F_e, v_d - dv


class AdmittanceCouplingImplementation(_Stateful):
    """Eq. (17): the mass–damper coupling in admittance form, for a penalty environment.

    Each sample takes the measured force ``F_meas`` and the environment force ``F_e`` and
    returns ``(v_com, v_e)``, both equal to ``Y_cA(z)(F_meas - F_e)``. ``state`` is the momentum
    ``p`` of the coupling mass in N·s.
    """

    def __init__(self, coupling: MassDamperCoupling, sample_time: float):
        super().__init__(coupling, sample_time, MassDamperCoupling)

    def step(self, F_meas, F_e):
        self.state, v = admittance_form_step(
            self.state, F_meas - F_e, self.coupling.m_c, self.coupling.b_c, self.T
        )
        return v, v


class AlternateHybridCouplingImplementation(_Stateful):
    """Eq. (18): the mass–damper coupling in alternate hybrid form, for a constraint environment.

    Each sample takes the measured force ``F_meas`` and the environment velocity ``v_e`` and
    returns ``(v_com, F_e)`` with ``v_com = v_e`` and ``F_e = F_meas - Z_cA(z) v_e``.
    ``state`` is the momentum ``p`` in N·s.
    """

    def __init__(self, coupling: MassDamperCoupling, sample_time: float):
        super().__init__(coupling, sample_time, MassDamperCoupling)

    def step(self, F_meas, v_e):
        self.state, dF = alternate_hybrid_form_step(
            self.state, v_e, self.coupling.m_c, self.coupling.b_c, self.T
        )
        return v_e, F_meas - dF
