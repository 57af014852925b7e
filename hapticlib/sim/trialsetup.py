"""The set-up of a simulated trial: everything a trial needs except the coupling gains, checked.

:class:`Setup` is what :func:`hapticlib.sim.simulator.simulate` runs (the device, display,
environment, human, scene, latency, passivity controller, friction, quantization and noise; the
simulator's module docstring says what each does in the loop); its checks, and the ranges they
hold the sensors and forces to, are here. :mod:`hapticlib.sim.simulator` re-exports them.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np

from .. import _checks, paper
from ..design.couplings import PDController
from ..design.network import NETWORKS, Coupling, check_pairs, network
from ..design.velocity import DIFFERENCE, VelocityFilter, parse_velocity
from ..errors import InputError, InputTypeError
from ..model.device import Device
from ..model.human import GRASPS, Grasp, Intent
from ..verify.latencies import Latency, latency
from ..verify.plant import lag_seconds  # the actuator lag's check, the loop's own
from .environment import Scene
from .kernel_data import DISPLAYS
from .kernel_data import SIM_ENVIRONMENTS as ENVIRONMENTS

__all__ = [
    "Setup",
    "check_environment",
    "check_gains",
    "DISPLAYS",
    "ENVIRONMENTS",
    "RESOLUTION_RANGE",
    "FORCE_RESOLUTION_RANGE",
    "MAX_FORCE_NOISE",
]

#: The paper's names of the environments (section III): impedance (penalty) and admittance
#: (constraint).
_PAPER_NAMES = {d: net.paper_environment for d, net in NETWORKS.items()}


def check_environment(value) -> str:
    """The environment's name, checked; the paper's names get a hint to the ones used here."""
    if not isinstance(value, str):
        raise InputTypeError(
            f"environment must be one of {', '.join(repr(e) for e in ENVIRONMENTS)}, got "
            f"{_checks._show(value)}"
        )
    if value in _PAPER_NAMES:
        raise InputError(
            f"environment must be one of {', '.join(repr(e) for e in ENVIRONMENTS)}, got {value!r} "
            f"(the paper's {value} environment is called {_PAPER_NAMES[value]!r} here)"
        )
    return _checks.choice("environment", value, ENVIRONMENTS)


#: m: the encoder steps a run accepts (0 aside): finer than a nanometre rounds below the digits
#: of a position of a metre; coarser than a centimetre is no position sensor.
RESOLUTION_RANGE = (1e-9, 1e-2)
#: N: the load-cell steps a run accepts (0 aside).
FORCE_RESOLUTION_RANGE = (1e-9, 10.0)
#: N: the largest force noise (standard deviation) and friction a run accepts: beyond, they dwarf
#: any force a haptic device applies.
MAX_FORCE_NOISE = 1e4


@dataclass(frozen=True)
class Setup:
    """Everything a trial needs except the coupling gains.

    Parameters
    ----------
    device : Device
        The simulated ("true") device, per axis.
    display : {"impedance", "admittance"}
        The display.
    environment : {"penalty", "constraint"}
        The virtual environment: penalty walls (the paper's impedance environment, eq. 29)
        or a god-object held by constraints (its admittance environment).
    scene : Scene
        Fixed objects, ``O_e``'s radius, ``k_obj``, ``m_e``.
    grasp, after_release : Grasp
        The human's grasp before and after ``intent.release_time``.
    intent : Intent
        Hand set-point path and release time.
    duration : float
        Seconds.
    start : (float, float)
        Initial handle position (all masses and ``O_e`` start there, at rest).
    controller : PDController or None
        The PD loop (admittance display only).
    delay : Latency, bool or float
        The loop's latency (:mod:`hapticlib.sim.simulator`; :func:`hapticlib.verify.loop.latency`:
        ``True`` is one sample at the actuator, a number that many samples there).
    passivity : bool
        The passivity controller at the actuator port (:mod:`hapticlib.sim.simulator`).
    energy_reserve : float
        J, how far the observed energy may fall below 0 before the controller acts.
    force_limit : float
        N, the actuator's force limit: the controller's damper never drives the command beyond
        it (``inf``: none; the simulator has no saturation otherwise).
    velocity : VelocityFilter or str
        How the coupling's damper (the PD loop's on the admittance display) estimates velocity
        from the encoder (:mod:`hapticlib.design.velocity`; ``"lowpass:50"``); the first
        difference by default. The spring, the passivity observer and its controller use the
        encoder's position and first difference.
    actuator_lag : float
        s: a first-order electrical lag (amplifier and motor) between the held command and the
        force the actuator applies, exactly integrated with the device (0: none).
    coulomb : float
        Coulomb friction at the actuator mass, N (0: none).
    encoder_resolution, force_resolution : float
        Quantization steps, m and N (0: none).
    substeps : int
        Sub-steps per sample with Coulomb friction (without it the device takes one exact step
        a sample); a fractional actuator latency must fall on one of them.
    force_noise : float
        Standard deviation of white noise added to the load cell before quantization, N (0: none).
    seed : int
        Seed of that noise (numpy's PCG64); the same seed gives the same run, bit for bit.
    """

    device: Device
    display: str
    environment: str
    scene: Scene = field(default_factory=Scene)
    grasp: Grasp = GRASPS["hands_off"]
    after_release: Grasp = GRASPS["hands_off"]
    intent: Intent = field(default_factory=Intent)
    duration: float = 1.0
    start: tuple = (0.0, 0.0)
    controller: PDController | None = None
    delay: Latency = Latency()
    passivity: bool = False
    energy_reserve: float = 0.0
    force_limit: float = math.inf
    velocity: VelocityFilter = DIFFERENCE
    actuator_lag: float = 0.0
    coulomb: float = 0.0
    encoder_resolution: float = paper.ENCODER_RESOLUTION.value
    force_resolution: float = paper.FORCE_RESOLUTION.value
    substeps: int = 4
    force_noise: float = 0.0
    seed: int = 0

    def __post_init__(self):
        _checks.instance("device", self.device, Device)
        _checks.choice("display", self.display, DISPLAYS)
        check_environment(self.environment)
        _checks.instance("scene", self.scene, Scene)
        _checks.instance("grasp", self.grasp, Grasp)
        _checks.instance("after_release", self.after_release, Grasp)
        _checks.instance("intent", self.intent, Intent)
        if network(self.display).needs_controller:
            if self.controller is None:
                raise InputError(
                    "controller: an admittance display needs a controller (PDController(k_p, k_d))"
                )
            if self.device.n < 2:
                raise InputError(
                    "device: an admittance display needs a load cell, a device of at least 2 masses"
                )
        if self.controller is not None:
            _checks.instance("controller", self.controller, PDController)
        object.__setattr__(self, "delay", latency(self.delay))
        object.__setattr__(self, "passivity", _checks.flag("passivity", self.passivity))
        object.__setattr__(
            self,
            "energy_reserve",
            _checks.number("energy_reserve", self.energy_reserve, "J", nonnegative=True),
        )
        limit = self.force_limit
        if not (isinstance(limit, (int, float)) and not isinstance(limit, bool) and limit > 0):
            raise InputError(
                f"force_limit must be a positive force in N (inf: none), got {limit!r}"
            )
        object.__setattr__(self, "force_limit", float(limit))
        object.__setattr__(self, "velocity", parse_velocity(self.velocity))
        self.velocity.coefficients(self.device.sample_time)  # a cut-off the sample time allows
        # a number (None is refused here), then the loop's own range check
        lag = lag_seconds(_checks.number("actuator_lag", self.actuator_lag, "s", nonnegative=True))
        object.__setattr__(self, "actuator_lag", lag)
        object.__setattr__(
            self, "seed", _checks.integer("seed", self.seed, "a non-negative integer", low=0)
        )
        object.__setattr__(
            self, "duration", _checks.number("duration", self.duration, "s", positive=True)
        )
        for name, unit in (
            ("coulomb", "N"),
            ("encoder_resolution", "m"),
            ("force_resolution", "N"),
            ("force_noise", "N"),
        ):
            object.__setattr__(
                self, name, _checks.number(name, getattr(self, name), unit, nonnegative=True)
            )
        for name, (lo, hi), unit in (
            ("encoder_resolution", RESOLUTION_RANGE, "m"),
            ("force_resolution", FORCE_RESOLUTION_RANGE, "N"),
        ):
            q = getattr(self, name)
            if q and not lo <= q <= hi:
                raise InputError(
                    f"{name} must be 0 (no quantization) or from {lo:g} to {hi:g} {unit}, got "
                    f"{q!r}: a finer step rounds below the positions' and forces' own digits, a "
                    "coarser one is no sensor"
                )
        for name, hi in (("force_noise", MAX_FORCE_NOISE), ("coulomb", MAX_FORCE_NOISE)):
            if getattr(self, name) > hi:
                raise InputError(
                    f"{name} must be at most {hi:g} N (the forces of a haptic device), got "
                    f"{getattr(self, name)!r}"
                )
        object.__setattr__(
            self,
            "substeps",
            _checks.integer(
                "substeps", self.substeps, "an integer from 1 to 1000", low=1, high=1000
            ),
        )
        object.__setattr__(self, "start", _checks.pair("start", self.start, "m"))
        frac = self.delay.fraction * self.substeps
        if self.coulomb > 0 and self.delay.fraction > 0 and abs(frac - round(frac)) > 1e-9:
            raise InputError(
                f"delay = {self.delay.actuator:g} samples at the actuator: with Coulomb friction "
                f"its fraction of a sample ({self.delay.fraction:g}) must be a whole number of the "
                f"{self.substeps} sub-steps (a multiple of 1/{self.substeps})"
            )
        steps = self.duration / self.device.sample_time
        if not steps < 2**53:
            raise InputError(
                f"duration must be below 2**53 samples, got {self.duration!r} s "
                f"({steps:.3g} samples at T = {self.device.sample_time:g} s)"
            )

    @property
    def n_steps(self) -> int:
        return int(round(self.duration / self.device.sample_time))


def check_gains(setup: Setup, gains) -> np.ndarray:
    """The gains of :func:`~hapticlib.sim.simulator.simulate`'s trials as ``(nb, 2)`` floats,
    checked for the set-up's display: a coupling, a list of them, or their gains as an
    array."""
    net = network(setup.display)
    one = not isinstance(gains, (list, tuple, np.ndarray))
    couplings = [gains] if one else list(gains)
    if couplings and all(isinstance(c, Coupling) for c in couplings):
        for c in couplings:
            if not isinstance(c, net):
                raise InputError(
                    f"gains: the {setup.display} display runs a {net.__name__}, got "
                    f"{type(c).__name__}"
                )
        return np.array([c.gains for c in couplings], dtype=float)
    g = _checks.array("gains", gains, dtype=float)
    if g.ndim == 1:
        g = g[None, :]
    if g.ndim != 2 or g.shape[1] != 2:
        raise InputError(f"gains must have shape (2,) or (nb, 2), got {np.shape(gains)}")
    with _checks.located("", "gains: "):
        check_pairs(net, g)  # the coupling's own checks, once a distinct pair
    return g
