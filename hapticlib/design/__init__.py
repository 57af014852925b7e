"""Virtual couplings and their design for the impedance (eqs. 3–12) and admittance (eqs. 13–24,
30) displays."""

from . import couplings as _couplings  # noqa: F401 -- registers the coupling networks
