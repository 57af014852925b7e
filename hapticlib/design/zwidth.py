"""Figures read off the impedance range (Z-width), and one-call reports of a coupling.

What the ``zwidth`` command prints: the Llewellyn verdict of the haptic interface (eq. 7 or
19) on the grid, and the impedance range read at the lowest grid frequency (eqs. 11–12 and
23–24, Fig. 6).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np


from ..model.device import Device
from ..model.discretize import device_grid, discrete_twoport
from ..model.twoport import llewellyn
from .admittance import admittance_interface, admittance_zwidth, display_G
from .couplings import MassDamperCoupling, PDController, SpringDamperCoupling
from .impedance import impedance_interface, impedance_zwidth, kc_limits

__all__ = ["ZWidthFigures", "zwidth_figures", "ImpedanceReport", "impedance_report", "AdmittanceReport",
           "admittance_report"]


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


def impedance_report(device: Device, coupling: SpringDamperCoupling, wmin: float = 1.0, n: int = 10_000,
                     model: str = "eq2") -> ImpedanceReport:
    """Llewellyn verdict of eq. (7) on the grid and the Z-width figures (eqs. 11, 12)."""
    w = device_grid(device, wmin, n)
    Y = discrete_twoport(device, w, measured_force=False, model=model)[0]
    Zc = coupling.impedance(w, device.sample_time)
    res = llewellyn(impedance_interface(Y, Zc))
    slack = kc_limits(Y, w, device.sample_time, coupling.b_c) - coupling.k_c
    return ImpedanceReport(
        coupling=coupling,
        unconditionally_stable=bool(res.all),
        worst_margin_w=float(w[int(np.argmin(slack))]),
        figures=zwidth_figures(w, *impedance_zwidth(Y, Zc)),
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


def admittance_report(
    device: Device, controller: PDController, coupling: MassDamperCoupling, wmin: float = 1.0, n: int = 10_000,
    model: str = "eq2",
) -> AdmittanceReport:
    """Llewellyn verdict of eq. (19) on the grid and the Z-width figures (eqs. 23, 24)."""
    w = device_grid(device, wmin, n)
    G = display_G(device, controller, w, model=model)
    ZcA = coupling.impedance(w, device.sample_time)
    res = llewellyn(admittance_interface(G, ZcA))
    return AdmittanceReport(
        controller=controller,
        coupling=coupling,
        unconditionally_stable=bool(res.all),
        figures=zwidth_figures(w, *admittance_zwidth(G, ZcA)),
        wmin=float(wmin),
        n=int(w.size),
    )
