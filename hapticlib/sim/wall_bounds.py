"""The passivity bounds of a sampled virtual wall, in closed form.

For a virtual wall of stiffness ``K`` and damping ``B`` rendered from the encoder on a device of
physical damping ``b`` sampled at ``T``: passive if ``b > K T / 2 + |B|`` (Colgate and Schenkel
1997); with an encoder of resolution ``Delta`` and Coulomb friction ``f_c`` at the device,
passive if that holds and ``K <= 2 f_c / Delta`` (Abbott and Okamura 2005). These are conditions
for passivity; a loop can be stable (and free of limit cycles) beyond them. The energy a port
actually exchanges over a run is :mod:`hapticlib.sim.passivity`'s (which re-exports these).

References
----------
J.J. Abbott, A.M. Okamura, "Effects of position quantization and sampling rate on virtual-wall
passivity", IEEE Trans. Robotics 21(5), 2005.
J.E. Colgate, G.G. Schenkel, "Passivity of a class of sampled-data systems: application to
haptic interfaces", J. Robotic Systems 14(1), 1997.
"""

from __future__ import annotations

from .. import _checks

__all__ = ["colgate_schenkel_limit", "abbott_okamura_limit"]


def colgate_schenkel_limit(b: float, B: float, T: float) -> float:
    """The stiffest passive virtual wall ``K = 2 (b - |B|) / T`` (N/m) of ``b > K T/2 + |B|``
    (Colgate and Schenkel 1997); 0 where ``|B| >= b``."""
    b = _checks.number("b", b, "N·s/m", nonnegative=True)
    B = _checks.number("B", B, "N·s/m")
    T = _checks.number("T", T, "s", positive=True)
    return max(0.0, 2.0 * (b - abs(B)) / T)


def abbott_okamura_limit(coulomb: float, resolution: float) -> float:
    """The stiffest virtual wall friction keeps passive under encoder quantization,
    ``K = 2 f_c / Delta`` (N/m) (Abbott and Okamura 2005)."""
    fc = _checks.number("coulomb", coulomb, "N", nonnegative=True)
    delta = _checks.number("resolution", resolution, "m", positive=True)
    return 2.0 * fc / delta
