"""hapticlib: the computations of Adams, Moreyra & Hannaford, *Stability and Performance of
Haptic Displays: Theory and Experiments* (ASME IMECE 1998).

One module owns one idea:

* :mod:`hapticlib.device` — the lumped-mass device model (eqs. 25–28);
* :mod:`hapticlib.devicefile` — the same model read from a TOML device file;
* :mod:`hapticlib.discretize` — continuous and discrete responses (eq. 2);
* :mod:`hapticlib.twoport` — immittance forms and Llewellyn's criteria (eq. 1).
"""

__version__ = "0.1.0"
