"""Figures read off the impedance range (Z-width), and one-call reports of a coupling.

What the ``zwidth`` command prints: the Llewellyn verdict of the haptic interface (eq. 7 or
19) on the grid, and the impedance range read at the lowest grid frequency (eqs. 11–12 and
23–24, Fig. 6), each figure with its rounding error.

At low frequency the impedance range cancels as the bounds do: ``Re Z_min`` of the admittance
display falls like ``w^2`` while ``|Z_min|`` falls like ``w``, so far below 1 rad/s the damping
felt in free motion is a small difference of large terms. :func:`zwidth_errors` bounds, to
first order, what the entries' relative accuracy (``ENTRY_RTOL`` for a computed two-port, a
measured response's stated accuracy) and the arithmetic of eqs. (11)–(12) and (23)–(24) can
move each figure; the reports carry it, and the command line prints it where it reaches the
printed digits.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import ClassVar

import numpy as np

from .. import _checks
from ..model.device import Device
from ..model.kinds import check_device
from ..model.twoport import llewellyn
from .admittance import admittance_interface, admittance_zwidth, display_G
from .couplings import MassDamperCoupling, PDController, SpringDamperCoupling
from .impedance import device_side_impedance, impedance_interface, impedance_zwidth
from .velocity import velocity_filter

__all__ = [
    "ZWidthFigures",
    "zwidth_figures",
    "zwidth_errors",
    "ImpedanceReport",
    "impedance_report",
    "AdmittanceReport",
    "admittance_report",
    "gain_fields",
]


def gain_fields(coupling, controller=None) -> dict:
    """A coupling's gains (and the PD loop's) as JSON fields: ``kc``, ``bc`` or ``kp``, ``kd``,
    ``mc``, ``bc`` (:data:`hapticlib.io.json_fields.JSON_FIELDS`)."""
    pd = {} if controller is None else {"kp": controller.k_p, "kd": controller.k_d}
    names = (n.replace("_", "") for n in coupling.gain_names)
    return {**pd, **dict(zip(names, coupling.gains, strict=True))}


@dataclass(frozen=True)
class ZWidthFigures:
    """What a user reads off the impedance range at the lowest grid frequency ``w0``.

    ``k_max = w0 |Z_max(w0)|`` (N/m): the stiffness of a rigid virtual object as felt;
    ``b_min = Re Z_min(w0)`` (N·s/m) and ``m_min = Im Z_min(w0) / w0`` (kg): the damping and
    inertia felt in free motion. ``*_error``: each figure's absolute rounding error bound
    (:func:`zwidth_errors`; 0 when not computed).
    """

    w0: float
    k_max: float
    b_min: float
    m_min: float
    k_max_error: float = 0.0
    b_min_error: float = 0.0
    m_min_error: float = 0.0

    def uncertainty(self, name: str) -> float:
        """Relative error of figure ``name`` (``"k_max"``, ``"b_min"`` or ``"m_min"``):
        ``inf`` where the error reaches the figure's own size."""
        value, err = abs(getattr(self, name)), getattr(self, f"{name}_error")
        return 0.0 if err == 0.0 else (err / value if err < value else float("inf"))

    def to_dict(self) -> dict:
        """``w0`` and each figure with its relative uncertainty (``None``: not resolved)."""
        out = {"w0": self.w0}
        for name in ("k_max", "b_min", "m_min"):
            u = self.uncertainty(name)
            out[name] = getattr(self, name)
            out[f"{name}_uncertainty"] = u if math.isfinite(u) else None
        return out


def zwidth_figures(w, Z_min, Z_max, errors=None) -> ZWidthFigures:
    """:class:`ZWidthFigures` from the impedance range on the grid ``w`` (first point);
    ``errors`` = ``(dZ_min, dZ_max)``, absolute error bounds of the two on the grid."""
    w0 = float(np.asarray(w)[0])
    zmin0, zmax0 = complex(np.asarray(Z_min)[0]), complex(np.asarray(Z_max)[0])
    dmin, dmax = (0.0, 0.0) if errors is None else (float(np.asarray(e)[0]) for e in errors)
    return ZWidthFigures(
        w0=w0,
        k_max=w0 * abs(zmax0),
        b_min=zmin0.real,
        m_min=zmin0.imag / w0,
        k_max_error=w0 * dmax,
        b_min_error=dmin,
        m_min_error=dmin / w0,
    )


def zwidth_errors(P, E, X, rtol: float):
    """First-order absolute error bounds of the two forms of the impedance range.

    Both displays read their range as ``1/p11`` and ``q/(p11 q - p12 p21)`` with
    ``q = p22 + X`` (impedance display: ``P = Y``, ``X = 1/Z_c``, eqs. 11–12; admittance
    display: ``P = G``, ``X = Z_cA``, eqs. 23–24).

    Parameters
    ----------
    P : ndarray, shape (nw, 2, 2)
    E : ndarray, shape (nw, 2, 2)
        Absolute error of each entry's real and imaginary part.
    X : ndarray, shape (nw,)
        The coupling's term, computed to ``rtol``.
    rtol : float
        Relative accuracy of the arithmetic and of ``X``.

    Returns
    -------
    d_inv, d_ratio : ndarray, shape (nw,)
        Error bounds of ``1/p11`` and of ``q/(p11 q - p12 p21)``.
    """
    P, X = np.asarray(P, dtype=complex), np.asarray(X, dtype=complex)
    dP = 2.0 * np.asarray(E, dtype=float) + rtol * np.abs(P)  # |error| of each entry (re and im)
    p11, p12, p21 = P[..., 0, 0], P[..., 0, 1], P[..., 1, 0]
    q = P[..., 1, 1] + X
    dq = dP[..., 1, 1] + rtol * (np.abs(X) + np.abs(q))
    D = p11 * q - p12 * p21
    dD = (
        dP[..., 0, 0] * np.abs(q)
        + np.abs(p11) * dq
        + dP[..., 0, 1] * np.abs(p21)
        + dP[..., 1, 0] * np.abs(p12)
        + 2.0 * rtol * (np.abs(p11 * q) + np.abs(p12 * p21))
    )
    with np.errstate(divide="ignore", invalid="ignore", over="ignore"):
        aD, a11 = np.abs(D), np.abs(p11)
        d_inv = (
            np.where(a11 > dP[..., 0, 0], dP[..., 0, 0] / (a11 * (a11 - dP[..., 0, 0])), np.inf)
            + rtol / a11
        )
        d_ratio = (
            np.where(aD > dD, (dq * aD + np.abs(q) * dD) / (aD * (aD - dD)), np.inf)
            + rtol * np.abs(q) / aD
        )
    return d_inv, d_ratio


@dataclass(frozen=True)
class ImpedanceReport:
    """Stability verdict and impedance range of an impedance display with a given coupling."""

    coupling: SpringDamperCoupling
    unconditionally_stable: bool
    figures: ZWidthFigures
    wmin: float
    n: int
    equation: ClassVar[str] = "eq. 8"  # the haptic interface's conditions the verdict is of

    def to_dict(self) -> dict:
        """The verdict, the figures, the gains (:data:`~hapticlib.io.json_fields.JSON_FIELDS`)."""
        return _report_dict(self, None)


def impedance_report(
    device: Device,
    coupling: SpringDamperCoupling,
    wmin: float = 1.0,
    n: int = 10_000,
    model: str = "eq2",
    velocity=None,
) -> ImpedanceReport:
    """Llewellyn verdict of eq. (7) on the grid and the Z-width figures (eqs. 11, 12).

    With a filtered damper (``velocity``, :mod:`hapticlib.design.impedance`): the verdict on the
    filtered interface, and ``Z_max`` of eq. (12) with the coupling the device sees, ``Z_d``
    (against a rigid environment the coupling acts on ``v_d`` alone); ``Z_min = 1/Y11`` is the
    device's own."""
    device = check_device(device)
    _checks.instance(
        "coupling", coupling, SpringDamperCoupling, "SpringDamperCoupling (the impedance display's)"
    )
    w = device.grid(wmin, n)
    Y = device.twoport(w, measured_force=False, model=model)[0]
    Zc = coupling.impedance(w, device.sample_time)
    vf = velocity_filter(velocity)
    Zd = None if vf.is_difference else device_side_impedance(coupling, w, device.sample_time, vf)
    res = llewellyn(impedance_interface(Y, Zc, Zd))
    Zs = Zc if Zd is None else Zd  # what a rigid environment leaves of the coupling
    rtol = device.accuracy
    d_min, d_max = zwidth_errors(
        Y, rtol * np.abs(Y), 1.0 / Zs, rtol
    )  # Z_min = 1/Y11, Z_max the ratio
    return ImpedanceReport(
        coupling=coupling,
        unconditionally_stable=bool(res.all),
        figures=zwidth_figures(w, *impedance_zwidth(Y, Zs), errors=(d_min, d_max)),
        wmin=float(wmin),
        n=int(w.size),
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
    equation: ClassVar[str] = "eq. 20"

    def to_dict(self) -> dict:
        """As :meth:`ImpedanceReport.to_dict`, the PD loop's gains first."""
        return _report_dict(self, self.controller)


def _report_dict(rep, controller) -> dict:
    return {
        "unconditionally_stable": rep.unconditionally_stable,
        **rep.figures.to_dict(),
        **gain_fields(rep.coupling, controller),
    }


def admittance_report(
    device: Device,
    controller: PDController,
    coupling: MassDamperCoupling,
    wmin: float = 1.0,
    n: int = 10_000,
    model: str = "eq2",
    velocity=None,
) -> AdmittanceReport:
    """Llewellyn verdict of eq. (19) on the grid and the Z-width figures (eqs. 23, 24); with the
    PD loop's damper on a filtered velocity (``velocity``), on the filtered display ``G``."""
    device = check_device(device)
    _checks.instance("controller", controller, PDController)
    _checks.instance(
        "coupling", coupling, MassDamperCoupling, "MassDamperCoupling (the admittance display's)"
    )
    w = device.grid(wmin, n)
    G, err = display_G(device, controller, w, model=model, with_error=True, velocity=velocity)
    ZcA = coupling.impedance(w, device.sample_time)
    res = llewellyn(admittance_interface(G, ZcA))
    d_max, d_min = zwidth_errors(G, err, ZcA, device.accuracy)  # Z_max = 1/G11, Z_min the ratio
    return AdmittanceReport(
        controller=controller,
        coupling=coupling,
        unconditionally_stable=bool(res.all),
        figures=zwidth_figures(w, *admittance_zwidth(G, ZcA), errors=(d_min, d_max)),
        wmin=float(wmin),
        n=int(w.size),
    )
