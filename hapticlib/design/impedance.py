"""The impedance display: virtual coupling design and impedance range (section IV, eqs. 3–12).

The coupling ``Z_ci`` of eq. (4) is a shunt element: it adds ``1/Z_ci`` to ``Y22`` of the
device admittance (eq. 7), and Llewellyn's criteria give the design bound of eq. (9) on
``Re(1/Z_ci)``. The impedance range is bounded by ``Z_min = 1/Y11`` (eq. 11) and ``Z_max`` of
eq. (12).

**Design in closed form.** At each frequency ``Re(1/Z_ci)`` has the form
``Re 1/(c0 + a x + j c x)`` with the gain ``x = k_c >= 0``, ``c0 = b_c`` and, on
``z = e^{jωT}``, ``T z/(z-1) = T/2 - j (T/2)\\cot(ωT/2)``: so ``a = T/2`` and
``|c| = (T/2)\\cot(ωT/2)``. This real part decreases monotonically in ``x``, so the bound
``L(ω)`` of eq. (9) is met iff ``x`` is below the larger root of a quadratic
(:func:`hapticlib.design.couplings.largest_gain`). The design is the minimum of that root over
the frequency grid: exact on the grid, no iteration.

**A filtered damper** (:mod:`hapticlib.design.velocity`). Where the coupling's damper
multiplies a filtered velocity ``v_f = H(z) v_d``, the step rules of eqs. (5) and (6) give
``F = k_c Δx + b_c (v_f - v_e)`` with ``Δx = T z/(z - 1) (v_d - v_e)``: the coupling is no
longer one impedance between ``v_d`` and ``v_e`` but

.. math::

    F = Z_d(z)\\, v_d - Z_c(z)\\, v_e, \\qquad Z_d = k_c \\frac{T z}{z - 1} + b_c H(z), \\qquad
    Z_c = k_c \\frac{T z}{z - 1} + b_c ,

the spring on the encoder's position and the damper on ``H v_d`` for the device, eq. (4) for
the environment. With ``F_d = F_e = F`` and the device's ``-v_d = Y_21 F_h + Y_22 F_d``, the
haptic interface (``[v_h, -v_e]`` per ``[F_h, F_e]``) is

.. math::

    Y' = \\begin{bmatrix} Y_{11} & Y_{12} \\\\ r Y_{21} & r Y_{22} + 1/Z_c \\end{bmatrix},
    \\qquad r = Z_d / Z_c ,

which is eq. (7) for ``H = 1`` (:func:`impedance_interface`). Llewellyn's conditions on ``Y'``
are eq. (9) with ``Y_21, Y_22`` scaled by ``r``: ``Re(1/Z_c) >= p22_bound(Y~)``,
``Y~ = [[Y11, Y12], [r Y21, r Y22]]``, and ``r`` depends on ``k_c``, so the largest ``k_c`` is
found at each frequency by a scan and a bisection (:func:`kc_bound`) instead of the
closed form. ``r`` has the poles of ``H`` (inside the unit circle) and the zero of ``Z_c``
(``z = b_c/(b_c + k_c T)``, inside): the filter adds no pole that breaks Llewellyn's
precondition.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import ClassVar

import numpy as np

from .. import _checks
from ..errors import InputError
from ..model.device import Device
from ..model.kinds import check_device
from ..model.twoport import p22_bound, p22_bound_interval, with_p22
from ..model.zdomain import half_cot, rectangular_integrator
from ._precision import certify
from .bounds import GridBound
from .couplings import SpringDamperCoupling, largest_gain
from .delayed import delayed_twoport
from .velocity import velocity_filter

__all__ = [
    "impedance_interface",
    "device_side_impedance",
    "impedance_bound",
    "kc_limits",
    "KcBound",
    "kc_bound",
    "impedance_boundary",
    "impedance_Yp",
    "impedance_zwidth",
]


def impedance_interface(Y, Zc, Zd=None) -> np.ndarray:
    """The haptic interface admittance of eq. (7): ``Y`` with ``Y22 + 1/Z_ci``; ``(nw, 2, 2)``.

    With ``Zd`` (the coupling as the device sees it, :func:`device_side_impedance`: a filtered
    damper) the interface of the module docstring, ``Y21`` and ``Y22`` times ``r = Zd/Zc``."""
    Zc = _checks.array("Zc", Zc, dtype=complex)
    if Zd is None:
        return with_p22(Y, 1.0 / Zc, "Y", "Zc")
    Y = _checks.array("Y", Y, shape=(2, 2), dtype=complex)
    r = np.asarray(Zd, dtype=complex) / Zc
    out = Y.copy()
    out[..., 1, 0] = r * Y[..., 1, 0]
    out[..., 1, 1] = r * Y[..., 1, 1] + 1.0 / Zc
    return out


def device_side_impedance(coupling, w, sample_time: float, velocity=None) -> np.ndarray:
    """``Z_d = k_c T z/(z - 1) + b_c H(z)``: the spring-damper as the device's velocity sees it
    when the damper uses the filtered velocity ``H(z) v_d`` (module docstring); ``(nw,)``. The
    first difference (``H = 1``) gives eq. (4), :meth:`SpringDamperCoupling.impedance`."""
    _checks.instance("coupling", coupling, SpringDamperCoupling)
    vf = velocity_filter(velocity)
    if vf.is_difference:
        return coupling.impedance(w, sample_time)
    return coupling.k_c * rectangular_integrator(w, sample_time) + coupling.b_c * vf.response(
        w, sample_time
    )


def impedance_bound(Y) -> np.ndarray:
    """Right-hand side of eq. (9): the lower bound on ``Re(1/Z_ci)``, shape ``(nw,)``."""
    return p22_bound(Y)


def kc_limits(Y, w, sample_time: float, b_c) -> np.ndarray:
    """Per-frequency largest ``k_c`` meeting eq. (9) for damping ``b_c``.

    ``b_c`` may be a scalar or an array of shape ``(nb,)``; the result is ``(nw,)`` or
    ``(nb, nw)``. ``inf`` where the bound does not bind, ``-inf`` where ``b_c`` alone fails.
    """
    sample_time = _checks.number("sample_time", sample_time, "s", positive=True)
    L = impedance_bound(Y)
    b = np.asarray(b_c, dtype=float)
    if not np.all(np.isfinite(b)) or np.any(b < 0):
        raise InputError(f"b_c must be finite and >= 0 N·s/m, got {b_c!r}")
    return largest_gain(
        L, b[..., None] if b.ndim else b, sample_time / 2.0, half_cot(w, sample_time)
    )


@dataclass(frozen=True, kw_only=True)
class KcBound(GridBound):
    """Result of :func:`kc_bound`.

    The grid's fields are :class:`~hapticlib.design.bounds.GridBound`'s (``w_bind``,
    ``feasible``, ``wmin``, ``n``, ``model``, ``uncertainty``, ``converged``,
    ``certified_from``); the answer's are these.

    Attributes
    ----------
    b_c : float
        The chosen coupling damping, N·s/m.
    kc_max : float
        Largest coupling stiffness meeting eq. (9) at every grid frequency, N/m (``0`` and
        ``feasible = False`` if none does).
    """

    b_c: float
    kc_max: float
    equation: ClassVar[str] = "eq. (9)"  # the bound's, as the paper numbers it

    @property
    def value(self) -> float:
        """The bound's answer, ``kc_max`` (N/m)."""
        return self.kc_max


def kc_bound(
    device: Device,
    b_c: float,
    wmin: float = 1.0,
    n: int = 10_000,
    model: str = "eq2",
    *,
    delay=None,
    velocity=None,
    lag=None,
) -> KcBound:
    """Largest ``k_c`` for which eq. (9) holds at every frequency of the grid: the paper's
    *bound* on a discrete model, not a verified design (a bound, hence the name;
    :func:`hapticlib.verify.checked.impedance_design` is the design, checked in the exact
    sampled loop).

    Parameters
    ----------
    device : Device
    b_c : float
        Coupling damping in N·s/m, ``>= 0``.
    wmin : float
        Lowest grid frequency in rad/s (default 1 rad/s); the grid runs up to Nyquist.
    n : int
        Grid points.
    model : {"eq2", "sampled"}
        The discrete model of the device (:mod:`hapticlib.model.discretize`).
    delay : Latency or float, optional
        A latency at the actuator (samples): the two-port's actuator column is delayed
        (:func:`hapticlib.design.delayed.delayed_twoport`; a fraction of a sample on a chain's
        sampled model only). ``None``: no latency.
    velocity : VelocityFilter or str, optional
        The velocity the coupling's damper uses (:mod:`hapticlib.design.velocity`): with a
        filter (and ``b_c > 0``) the bound is Llewellyn's on the interface of the module
        docstring, solved for ``k_c`` at each frequency. ``None``: the first difference.
    lag : float, optional
        An electrical lag of the actuator, s, in the actuator column
        (:func:`~hapticlib.design.delayed.delayed_twoport`; a chain's sampled model only).
    """
    b_c = _checks.number("b_c", b_c, "N·s/m", nonnegative=True)
    device = check_device(device)
    w = device.grid(wmin, n)
    Y = delayed_twoport(device, w, measured_force=False, model=model, delay=delay, lag=lag)[0]
    vf = velocity_filter(velocity)
    if b_c > 0 and not vf.is_difference:
        return _filtered_design(device, Y, w, b_c, vf, wmin, model)
    lim = kc_limits(Y, w, device.sample_time, b_c)
    T = device.sample_time
    i = int(np.argmin(lim))
    ends = [
        largest_gain(e, b_c, T / 2.0, half_cot(w, T))
        for e in p22_bound_interval(Y, rtol=device.accuracy)
    ]
    L = impedance_bound(Y)
    damper_fails = b_c > 0 and b_c * float(np.max(L)) > 1.0 - 1e-4
    lost = np.isneginf(np.minimum(*ends)).any()
    if damper_fails or (lost and device.stated_accuracy is None):
        # the damper alone may fail the bound somewhere (Re 1/Z_c <= 1/b_c, to the bound's digits):
        # no k_c >= 0 is certain to work (or only a vanishing one), whatever the digits elsewhere.
        # Where only a measurement's stated accuracy loses the bound, certify() below refuses the
        # grid instead: the answer is unknown, not "no coupling".
        return KcBound(
            b_c=b_c,
            kc_max=0.0,
            w_bind=float(w[int(np.argmax(L))]),
            feasible=False,
            wmin=float(wmin),
            n=int(w.size),
            model=model,
            uncertainty=0.0,
            converged=True,
            certified_from=float(w[0]),
        )
    u = certify(
        w, ends, largest=False, wmin=wmin, equation="eq. (9)", accuracy=device.stated_accuracy
    )
    kc = float(lim[i])
    feasible = kc >= 0
    return KcBound(
        b_c=b_c,
        kc_max=max(kc, 0.0) if feasible else 0.0,
        w_bind=float(w[i]),
        feasible=bool(feasible),
        wmin=float(wmin),
        n=int(w.size),
        model=model,
        uncertainty=u,
        converged=bool(i > 0 or not feasible),
        certified_from=float(w[0]),
    )


#: The filtered design's scan of ``k_c``, N/m: four points a decade (each frequency's limit is
#: then bisected between the last point that holds and the first that does not).
_KC_SCAN = np.geomspace(1e-6, 1e13, 77)
#: The bisection's relative width at which it stops.
_KC_RTOL = 1e-12


def _filtered_margin(Y, w, T, k, b_c, H, ends=False):
    """``Re(1/Z_c) - p22_bound(Y~)`` at each frequency for the stiffnesses ``k`` (``(nw,)``):
    >= 0 where Llewellyn's conditions hold on the filtered interface (module docstring); with
    ``ends`` the margins from each end of the bound's interval, ``(optimistic, pessimistic)``."""
    integ = rectangular_integrator(w, T)  # T z/(z - 1)
    Zc = b_c + k * integ
    r = (b_c * H + k * integ) / Zc
    Yt = Y.copy()
    Yt[:, 1, 0] = r * Y[:, 1, 0]
    Yt[:, 1, 1] = r * Y[:, 1, 1]
    c = np.real(1.0 / Zc)
    if not ends:
        return c - p22_bound(Yt)
    lo, hi = p22_bound_interval(Yt)
    return c - lo, c - hi


def _largest_holding(margin, nw: int) -> np.ndarray:
    """Each frequency's largest ``k_c`` from 0 up before ``margin(k) >= 0`` first fails: the
    scan :data:`_KC_SCAN`, then a bisection below the first failure; ``inf`` where it never
    fails on the scan, ``-inf`` where it fails at 0."""
    holds0 = margin(np.zeros(nw)) >= 0
    first = np.full(nw, -1)
    for j, k in enumerate(_KC_SCAN):
        fails = (margin(np.full(nw, k)) < 0) & (first < 0)
        first[fails] = j
    out = np.full(nw, np.inf)
    out[~holds0] = -np.inf
    todo = holds0 & (first >= 0)
    lo = np.where(first > 0, _KC_SCAN[np.maximum(first - 1, 0)], 0.0)
    hi = _KC_SCAN[np.maximum(first, 0)]
    for _ in range(200):
        open_ = todo & (hi - lo > _KC_RTOL * hi)
        if not open_.any():
            break
        mid = np.where(lo > 0, np.sqrt(lo * hi), 0.5 * hi)
        ok = margin(mid) >= 0
        lo = np.where(open_ & ok, mid, lo)
        hi = np.where(open_ & ~ok, mid, hi)
    out[todo] = lo[todo]
    return out


def _filtered_design(device, Y, w, b_c, vf, wmin, model) -> KcBound:
    """Eq. (9) with a filtered damper (module docstring): the largest ``k_c`` at each frequency
    by :func:`_largest_holding`, the minimum over the grid, and its uncertainty from the
    bound's interval (:func:`hapticlib.design._precision.certify`)."""
    T = device.sample_time
    H = vf.response(w, T)
    nw = w.size
    lim = _largest_holding(lambda k: _filtered_margin(Y, w, T, k, b_c, H), nw)
    i = int(np.argmin(lim))
    kc = float(lim[i])
    if not kc >= 0 or not np.isfinite(kc) and kc < 0:
        return KcBound(
            b_c=b_c,
            kc_max=0.0,
            w_bind=float(w[i]),
            feasible=False,
            wmin=float(wmin),
            n=int(nw),
            model=model,
            uncertainty=0.0,
            converged=True,
            certified_from=float(w[0]),
        )
    ends = [
        _largest_holding(lambda k, e=e: _filtered_margin(Y, w, T, k, b_c, H, ends=True)[e], nw)
        for e in (0, 1)
    ]
    u = certify(
        w, ends, largest=False, wmin=wmin, equation="eq. (9)", accuracy=device.stated_accuracy
    )
    return KcBound(
        b_c=b_c,
        kc_max=kc,
        w_bind=float(w[i]),
        feasible=True,
        wmin=float(wmin),
        n=int(nw),
        model=model,
        uncertainty=u,
        converged=bool(i > 0),
        certified_from=float(w[0]),
    )


def impedance_boundary(
    device: Device, b_c, wmin: float = 1.0, n: int = 2000, model: str = "eq2"
) -> np.ndarray:
    """The feasible region of ``(k_c, b_c)``: for each ``b_c`` the largest ``k_c`` (N/m).

    The region is ``{(k_c, b_c): 0 <= k_c <= boundary(b_c)}``; ``nan`` where no ``k_c`` works.
    """
    b = np.atleast_1d(np.asarray(b_c, dtype=float))
    device = check_device(device)
    w = device.grid(wmin, n)
    Y = device.twoport(w, measured_force=False, model=model)[0]
    kc = kc_limits(Y, w, device.sample_time, b).min(axis=-1)
    T = device.sample_time
    certify(
        w,
        [
            largest_gain(e, b[:, None], T / 2.0, half_cot(w, T))
            for e in p22_bound_interval(Y, rtol=device.accuracy)
        ],
        largest=False,
        wmin=wmin,
        equation="eq. (9)",
        accuracy=device.stated_accuracy,
    )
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
