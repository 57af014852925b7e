"""The design problem of each coupling network: what the verified designs and checks
(:mod:`hapticlib.verify.checked`) need to know of a display and nothing else.

A problem holds a device and the parameters that fix the coupling but for its first gain (the
impedance display's ``b_c``; the admittance display's PD loop and ratio ``b_c/m_c``) and
answers, for one driver: the coupling at a gain, where the exact loop's bisection starts, which
side of the gain is stable, the bound of eq. (9) or (21) on a discrete model, the precondition,
the guarantee, the Z-width report, the interface's passivity and what to change when no coupling
exists. A new coupling network brings its own problem; the driver does not change.
"""

from __future__ import annotations

import math

import numpy as np

from .._numerics import round_down, round_up
from ..design.admittance import admittance_interface, display_G, display_poles, mc_bound
from ..design.couplings import MassDamperCoupling, SpringDamperCoupling
from ..design.impedance import device_side_impedance, impedance_interface, kc_bound
from ..design.zwidth import admittance_report, impedance_report
from ..errors import InputError
from .checked_results import Precondition
from .guarantee import admittance_guarantee, colgate_schenkel, impedance_guarantee
from .hints import admittance_hint, impedance_hint

__all__ = ["ImpedanceProblem", "AdmittanceProblem"]


class ImpedanceProblem:
    """The largest ``k_c`` for a damping ``b_c`` (N·s/m): eq. (9), the exact loop's bisection
    downward, rounded down."""

    net = SpringDamperCoupling
    increasing = False  # stable below the limit
    nothing = "no k_c of the range is stable"
    unset = 0.0  # the value printed when no coupling exists
    controller = None

    def __init__(self, device, b_c: float):
        self.device, self.b_c = device, b_c
        self.params = {"b_c": b_c}

    def make(self, k_c):
        return SpringDamperCoupling(k_c, self.b_c)

    def start(self, chain, velocity) -> float:
        """The bisection's start: the sampled model's design on the default grid."""
        try:
            s = kc_bound(self.device, self.b_c, 1.0, 10_000, model="sampled", velocity=velocity)
            return s.kc_max if s.feasible and s.kc_max > 0 else 1e4
        except InputError:
            return 1e4

    def at_edge(self, k_c, stable):
        """A vanishing ``k_c`` (the damper alone) where no ``k_c`` of the range is stable."""
        if k_c is None and self.b_c > 0 and stable(1e-9):
            return 0.0
        return k_c

    def none(self, k_c) -> bool:
        """Whether ``k_c`` is no coupling (none found, or a short circuit)."""
        return k_c is None or (k_c == 0 and self.b_c == 0)

    @staticmethod
    def rounded(k_c, digits):
        return round_down(k_c, digits)

    def bound(self, wmin, n, model, velocity, latency_kw):
        return kc_bound(
            self.device, self.b_c, wmin, n, model=model, velocity=velocity, **latency_kw
        )

    def bound_value(self, bound, digits):
        return round_down(bound.kc_max, digits) if bound.feasible else None

    def precondition(self, model, velocity, latency_kw) -> Precondition:
        return Precondition.of(self.device.poles(model))

    def hint(self, wmin, n, model, lat, family, loop, pre) -> str:
        return impedance_hint(self.device, self.b_c, wmin, n, model, lat, family, loop)

    def guarantee(self, lat, wmin, n, loop):
        return impedance_guarantee(self.device, self.b_c, lat, wmin, n, **loop)

    def report(self, coupling, wmin, n, model, velocity):
        return impedance_report(self.device, coupling, wmin, n, model=model, velocity=velocity)

    def interface(self, coupling, w, model, vf):
        """The haptic interface two-port on ``w`` (the damper on the filtered velocity)."""
        T = self.device.sample_time
        Y = self.device.twoport(w, measured_force=False, model=model)[0]
        Zd = None if vf.is_difference else device_side_impedance(coupling, w, T, vf)
        return impedance_interface(Y, coupling.impedance(w, T), Zd)

    def closed_form(self, coupling, vf):
        """Colgate and Schenkel's passivity of a one-mass device (``None`` otherwise)."""
        chain = self.device.chain
        if chain is None or chain.n != 1:
            return None
        T = self.device.sample_time
        if vf.is_difference:
            return bool(chain.ground_damping > coupling.k_c * T / 2 + coupling.b_c)
        k = colgate_schenkel(chain.ground_damping, coupling.b_c, T, vf)
        return bool(np.isfinite(k) and coupling.k_c < k)


class AdmittanceProblem:
    """The smallest ``m_c`` along ``b_c = ratio m_c`` with the PD loop ``controller``: eq. (21),
    the exact loop's bisection upward, rounded up."""

    net = MassDamperCoupling
    increasing = True  # stable above the limit
    nothing = "no m_c of the range is stable"
    unset = math.inf

    def __init__(self, device, controller, ratio: float):
        self.device, self.controller, self.ratio = device, controller, ratio
        self.params = {"ratio": ratio}

    def make(self, m_c):
        return MassDamperCoupling(m_c, self.ratio * m_c)

    def start(self, chain, velocity) -> float:
        try:
            s = mc_bound(
                self.device, self.controller, self.ratio, 3.0, 10_000, model="sampled",
                velocity=velocity,
            )  # fmt: skip
            return s.mc_min if s.feasible and s.mc_min > 0 else chain.total_mass
        except InputError:
            return chain.total_mass

    @staticmethod
    def at_edge(m_c, stable):
        return m_c

    @staticmethod
    def none(m_c) -> bool:
        return m_c is None

    @staticmethod
    def rounded(m_c, digits):
        return round_up(m_c, digits)

    def bound(self, wmin, n, model, velocity, latency_kw):
        return mc_bound(
            self.device, self.controller, self.ratio, wmin, n, model=model, velocity=velocity,
            **latency_kw,
        )  # fmt: skip

    def bound_value(self, bound, digits):
        return round_up(bound.mc_min, digits) if bound.feasible and bound.mc_min > 0 else None

    def precondition(self, model, velocity, latency_kw) -> Precondition:
        return Precondition.of(
            display_poles(self.device, self.controller, model, velocity=velocity, **latency_kw)
        )

    def hint(self, wmin, n, model, lat, family, loop, pre) -> str:
        return admittance_hint(self.ratio, lat, pre, model)

    def guarantee(self, lat, wmin, n, loop):
        return admittance_guarantee(self.device, self.controller, self.ratio, lat, wmin, n, **loop)

    def report(self, coupling, wmin, n, model, velocity):
        return admittance_report(
            self.device, self.controller, coupling, wmin, n, model=model, velocity=velocity
        )

    def interface(self, coupling, w, model, vf):
        T = self.device.sample_time
        G = display_G(self.device, self.controller, w, model, velocity=vf)
        return admittance_interface(G, coupling.impedance(w, T))

    @staticmethod
    def closed_form(coupling, vf):
        return None
