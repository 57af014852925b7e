"""The admittance display: virtual coupling design and impedance range (section IV, eqs. 13–24).

A PD position loop ``K_d(z)`` of eq. (30) closes around the device; with the measured force
``F_meas`` the display becomes the alternate hybrid two-port ``G`` of eq. (14). The series
coupling ``Z_cA`` of eq. (16) adds to ``G22`` (eq. 19), and eq. (21) bounds ``Re Z_cA``. The
impedance range is bounded by ``Z_min`` of eq. (23) and ``Z_max = 1/G11`` (eq. 24).

**Design in closed form.** With ``x = 1/m_c`` and ``c0 = 1/b_c``, ``Re Z_cA`` has the form
of :func:`hapticlib.design.couplings.largest_gain` at each frequency; along a fixed ratio
``b_c/m_c`` it is linear in ``m_c`` (:func:`mc_requirements`). Both designs are exact on the
grid.

**A filtered PD loop** (:mod:`hapticlib.design.velocity`). Where the loop's damper ``k_d``
multiplies a filtered velocity ``H(z) v_d``, eq. (30) as implemented is
``F_d = K_v(z) v_d - K_d(z) v_com`` with ``K_v = k_p T z/(z - 1) + k_d H(z)`` on the device's
velocity and eq. (30)'s ``K_d`` on the command: ``G`` of eq. (14) takes ``K_v`` inside the loop
(``D = 1 + K_v Y22``, ``G11``, ``G21``) and ``K_d`` on the commanded velocity (``G12``,
``G22``) (:func:`admittance_display`). The coupling still adds ``Z_cA`` to ``G22``, so eq. (21)
and its closed-form design are unchanged, on the filtered ``G``.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import ClassVar

import numpy as np

from .. import _checks
from ..errors import InputError
from ..model.chain import input_matrix, state_matrix
from ..model.device import Device
from ..model.kinds import check_device
from ..model.twoport import ENTRY_RTOL, p22_bound, p22_bound_interval, with_p22
from ..model.zdomain import half_cot
from ._precision import certify
from .bounds import GridBound
from .couplings import PDController, largest_gain
from .delayed import delayed_realization, delayed_twoport, lagged_actuator, lagged_realization
from .velocity import velocity_filter

#: 1/s: the ratios b_c/m_c a design accepts (beyond, the design is 0 or infinite).
RATIO_RANGE = (1e-3, 1e6)

__all__ = [
    "admittance_display",
    "display_G",
    "admittance_interface",
    "admittance_bound",
    "mc_requirements",
    "McBound",
    "mc_bound",
    "admittance_boundary",
    "admittance_Yp",
    "admittance_zwidth",
    "display_poles",
]


def admittance_display(Y, Fm, Kd, Kv=None) -> np.ndarray:
    """The alternate hybrid matrix ``G`` of the admittance display, eq. (14).

    Closing ``F_d = K_d (v_d - v_com)`` (eq. 13) on the device admittance ``Y`` of eq. (2) and
    the measured-force response ``Fm = [F_meas/F_h, F_meas/F_d]``:

    .. math::

        [v_h, F_{meas}]^T = G\\,[F_h, -v_{com}]^T, \\quad D = 1 + K_d Y_{22},

        G_{11} = Y_{11} - Y_{12} K_d Y_{21}/D, \\; G_{12} = Y_{12} K_d / D,\\;
        G_{21} = M_1 - M_2 K_d Y_{21}/D, \\; G_{22} = M_2 K_d / D.

    Shapes: ``Y`` ``(nw, 2, 2)``, ``Fm`` ``(nw, 2)``, ``Kd`` ``(nw,)``; returns ``(nw, 2, 2)``.

    ``Kv`` (optional, ``(nw,)``): the loop's gain on the device's velocity where it differs
    from the gain on the command (a filtered damper, module docstring): it replaces ``K_d`` in
    ``D``, ``G11`` and ``G21``.
    """
    Y = _checks.array("Y", Y, shape=(2, 2), dtype=complex)
    Fm = _checks.array("Fm", Fm, dtype=complex)
    Kd = _checks.array("Kd", Kd, dtype=complex)
    Kv = Kd if Kv is None else _checks.array("Kv", Kv, dtype=complex)
    if Fm.shape != Y.shape[:-2] + (2,) or Kd.shape != Y.shape[:-2] or Kv.shape != Kd.shape:
        raise InputError(
            f"Y must be (nw, 2, 2), Fm (nw, 2) and Kd (nw,), got {Y.shape}, {Fm.shape} and "
            f"{Kd.shape}"
        )
    D = 1.0 + Kv * Y[..., 1, 1]
    G = np.empty_like(Y)
    G[..., 0, 0] = Y[..., 0, 0] - Y[..., 0, 1] * Kv * Y[..., 1, 0] / D
    G[..., 0, 1] = Y[..., 0, 1] * Kd / D
    G[..., 1, 0] = Fm[..., 0] - Fm[..., 1] * Kv * Y[..., 1, 0] / D
    G[..., 1, 1] = Fm[..., 1] * Kd / D
    return G


def admittance_display_error(Y, Fm, Kd, rtol: float = ENTRY_RTOL, Kv=None) -> np.ndarray:
    """Absolute error of each entry of :func:`admittance_display`'s ``G``, ``(nw, 2, 2)``, when
    ``Y``, ``Fm`` and ``K_d`` are known to relative ``rtol``: ``G11`` and ``G21`` are
    differences of terms that grow as the frequency falls, and lose what they cancel."""
    Y = _checks.array("Y", Y, shape=(2, 2), dtype=complex)
    Fm, Kd = np.asarray(Fm, dtype=complex), np.asarray(Kd, dtype=complex)
    Kv = Kd if Kv is None else np.asarray(Kv, dtype=complex)
    D = 1.0 + Kv * Y[..., 1, 1]
    t = Kv * Y[..., 1, 0] / D
    E = np.empty(Y.shape, dtype=float)
    E[..., 0, 0] = np.abs(Y[..., 0, 0]) + np.abs(Y[..., 0, 1] * t)
    E[..., 0, 1] = np.abs(Y[..., 0, 1] * Kd / D)
    E[..., 1, 0] = np.abs(Fm[..., 0]) + np.abs(Fm[..., 1] * t)
    E[..., 1, 1] = np.abs(Fm[..., 1] * Kd / D)
    return 4.0 * rtol * E  # each term carries the error of its two or three factors


def display_G(
    device: Device,
    controller: PDController,
    w,
    model: str = "eq2",
    with_error: bool = False,
    *,
    delay=None,
    velocity=None,
    lag=None,
):
    """``G`` of eq. (14) for a device and a PD loop on the grid ``w``, ``(nw, 2, 2)``; ``model`` is
    the discrete model of the device (:mod:`hapticlib.model.discretize`). With ``with_error``,
    ``(G, error)`` (:func:`admittance_display_error`). ``delay`` and ``lag`` (s): a latency and
    an electrical lag at the actuator, inside the PD loop
    (:func:`hapticlib.design.delayed.delayed_twoport`); ``velocity``: the loop's damper on a
    filtered velocity (module docstring)."""
    device = check_device(device)
    _checks.instance("controller", controller, PDController)
    Y, Fm = delayed_twoport(device, w, model=model, delay=delay, lag=lag)
    T = device.sample_time
    Kd = controller.gain(w, T)
    vf = velocity_filter(velocity)
    Kv = None
    if not vf.is_difference and controller.k_d > 0:
        Kv = Kd + controller.k_d * (vf.response(w, T) - 1.0)
    G = admittance_display(Y, Fm, Kd, Kv)
    if not with_error:
        return G
    return G, admittance_display_error(Y, Fm, Kd, device.accuracy, Kv)


def admittance_interface(G, ZcA) -> np.ndarray:
    """The haptic interface of eq. (19): ``G`` with ``G22 + Z_cA``; ``(nw, 2, 2)``."""
    return with_p22(G, ZcA, "G", "ZcA")


def admittance_bound(G) -> np.ndarray:
    """Right-hand side of eq. (21): the lower bound on ``Re Z_cA``, shape ``(nw,)``."""
    return p22_bound(G)


@dataclass(frozen=True, kw_only=True)
class McBound(GridBound):
    """Result of :func:`mc_bound` along a fixed ratio ``b_c / m_c``.

    The grid's fields are :class:`~hapticlib.design.bounds.GridBound`'s (``w_bind``,
    ``feasible``, ``wmin``, ``n``, ``model``, ``uncertainty``, ``converged``,
    ``certified_from``); the answer's are these.

    Attributes
    ----------
    ratio : float
        ``b_c / m_c`` in 1/s.
    mc_min, bc_min : float
        Smallest coupling mass (kg) meeting eq. (21) on the grid, and ``ratio * mc_min``.
    """

    ratio: float
    mc_min: float
    bc_min: float
    equation: ClassVar[str] = "eq. (21)"  # the bound's, as the paper numbers it

    @property
    def value(self) -> float:
        """The bound's answer, ``mc_min`` (kg)."""
        return self.mc_min


def mc_requirements(G, w, sample_time: float, ratio: float) -> np.ndarray:
    """Per-frequency smallest ``m_c`` meeting eq. (21) with ``b_c = ratio * m_c``, ``(nw,)``.

    Along a fixed ratio ``r``, ``Z_cA = m_c / (α - jβ)`` with ``α = 1/r + T/2`` and
    ``β = (T/2)cot(ωT/2)``, so ``Re Z_cA = m_c α/(α² + β²)`` is linear in ``m_c`` and the
    requirement is ``L (α² + β²)/α`` (0 where the bound is negative, ``inf`` where it is
    infinite).
    """
    return _requirement(admittance_bound(G), w, sample_time, ratio)


def _requirement(L, w, sample_time, ratio):
    beta = half_cot(w, sample_time)
    with np.errstate(
        all="ignore"
    ):  # a tiny ratio overflows alpha**2 to inf: then no finite mass works
        alpha = np.float64(1.0) / ratio + sample_time / 2.0
        req = L * (alpha**2 + beta**2) / alpha
    return np.where(L <= 0, 0.0, req)


def mc_bound(
    device: Device,
    controller: PDController,
    ratio: float,
    wmin: float = 1.0,
    n: int = 10_000,
    model: str = "eq2",
    *,
    delay=None,
    velocity=None,
    lag=None,
) -> McBound:
    """Smallest ``m_c`` (with ``b_c = ratio m_c``) meeting eq. (21) at every grid frequency:
    the paper's *bound* on a discrete model, not a verified design
    (:func:`hapticlib.verify.checked.admittance_design` is the design, checked in the exact
    sampled loop).

    Parameters
    ----------
    device : DeviceKind
        Any kind of device with a load cell (:mod:`hapticlib.model.kinds`); a chain's is its
        ``load_cell`` (eq. 27).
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
    model : {"eq2", "sampled"}
        The discrete model of the device (:mod:`hapticlib.model.discretize`).
    delay : Latency or float, optional
        A latency at the actuator (samples), inside the PD loop (:func:`display_G`).
    velocity, lag : optional
        The PD loop's damper on a filtered velocity, and an electrical lag of the actuator (s)
        (:func:`display_G`).
    """
    ratio = _checks.number("ratio", ratio, "1/s", positive=True)
    if not RATIO_RANGE[0] <= ratio <= RATIO_RANGE[1]:
        raise InputError(
            f"ratio must be from {RATIO_RANGE[0]:g} to {RATIO_RANGE[1]:g} 1/s (b_c/m_c: the "
            f"coupling's time constant from 1000 s to a microsecond), got {ratio!r}"
        )
    w = check_device(device).grid(wmin, n)
    G, err = display_G(
        device, controller, w, model, with_error=True, delay=delay, velocity=velocity, lag=lag
    )
    req = mc_requirements(G, w, device.sample_time, ratio)
    u = certify(
        w,
        [
            _requirement(e, w, device.sample_time, ratio)
            for e in p22_bound_interval(G, err, rtol=device.accuracy)
        ],
        largest=True,
        wmin=wmin,
        equation="eq. (21)",
        accuracy=device.stated_accuracy,
    )
    i = int(np.argmax(req))
    mc = float(req[i])
    feasible = math.isfinite(mc)
    return McBound(
        ratio=ratio,
        mc_min=mc,
        bc_min=ratio * mc,
        w_bind=float(w[i]),
        feasible=feasible,
        wmin=float(wmin),
        n=int(w.size),
        model=model,
        uncertainty=u,
        converged=bool(i > 0 or not feasible),
        certified_from=float(w[0]),
    )


def admittance_boundary(
    device: Device,
    controller: PDController,
    b_c,
    wmin: float = 1.0,
    n: int = 2000,
    model: str = "eq2",
) -> np.ndarray:
    """The feasible region of ``(m_c, b_c)``: for each ``b_c`` the smallest ``m_c`` (kg).

    For fixed ``b_c``, ``Re Z_cA`` increases with ``m_c``; with ``x = 1/m_c`` it has the form of
    :func:`largest_gain` (``c0 = 1/b_c``). The region is ``{m_c >= boundary(b_c)}``; ``nan``
    where no mass works.
    """
    b = np.atleast_1d(np.asarray(b_c, dtype=float))
    w = check_device(device).grid(wmin, n)
    G, err = display_G(device, controller, w, model, with_error=True)
    L = admittance_bound(G)
    T = device.sample_time
    pmax = largest_gain(L, 1.0 / b[:, None], T / 2.0, half_cot(w, T)).min(axis=-1)
    with np.errstate(divide="ignore"):
        certify(
            w,
            [
                largest_gain(e, 1.0 / b[:, None], T / 2.0, half_cot(w, T))
                for e in p22_bound_interval(G, err, rtol=device.accuracy)
            ],
            largest=False,
            wmin=wmin,
            equation="eq. (21)",
            accuracy=device.stated_accuracy,
        )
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


def display_poles(
    device: Device,
    controller: PDController,
    model: str = "eq2",
    *,
    delay=None,
    velocity=None,
    lag=None,
) -> np.ndarray:
    """The poles of the admittance display ``G(z)`` of eq. (14) (Llewellyn's precondition).

    ``G`` closes the PD loop of eq. (30) around the actuator column: its poles are those of the
    device two-port (``device.poles``) and the roots of ``1 + K_d(z) Y22(z)``, the eigenvalues of
    the closed loop of the actuator's realization (``device.actuator_realization``) with ``K_d``
    (``e_k = e_{k-1} + T u_k``, ``F_d = k_p e_k + k_d u_k``, ``u = v_d``). ``None`` for a device
    without a model (a measured response). ``delay``: a latency at the actuator, inside the PD
    loop (:func:`hapticlib.design.delayed.delayed_realization`; a fraction of a sample on a
    chain's sampled model only). ``lag`` (s): the actuator's electrical lag, and ``velocity`` the
    loop's damper on a filtered velocity, each with its states in the closed loop (a lag: a
    chain's sampled model only).
    """
    _checks.instance("controller", controller, PDController)
    device = check_device(device)
    realization = device.actuator_realization(model)
    if realization is None:
        return None
    tau = 0.0 if lag is None else _checks.number("actuator_lag", lag, "s", nonnegative=True)
    extra = []
    if tau > 0:
        if not isinstance(device, Device) or model != "sampled":
            raise InputError(
                f"an actuator lag ({tau:g} s) needs the chain's continuous model and the sampled "
                f"model; this is a {getattr(device, 'kind', 'device')} device on model {model}"
            )
        realization = lagged_realization(device, tau)
        extra = [np.exp(-device.sample_time / tau)]  # the lag's own pole in the two-port
    if delay is not None:
        plant = None
        if isinstance(device, Device) and model == "sampled":
            A0, b0 = (
                lagged_actuator(device, tau)
                if tau > 0
                else (state_matrix(device), input_matrix(device)[:, 1])
            )
            c = np.zeros(A0.shape[0])
            c[device.n - 1] = 1.0
            plant = (A0, b0, c)
        realization = delayed_realization(realization, device.sample_time, delay, plant)
    Phi, Gam, C, D = realization  # F_d -> -v_d
    T = device.sample_time
    kp, kd = controller.k_p, controller.k_d
    # the controller: e_k = e_{k-1} + T u, the filter s' = Af s + Bf u, v_f = Cf s + Df u, and
    # F = kp e_k + kd v_f = Cc xc + Dc u with xc = (e_{k-1}, s), u = v_d = -y
    Af, Bf, Cf, Df = velocity_filter(velocity).realization(T)
    q = Af.shape[0]
    Ac = np.zeros((q + 1, q + 1))
    Ac[0, 0] = 1.0
    Ac[1:, 1:] = Af
    Bc = np.concatenate([[T], Bf])
    Cc = np.concatenate([[kp], kd * Cf])
    Dc = kp * T + kd * Df
    # algebraic loop: F = Cc xc - Dc (C x + D F)  =>  F (1 + Dc D) = Cc xc - Dc C x
    den = 1.0 + Dc * D
    m = Phi.shape[0]
    A = np.zeros((m + q + 1, m + q + 1))
    Fx = -Dc * C / den  # F per plant state
    Fc = Cc / den  # F per controller state
    A[:m, :m] = Phi + np.outer(Gam, Fx)
    A[:m, m:] = np.outer(Gam, Fc)
    y_x = C + D * Fx  # y = C x + D F
    y_c = D * Fc
    A[m:, :m] = -np.outer(Bc, y_x)  # xc' = Ac xc + Bc u, u = -y
    A[m:, m:] = Ac - np.outer(Bc, y_c)
    return np.concatenate([np.linalg.eigvals(A), device.poles(model), extra])
