"""The virtual coupling networks as one protocol, and their registration.

A display is named by its coupling network: the impedance display's shunt spring–damper
(eqs. 3–6) and the admittance display's series mass–damper (eqs. 15–18). Each network is a
frozen dataclass of :mod:`hapticlib.design.couplings` that implements :class:`Coupling`: what
its gains are called and measured in, which way a design moves its first gain, the loop states
it adds, its impedance, and one sample of it in the exact sampled loop (its *loop block*).
The designs, the verification, the maps, the simulator and the command line ask these questions
of the coupling they hold, or of the class :func:`network` names, and never compare display
names (python-control's ``sys.poles()`` in the same way, and :class:`DeviceKind` for devices).

A new coupling network is its own dataclass implementing the protocol and one line,
:func:`register`. The compiled simulator (:mod:`hapticlib.sim.kernel`) is the exception a
compiler imposes: its step rules are numba functions chosen by the network's place in
:data:`NETWORKS`.
"""

from __future__ import annotations

from typing import ClassVar, Protocol, runtime_checkable

from .. import _checks

__all__ = ["Coupling", "NETWORKS", "register", "network", "check_pairs"]


@runtime_checkable
class Coupling(Protocol):
    """What every coupling network answers.

    Attributes
    ----------
    display : str
        The display it makes: ``"impedance"`` or ``"admittance"`` (a registered name).
    gain_names, gain_units : (str, str)
        The two gains, the first the one a design finds (``("k_c", "b_c")``, ``("N/m",
        "N·s/m")``), and their units.
    gain_keys : (str, str)
        The gains' JSON keys, unit in the name (``"k_c_Npm"``).
    designs_largest : bool
        Whether a design finds the largest stable first gain (a stiffer spring is less stable)
        or the smallest (a lighter coupling mass is less stable).
    state_names : tuple of str
        The states the network adds to the exact sampled loop.
    needs_controller : bool
        Whether the display closes a position loop on the device (the admittance display's PD
        controller, eq. 30) and so needs a load cell.
    paper_environment : str
        The paper's name of the environment the display is shown with (section VI): penalty
        (impedance display) or constraint (admittance display).
    reads : str
        The device's signal the coupling takes, as the simulator logs it: the encoder's
        velocity ``"v_d"`` (an impedance display) or the load cell's force ``"F_meas"`` (an
        admittance display).
    gains : (float, float)
        The two gains' values, in ``gain_names``' order.
    """

    display: ClassVar[str]
    gain_names: ClassVar[tuple[str, str]]
    gain_units: ClassVar[tuple[str, str]]
    gain_keys: ClassVar[tuple[str, str]]
    designs_largest: ClassVar[bool]
    state_names: ClassVar[tuple[str, ...]]
    needs_controller: ClassVar[bool]
    paper_environment: ClassVar[str]
    reads: ClassVar[str]

    @property
    def gains(self) -> tuple[float, float]: ...

    def scaled(self, g: float):
        """The coupling ``g`` times as far toward instability (its first gain times ``g`` where a
        design finds the largest, divided by ``g`` where the smallest), the second fixed: what a
        gain margin scales."""

    def impedance(self, w, sample_time: float):
        """The network's impedance ``Z_c(z)`` at ``z = exp(j w T)``, ``(nw,)``."""

    def loop_block(self, ctx):
        """One sample of the network in the exact sampled loop (:mod:`hapticlib.verify.loop`):
        reads the loop's unit states from ``ctx`` and writes the network's and the
        environment's new states; returns ``(F, out)``, the actuator's command and the
        environment's output of this sample (``None`` without one)."""


_MEMBERS = (
    "display", "gain_names", "gain_units", "gain_keys", "designs_largest", "state_names",
    "needs_controller", "paper_environment", "reads", "gains", "scaled", "impedance", "loop_block",
)  # fmt: skip

#: The registered networks by display name, in the compiled simulator's order (the package
#: :mod:`hapticlib.design` imports :mod:`~hapticlib.design.couplings`, which registers its two).
NETWORKS: dict[str, type] = {}


def register(cls: type) -> type:
    """Register a coupling network by its ``display`` (a class decorator); returns ``cls``."""
    missing = [a for a in _MEMBERS if not hasattr(cls, a)]
    if missing:
        raise TypeError(f"{cls.__name__} does not implement Coupling: no {', '.join(missing)}")
    if cls.display in NETWORKS and NETWORKS[cls.display] is not cls:
        raise TypeError(f"display {cls.display!r} is already registered by another network")
    NETWORKS[cls.display] = cls
    return cls


def network(display) -> type:
    """The coupling class of a display name, checked (:class:`InputError` names the choices)."""
    return NETWORKS[_checks.choice("display", display, NETWORKS)]


def check_pairs(cls: type, pairs) -> None:
    """Each distinct pair of gains (``(first, second)``, in ``cls.gain_names``' order) checked by
    the network's own constructor, once a pair, in increasing order: the first that is no
    coupling raises its :class:`~hapticlib.errors.InputError`."""
    for a, b in sorted({(float(a), float(b)) for a, b in pairs}):
        cls(a, b)
