"""Impedance and admittance displays: virtual coupling design and impedance range (section IV).

Impedance display (eqs. 7–12). The coupling ``Z_ci`` of eq. (4) is a shunt element: it adds
``1/Z_ci`` to ``Y22`` of the device admittance (eq. 7), and Llewellyn's criteria give the design
bound of eq. (9) on ``Re(1/Z_ci)``. The impedance range is bounded by ``Z_min = 1/Y11`` (eq. 11)
and ``Z_max`` of eq. (12).

Admittance display (eqs. 13–24). A PD position loop ``K_d(z)`` of eq. (30) closes around the
device; with the measured force ``F_meas`` the display becomes the alternate hybrid two-port
``G`` of eq. (14). The series coupling ``Z_cA`` of eq. (16) adds to ``G22`` (eq. 19), and eq. (21)
bounds ``Re Z_cA``. The impedance range is bounded by ``Z_min`` of eq. (23) and
``Z_max = 1/G11`` (eq. 24).

**Design in closed form.** Both couplings have, at each frequency, the form

.. math:: \\mathrm{Re}\\,\\frac{1}{R + jX}, \\quad R = c_0 + a\\,x,\\; X = c\\,x,

with the gain ``x >= 0`` (``k_c`` for eq. 4 with ``c_0 = b_c``; ``1/m_c`` for eq. 16 with
``c_0 = 1/b_c``) and, on ``z = e^{jωT}``, ``T z/(z-1) = T/2 - j (T/2)\\cot(ωT/2)``: so
``a = T/2`` and ``|c| = (T/2)\\cot(ωT/2)``. This real part decreases monotonically in ``x``,
so the bound ``L(ω)`` of eq. (9) or (21) is met iff ``x`` is below the larger root of a
quadratic. The design is the minimum of that root over the frequency grid: exact on the grid,
no iteration (:func:`largest_gain`).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from .couplings import MassDamperCoupling, SpringDamperCoupling
from .device import Device
from .discretize import discrete_admittance, discrete_measured_force, frequency_grid
from .twoport import llewellyn, p22_bound

__all__ = [
    "largest_gain",
    "impedance_interface",
    "impedance_bound",
    "kc_limits",
    "ImpedanceDesign",
    "design_impedance",
    "impedance_boundary",
    "impedance_Yp",
    "impedance_zwidth",
    "PDController",
    "admittance_display",
    "admittance_interface",
    "admittance_bound",
    "mc_requirements",
    "AdmittanceDesign",
    "design_admittance",
    "admittance_boundary",
    "admittance_Yp",
    "admittance_zwidth",
    "ZWidthFigures",
    "zwidth_figures",
    "ImpedanceReport",
    "impedance_report",
    "AdmittanceReport",
    "admittance_report",
]


def _half_cot(w, T):
    """``(T/2) cot(ωT/2)``: minus the imaginary part of ``T z/(z-1)`` on the unit circle."""
    return 0.5 * T / np.tan(0.5 * np.asarray(w, dtype=float) * T)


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
# Impedance display
# ----------------------------------------------------------------------------------------------


def _with_p22(P, c, pname: str, cname: str) -> np.ndarray:
    """A copy of the two-port ``P (nw, 2, 2)`` with the one-port ``c (nw,)`` added to ``p22``."""
    P = np.asarray(P, dtype=complex)
    c = np.asarray(c, dtype=complex)
    if P.shape[-2:] != (2, 2) or c.shape != P.shape[:-2]:
        raise ValueError(f"{pname} must be (nw, 2, 2) and {cname} (nw,), got {P.shape} and {c.shape}")
    out = P.copy()
    out[..., 1, 1] += c
    return out


def impedance_interface(Y, Zc) -> np.ndarray:
    """The haptic interface admittance of eq. (7): ``Y`` with ``Y22 + 1/Z_ci``; ``(nw, 2, 2)``."""
    Zc = np.asarray(Zc, dtype=complex)
    return _with_p22(Y, 1.0 / Zc, "Y", "Zc")


def impedance_bound(Y) -> np.ndarray:
    """Right-hand side of eq. (9): the lower bound on ``Re(1/Z_ci)``, shape ``(nw,)``."""
    return p22_bound(Y)


def kc_limits(Y, w, sample_time: float, b_c) -> np.ndarray:
    """Per-frequency largest ``k_c`` meeting eq. (9) for damping ``b_c``.

    ``b_c`` may be a scalar or an array of shape ``(nb,)``; the result is ``(nw,)`` or
    ``(nb, nw)``. ``inf`` where the bound does not bind, ``-inf`` where ``b_c`` alone fails.
    """
    L = impedance_bound(Y)
    b = np.asarray(b_c, dtype=float)
    return largest_gain(L, b[..., None] if b.ndim else b, sample_time / 2.0, _half_cot(w, sample_time))


@dataclass(frozen=True)
class ImpedanceDesign:
    """Result of :func:`design_impedance`.

    Attributes
    ----------
    b_c : float
        The chosen coupling damping, N·s/m.
    kc_max : float
        Largest coupling stiffness meeting eq. (9) at every grid frequency, N/m (``0`` and
        ``feasible = False`` if none does).
    w_bind : float
        Grid frequency where the bound binds (rad/s).
    feasible : bool
        Whether any ``k_c >= 0`` meets the bound with this ``b_c``.
    wmin, n : float, int
        The grid: ``n`` log-spaced points from ``wmin`` up to Nyquist.
    """

    b_c: float
    kc_max: float
    w_bind: float
    feasible: bool
    wmin: float
    n: int


def _positive(name, value, unit, *, allow_zero=False):
    try:
        x = float(value)
    except (TypeError, ValueError):
        raise ValueError(f"{name} must be a number ({unit}), got {value!r}") from None
    if not math.isfinite(x) or x < 0 or (x == 0 and not allow_zero):
        raise ValueError(f"{name} must be a finite {'non-negative' if allow_zero else 'positive'} number ({unit}), got {value!r}")
    return x


def design_impedance(device: Device, b_c: float, wmin: float = 1.0, n: int = 10_000) -> ImpedanceDesign:
    """Largest ``k_c`` for which eq. (9) holds at every frequency of the grid.

    Parameters
    ----------
    device : Device
    b_c : float
        Coupling damping in N·s/m, ``>= 0``.
    wmin : float
        Lowest grid frequency in rad/s (default 1 rad/s); the grid runs up to Nyquist.
    n : int
        Grid points.
    """
    b_c = _positive("b_c", b_c, "N·s/m", allow_zero=True)
    w = frequency_grid(device.sample_time, wmin, n)
    lim = kc_limits(discrete_admittance(device, w), w, device.sample_time, b_c)
    i = int(np.argmin(lim))
    kc = float(lim[i])
    feasible = kc >= 0
    return ImpedanceDesign(b_c=b_c, kc_max=max(kc, 0.0) if feasible else 0.0, w_bind=float(w[i]),
                           feasible=bool(feasible), wmin=float(wmin), n=int(n))


def impedance_boundary(device: Device, b_c, wmin: float = 1.0, n: int = 2000) -> np.ndarray:
    """The feasible region of ``(k_c, b_c)``: for each ``b_c`` the largest ``k_c`` (N/m).

    The region is ``{(k_c, b_c): 0 <= k_c <= boundary(b_c)}``; ``nan`` where no ``k_c`` works.
    """
    b = np.atleast_1d(np.asarray(b_c, dtype=float))
    w = frequency_grid(device.sample_time, wmin, n)
    kc = kc_limits(discrete_admittance(device, w), w, device.sample_time, b).min(axis=-1)
    return np.where(kc >= 0, kc, np.nan)


def impedance_Yp(Y, Zc, Ze) -> np.ndarray:
    """Admittance presented to the human, eq. (10), for an environment impedance ``Z_e``."""
    Y = np.asarray(Y, dtype=complex)
    Zc, Ze = np.asarray(Zc, dtype=complex), np.asarray(Ze, dtype=complex)
    p = Y[..., 0, 1] * Y[..., 1, 0]
    return Y[..., 0, 0] - p * Ze / (1.0 + (Y[..., 1, 1] + 1.0 / Zc) * Ze)


def impedance_zwidth(Y, Zc):
    """``(Z_min, Z_max)`` of the impedance display, eqs. (11) and (12), each ``(nw,)``."""
    Y = np.asarray(Y, dtype=complex)
    Zc = np.asarray(Zc, dtype=complex)
    Z_min = 1.0 / Y[..., 0, 0]
    y22 = Y[..., 1, 1] + 1.0 / Zc
    Z_max = y22 / (Y[..., 0, 0] * y22 - Y[..., 0, 1] * Y[..., 1, 0])
    return Z_min, Z_max


# ----------------------------------------------------------------------------------------------
# Admittance display
# ----------------------------------------------------------------------------------------------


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
        object.__setattr__(self, "k_p", _positive("k_p", self.k_p, "N/m", allow_zero=True))
        object.__setattr__(self, "k_d", _positive("k_d", self.k_d, "N·s/m", allow_zero=True))
        if self.k_p == 0 and self.k_d == 0:
            raise ValueError("k_p and k_d cannot both be zero (there would be no position loop)")

    def gain(self, w, sample_time: float) -> np.ndarray:
        """``K_d(z)`` of eq. (30) at ``z = exp(j w T)``, shape ``(nw,)``."""
        return SpringDamperCoupling(self.k_p, self.k_d).impedance(w, sample_time)


def admittance_display(Y, Fm, Kd) -> np.ndarray:
    """The alternate hybrid matrix ``G`` of the admittance display, eq. (14).

    Closing ``F_d = K_d (v_d - v_com)`` (eq. 13) on the device admittance ``Y`` of eq. (2) and
    the measured-force response ``Fm = [F_meas/F_h, F_meas/F_d]``:

    .. math::

        [v_h, F_{meas}]^T = G\\,[F_h, -v_{com}]^T, \\quad D = 1 + K_d Y_{22},

        G_{11} = Y_{11} - Y_{12} K_d Y_{21}/D, \\; G_{12} = Y_{12} K_d / D,\\;
        G_{21} = M_1 - M_2 K_d Y_{21}/D, \\; G_{22} = M_2 K_d / D.

    Shapes: ``Y`` ``(nw, 2, 2)``, ``Fm`` ``(nw, 2)``, ``Kd`` ``(nw,)``; returns ``(nw, 2, 2)``.
    """
    Y = np.asarray(Y, dtype=complex)
    Fm = np.asarray(Fm, dtype=complex)
    Kd = np.asarray(Kd, dtype=complex)
    if Y.shape[-2:] != (2, 2) or Fm.shape != Y.shape[:-2] + (2,) or Kd.shape != Y.shape[:-2]:
        raise ValueError(
            f"Y must be (nw, 2, 2), Fm (nw, 2) and Kd (nw,), got {Y.shape}, {Fm.shape} and {Kd.shape}"
        )
    D = 1.0 + Kd * Y[..., 1, 1]
    G = np.empty_like(Y)
    G[..., 0, 0] = Y[..., 0, 0] - Y[..., 0, 1] * Kd * Y[..., 1, 0] / D
    G[..., 0, 1] = Y[..., 0, 1] * Kd / D
    G[..., 1, 0] = Fm[..., 0] - Fm[..., 1] * Kd * Y[..., 1, 0] / D
    G[..., 1, 1] = Fm[..., 1] * Kd / D
    return G


def _display_G(device: Device, controller: PDController, w, element=0, sign=+1.0):
    T = device.sample_time
    return admittance_display(
        discrete_admittance(device, w),
        discrete_measured_force(device, w, element, sign),
        controller.gain(w, T),
    )


def admittance_interface(G, ZcA) -> np.ndarray:
    """The haptic interface of eq. (19): ``G`` with ``G22 + Z_cA``; ``(nw, 2, 2)``."""
    return _with_p22(G, ZcA, "G", "ZcA")


def admittance_bound(G) -> np.ndarray:
    """Right-hand side of eq. (21): the lower bound on ``Re Z_cA``, shape ``(nw,)``."""
    return p22_bound(G)


@dataclass(frozen=True)
class AdmittanceDesign:
    """Result of :func:`design_admittance` along a fixed ratio ``b_c / m_c``.

    Attributes
    ----------
    ratio : float
        ``b_c / m_c`` in 1/s.
    mc_min, bc_min : float
        Smallest coupling mass (kg) meeting eq. (21) on the grid, and ``ratio * mc_min``.
    w_bind : float
        Grid frequency where the bound binds (rad/s).
    feasible : bool
        ``False`` if no finite mass meets the bound (e.g. ``Re G11 <= 0`` somewhere).
    wmin, n : float, int
        The grid.
    """

    ratio: float
    mc_min: float
    bc_min: float
    w_bind: float
    feasible: bool
    wmin: float
    n: int


def mc_requirements(G, w, sample_time: float, ratio: float) -> np.ndarray:
    """Per-frequency smallest ``m_c`` meeting eq. (21) with ``b_c = ratio * m_c``, ``(nw,)``.

    Along a fixed ratio ``r``, ``Z_cA = m_c / (α - jβ)`` with ``α = 1/r + T/2`` and
    ``β = (T/2)cot(ωT/2)``, so ``Re Z_cA = m_c α/(α² + β²)`` is linear in ``m_c`` and the
    requirement is ``L (α² + β²)/α`` (0 where the bound is negative, ``inf`` where it is
    infinite).
    """
    L = admittance_bound(G)
    beta = _half_cot(w, sample_time)
    with np.errstate(all="ignore"):  # a tiny ratio overflows alpha**2 to inf: then no finite mass works
        alpha = np.float64(1.0) / ratio + sample_time / 2.0
        req = L * (alpha**2 + beta**2) / alpha
    return np.where(L <= 0, 0.0, req)


def design_admittance(
    device: Device, controller: PDController, ratio: float, wmin: float = 1.0, n: int = 10_000,
    element: int = 0, sign: float = +1.0,
) -> AdmittanceDesign:
    """Smallest ``m_c`` (with ``b_c = ratio m_c``) meeting eq. (21) at every grid frequency.

    Parameters
    ----------
    device : Device
    controller : PDController
        The position loop of eq. (30).
    ratio : float
        ``b_c / m_c`` in 1/s (the paper's two pairs both have 50 1/s).
    wmin : float
        Lowest grid frequency, rad/s. The bound of eq. (21) does not vanish as ``ω -> 0`` while
        ``Re Z_cA`` of a series mass–damper does (as ``ω²``), so the answer grows as
        ``1/wmin²`` once ``wmin`` is low enough: the choice of ``wmin`` is part of the design.
    n : int
        Grid points.
    element, sign : int, float
        The reading of eq. (27) for ``F_meas`` (see :func:`hapticlib.device.measured_force_row`).
    """
    ratio = _positive("ratio", ratio, "1/s")
    w = frequency_grid(device.sample_time, wmin, n)
    req = mc_requirements(_display_G(device, controller, w, element, sign), w, device.sample_time, ratio)
    i = int(np.argmax(req))
    mc = float(req[i])
    feasible = math.isfinite(mc)
    return AdmittanceDesign(ratio=ratio, mc_min=mc, bc_min=ratio * mc, w_bind=float(w[i]),
                            feasible=feasible, wmin=float(wmin), n=int(n))


def admittance_boundary(
    device: Device, controller: PDController, b_c, wmin: float = 1.0, n: int = 2000,
    element: int = 0, sign: float = +1.0,
) -> np.ndarray:
    """The feasible region of ``(m_c, b_c)``: for each ``b_c`` the smallest ``m_c`` (kg).

    For fixed ``b_c``, ``Re Z_cA`` increases with ``m_c``; with ``x = 1/m_c`` it has the form of
    :func:`largest_gain` (``c0 = 1/b_c``). The region is ``{m_c >= boundary(b_c)}``; ``nan``
    where no mass works.
    """
    b = np.atleast_1d(np.asarray(b_c, dtype=float))
    w = frequency_grid(device.sample_time, wmin, n)
    L = admittance_bound(_display_G(device, controller, w, element, sign))
    T = device.sample_time
    pmax = largest_gain(L, 1.0 / b[:, None], T / 2.0, _half_cot(w, T)).min(axis=-1)
    with np.errstate(divide="ignore"):
        return np.where(pmax > 0, 1.0 / pmax, np.nan)


def admittance_Yp(G, ZcA, Ye) -> np.ndarray:
    """Admittance presented to the human, eq. (22), for an environment admittance ``Y_e``."""
    G = np.asarray(G, dtype=complex)
    ZcA, Ye = np.asarray(ZcA, dtype=complex), np.asarray(Ye, dtype=complex)
    p = G[..., 0, 1] * G[..., 1, 0]
    return G[..., 0, 0] - p * Ye / (1.0 + (G[..., 1, 1] + ZcA) * Ye)


def admittance_zwidth(G, ZcA):
    """``(Z_min, Z_max)`` of the admittance display, eqs. (23) and (24), each ``(nw,)``."""
    G = np.asarray(G, dtype=complex)
    g22 = G[..., 1, 1] + np.asarray(ZcA, dtype=complex)
    Z_min = g22 / (G[..., 0, 0] * g22 - G[..., 0, 1] * G[..., 1, 0])
    Z_max = 1.0 / G[..., 0, 0]
    return Z_min, Z_max


# ----------------------------------------------------------------------------------------------
# Figures read off the impedance range, and one-call reports (what the CLI prints)
# ----------------------------------------------------------------------------------------------


@dataclass(frozen=True)
class ZWidthFigures:
    """What a user reads off the impedance range at the lowest grid frequency ``w0``.

    ``k_max = w0 |Z_max(w0)|`` (N/m): the stiffness of a rigid virtual object as felt;
    ``b_min = Re Z_min(w0)`` (N·s/m) and ``m_min = Im Z_min(w0) / w0`` (kg): the damping and
    inertia felt in free motion.
    """

    w0: float
    k_max: float
    b_min: float
    m_min: float


def zwidth_figures(w, Z_min, Z_max) -> ZWidthFigures:
    """:class:`ZWidthFigures` from the impedance range on the grid ``w`` (first point)."""
    w0 = float(np.asarray(w)[0])
    zmin0, zmax0 = complex(np.asarray(Z_min)[0]), complex(np.asarray(Z_max)[0])
    return ZWidthFigures(w0=w0, k_max=w0 * abs(zmax0), b_min=zmin0.real, m_min=zmin0.imag / w0)


@dataclass(frozen=True)
class ImpedanceReport:
    """Stability verdict and impedance range of an impedance display with a given coupling."""

    coupling: SpringDamperCoupling
    unconditionally_stable: bool
    worst_margin_w: float
    figures: ZWidthFigures
    wmin: float
    n: int


def impedance_report(device: Device, coupling: SpringDamperCoupling, wmin: float = 1.0, n: int = 10_000) -> ImpedanceReport:
    """Llewellyn verdict of eq. (7) on the grid and the Z-width figures (eqs. 11, 12)."""
    w = frequency_grid(device.sample_time, wmin, n)
    Y = discrete_admittance(device, w)
    Zc = coupling.impedance(w, device.sample_time)
    res = llewellyn(impedance_interface(Y, Zc))
    slack = kc_limits(Y, w, device.sample_time, coupling.b_c) - coupling.k_c
    return ImpedanceReport(
        coupling=coupling,
        unconditionally_stable=bool(res.all),
        worst_margin_w=float(w[int(np.argmin(slack))]),
        figures=zwidth_figures(w, *impedance_zwidth(Y, Zc)),
        wmin=float(wmin),
        n=int(n),
    )


@dataclass(frozen=True)
class AdmittanceReport:
    """Stability verdict and impedance range of an admittance display with a given coupling."""

    controller: PDController
    coupling: MassDamperCoupling
    unconditionally_stable: bool
    figures: ZWidthFigures
    wmin: float
    n: int


def admittance_report(
    device: Device, controller: PDController, coupling: MassDamperCoupling, wmin: float = 1.0, n: int = 10_000
) -> AdmittanceReport:
    """Llewellyn verdict of eq. (19) on the grid and the Z-width figures (eqs. 23, 24)."""
    w = frequency_grid(device.sample_time, wmin, n)
    G = _display_G(device, controller, w)
    ZcA = coupling.impedance(w, device.sample_time)
    res = llewellyn(admittance_interface(G, ZcA))
    return AdmittanceReport(
        controller=controller,
        coupling=coupling,
        unconditionally_stable=bool(res.all),
        figures=zwidth_figures(w, *admittance_zwidth(G, ZcA)),
        wmin=float(wmin),
        n=int(n),
    )
