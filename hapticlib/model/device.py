"""The lumped-mass haptic device of section IV/V as data (eqs. 25, 28).

A single-axis haptic device is a chain of ``n >= 1`` lumped masses ``m[0] … m[n-1]``.
The human grasps the first mass (the handle), the actuator pushes on the last one.
Neighbouring masses ``i`` and ``i+1`` are joined by a spring ``k[i]`` and a damper
``b[i]`` in parallel; the last mass also has a damper to ground, ``ground_damping``
(``b4`` of the HBFD). All quantities are SI: kg, N/m, N·s/m, s.

The equation of motion is eq. (25). :class:`Device` holds these values, checked, and nothing
else: its matrices (eqs. 25–27, and the reading of the load cell) are
:mod:`hapticlib.model.chain`'s, its responses (eq. 2 and the sampled model)
:mod:`hapticlib.model.discretize`'s, and its methods delegate to them, as python-control's
``LTI`` delegates to free functions.
"""

from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass, field

import numpy as np

from .. import _checks, paper
from ..errors import InputError, InputTypeError
from .zdomain import frequency_grid

# The chain's response (:mod:`.discretize`, :mod:`.twoport`) is imported by the methods that
# delegate to it, when called: a simulation, which needs the device's data and not its
# two-port, then starts without them.

__all__ = [
    "Device",
    "require_chain",
    "damping_from_ratio",
    "hbfd",
]

#: The largest chain the package models: the frequency responses and the simulator scale with
#: the number of masses, and a chain this long is already far beyond a lumped model's use.
MAX_MASSES = 512


_UNIT = {"masses": "kg", "stiffness": "N/m", "damping": "N·s/m"}


def _sequence(name, values):
    """``values`` as a list (a list, tuple or 1-D array; anything else is a TypeError)."""
    if isinstance(values, np.ndarray) and values.ndim == 1:
        return values.tolist()
    if not isinstance(values, (list, tuple)):
        raise InputTypeError(f"{name} must be a list of numbers ({_UNIT[name]}), got {values!r}")
    return list(values)


@dataclass(frozen=True)
class Device:
    """A single-axis lumped-mass haptic device (eq. 25).

    Parameters
    ----------
    masses : sequence of float
        ``m_1 … m_n`` in kg, from the handle (human side) to the actuator. ``n >= 1``.
    stiffness : sequence of float
        ``k_1 … k_{n-1}`` in N/m, between neighbouring masses (``n - 1`` values).
    damping : sequence of float
        ``b_1 … b_{n-1}`` in N·s/m, in parallel with the springs (``n - 1`` values).
        Use :meth:`from_damping_ratio` to get them from eq. (28).
    ground_damping : float
        Damper from the actuator mass to ground in N·s/m (``b_4`` of the HBFD).
    sample_time : float
        Sample period ``T`` of the controller in s.
    name : str
        A label.
    load_cell : int
        The spring–damper that carries the force sensor, 1-based (``1``: between the handle
        and the second mass, the HBFD's), ``1 <= load_cell <= n - 1``; read in compression
        (eq. 27, :func:`~hapticlib.model.chain.measured_force_row`). Ignored by a one-mass
        device, which has none.

    A :class:`~hapticlib.model.kinds.DeviceKind`: the two-port, its poles and the actuator's
    realization come from :mod:`hapticlib.model.discretize`, its matrices (eq. 25) from
    :mod:`hapticlib.model.chain`.
    """

    masses: tuple
    stiffness: tuple
    damping: tuple
    ground_damping: float
    sample_time: float
    name: str = field(default="device")
    load_cell: int = 1

    def __post_init__(self):
        masses = _sequence("masses", self.masses)
        if not masses:
            raise InputError("masses must hold at least one mass (kg), got an empty list")
        if len(masses) > MAX_MASSES:
            raise InputError(f"masses must hold at most {MAX_MASSES} masses, got {len(masses)}")
        masses = _checks.numbers_list("masses", masses, "kg", positive=True)
        n = len(masses)
        why = f" (one between each pair of the {n} masses)"
        stiffness = _checks.numbers_list(
            "stiffness",
            _sequence("stiffness", self.stiffness),
            "N/m",
            length=n - 1,
            why=why,
            positive=True,
        )
        damping = _checks.numbers_list(
            "damping",
            _sequence("damping", self.damping),
            "N·s/m",
            length=n - 1,
            why=why,
            nonnegative=True,
        )
        ground_damping = _checks.number(
            "ground_damping", self.ground_damping, "N·s/m", nonnegative=True
        )
        sample_time = _checks.number("sample_time", self.sample_time, "s", positive=True)
        name = _checks.label("name", self.name)
        load_cell = _checks.integer(
            "load_cell",
            self.load_cell,
            f"an element of the chain, 1 to {max(n - 1, 1)}",
            low=1,
            high=max(n - 1, 1),
        )
        _check_scale(masses, stiffness, damping, ground_damping, sample_time)
        object.__setattr__(self, "masses", masses)
        object.__setattr__(self, "stiffness", stiffness)
        object.__setattr__(self, "damping", damping)
        object.__setattr__(self, "ground_damping", ground_damping)
        object.__setattr__(self, "sample_time", sample_time)
        object.__setattr__(self, "name", name)
        object.__setattr__(self, "load_cell", load_cell)

    @classmethod
    def from_damping_ratio(
        cls,
        masses,
        stiffness,
        damping_ratio,
        ground_damping,
        sample_time,
        name="device",
        load_cell=1,
    ) -> Device:
        """Build a device whose element dampers follow eq. (28) with ratio ``damping_ratio``."""
        zeta = _checks.number(
            "damping_ratio", damping_ratio, "dimensionless, eq. (28)", nonnegative=True
        )
        probe = cls(
            masses,
            stiffness,
            [0.0] * (len(_sequence("masses", masses)) - 1),
            ground_damping,
            sample_time,
            name,
            load_cell,
        )
        return dataclasses.replace(
            probe, damping=damping_from_ratio(probe.masses, probe.stiffness, zeta)
        )

    @property
    def n(self) -> int:
        """Number of lumped masses."""
        return len(self.masses)

    @property
    def total_mass(self) -> float:
        """Sum of the masses in kg (the rigid-body inertia the human feels at low frequency)."""
        return float(sum(self.masses))

    def replace(self, **changes) -> Device:
        """A copy with some fields changed (validated again): :func:`dataclasses.replace`."""
        return dataclasses.replace(self, **changes)

    # ---- the questions every kind of device answers (hapticlib.model.kinds) ----------------

    kind = "chain"
    stated_accuracy = None

    @property
    def has_measured_force(self) -> bool:
        """A chain of two or more masses has a load cell (``load_cell``)."""
        return self.n >= 2

    @property
    def accuracy(self) -> float:
        """The two-port is computed: its entries are known to rounding (``ENTRY_RTOL``)."""
        from .twoport import ENTRY_RTOL

        return ENTRY_RTOL

    @property
    def band(self) -> tuple:
        """A model is known at every frequency up to Nyquist."""
        return (0.0, math.pi / self.sample_time)

    @property
    def chain(self) -> Device:
        return self

    def grid(self, wmin: float = 1.0, n: int = 2000):
        """:func:`~hapticlib.model.zdomain.frequency_grid` from ``wmin`` to Nyquist."""
        return frequency_grid(self.sample_time, wmin, n)

    def twoport(self, w, *, measured_force: bool = True, model: str = "eq2"):
        """``(Y, Fm)`` of eq. (2) or the sampled model
        (:func:`~hapticlib.model.discretize.chain_twoport`)."""
        from .discretize import chain_twoport

        return chain_twoport(self, w, measured_force=measured_force, model=model)

    def poles(self, model: str = "eq2"):
        """The discrete two-port's poles (:func:`~hapticlib.model.discretize.chain_poles`)."""
        from .discretize import chain_poles

        return chain_poles(self, model)

    def actuator_realization(self, model: str = "eq2"):
        """``(Φ, Γ, C, D)`` of ``Y22``
        (:func:`~hapticlib.model.discretize.chain_actuator_realization`)."""
        from .discretize import chain_actuator_realization

        return chain_actuator_realization(self, model)


#: Ratios between the device's largest and smallest time scale beyond which double precision
#: cannot resolve the model (its natural frequencies against the sample rate).
_MAX_SPREAD = 1e12


def _check_scale(masses, stiffness, damping, ground_damping, T):
    """Refuse values whose products overflow or whose spread leaves no digit for the dynamics."""
    m_min, m_max = min(masses), max(masses)
    if m_max / m_min > _MAX_SPREAD:
        raise InputError(
            f"masses span {m_min:g} to {m_max:g} kg, a ratio above {_MAX_SPREAD:g}: double "
            "precision cannot represent such a chain"
        )
    for name, values, unit in (("stiffness", stiffness, "N/m"), ("damping", damping, "N·s/m")):
        for i, v in enumerate(values):
            # k T^2 / m and b T / m are the per-sample scales of the dynamics
            scale = (v * T * T if name == "stiffness" else v * T) / m_min
            if not (scale < _MAX_SPREAD):
                raise InputError(
                    f"{name}[{i}] = {v:g} {unit} is too large for masses of {m_min:g} kg sampled "
                    f"at T = {T:g} s (the dynamics would overflow double precision)"
                )
    if not ground_damping * T / m_min < _MAX_SPREAD:
        raise InputError(
            f"ground_damping = {ground_damping:g} N·s/m is too large for masses of {m_min:g} kg at "
            f"T = {T:g} s"
        )


def damping_from_ratio(masses, stiffness, damping_ratio) -> tuple:
    """Element dampers from a damping ratio, eq. (28).

    .. math::

        b_i = \\zeta \\, 2 \\sqrt{k_i \\, m_i m_{i+1} / (m_i + m_{i+1})}

    i.e. ``zeta`` times the critical damping of the two-mass subsystem ``(m_i, m_{i+1})``
    joined by ``k_i`` (reduced mass).
    """
    m = np.asarray(masses, dtype=float)
    k = np.asarray(stiffness, dtype=float)
    if k.shape != (m.size - 1,):
        raise InputError(f"stiffness must have {m.size - 1} values, got {k.size}")
    reduced = m[:-1] * m[1:] / (m[:-1] + m[1:])
    return tuple(float(x) for x in damping_ratio * 2.0 * np.sqrt(k * reduced))


def hbfd(
    ground_damping: float = paper.B4.value, damping_ratio: float = paper.DAMPING_RATIO.value
) -> Device:
    """The paper's HBFD model (section V), worst-case (stage centred) stiffnesses.

    ``ground_damping`` is the rigid-body damping ``b4``: 5.0 N·s/m nominal, 1.2 N·s/m the
    paper's hindsight value (section VI).
    """
    return Device.from_damping_ratio(
        paper.MASSES.value,
        paper.STIFFNESS.value,
        damping_ratio,
        ground_damping,
        paper.SAMPLE_TIME.value,
        name=f"HBFD (b4 = {ground_damping:g} N·s/m)",
    )


def require_chain(name: str, value) -> Device:
    """A lumped-mass chain (:class:`~hapticlib.model.device.Device`), as the exact sampled loop
    needs: another kind of device (measured, state-space) or anything else is an
    :class:`~hapticlib.errors.InputTypeError` naming ``name`` and what it got."""
    if isinstance(value, Device):
        return value
    kind = getattr(value, "kind", None)
    if isinstance(kind, str) and kind != "chain":
        raise InputTypeError(
            f"{name} must be a Device (a lumped-mass chain: the exact sampled loop needs its "
            f"model), got a {kind} device ({type(value).__name__})"
        )
    raise InputTypeError(
        f"{name} must be a Device (a lumped-mass chain), got {type(value).__name__}"
    )
