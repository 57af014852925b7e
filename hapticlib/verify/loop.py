"""The exact sampled-data loop: the ground truth every design and every "stable" is checked against.

The paper's guarantees rest on its discrete model, eq. (2). The loop a controller really
closes differs from it: the actuator force is held by a zero-order hold, the controller sees
the first difference of the encoder position (whatever moves the device), the load cell is
sampled, and the coupling runs in its step form (eqs. 5, 6, 17, 18 and 30 as implemented).
This module builds that loop exactly, as a linear map of its state from one sample to the
next, for either display, a passive human grasp and a passive environment, and judges it by
its eigenvalues.

**The loop.** Per sample ``k``, as in :mod:`hapticlib.sim.simulator` without friction and
quantization: the chain with the hand attached (mass ``m_H``, damper ``b_H`` and spring
``k_H`` from the handle to a still set-point) is discretized exactly over ``T``
(:func:`hapticlib.verify.plant.discrete_plants`); the encoder gives ``x_d(k)``, the velocity
``v_d = (x_d(k) - x_d(k-1))/T``; the load cell of the device's ``load_cell`` element
(eq. 27); the coupling and the environment run one step (the step rules of
:mod:`hapticlib.design.couplings`, the simulator's own); the actuator force is held until the
next sample.

**Latency** (:class:`Latency`, :mod:`hapticlib.verify.latencies`), in samples, at two places:

* ``environment`` (a whole number ``N``): section VI's explicit integration, "a pure delay of
  T seconds ... inserted between" the coupling and the environment: the coupling at sample
  ``k`` uses the environment's output (its force against a penalty wall, its velocity as a
  god-object) of sample ``k - N``;
* ``actuator`` (``N >= 0``, fractional): the command of sample ``k`` reaches the actuator ``N T``
  later (computation, amplifier). A fraction ``f`` of a sample is exact, the modified
  z-transform of a shifted hold: over the sample the plant sees the older command for ``f T``
  and the newer one for ``(1 - f) T``.

**The velocity the damper sees, and the actuator's lag** (as the simulator runs them, the issue
"The loop as devices close it"):

* ``velocity`` (:class:`~hapticlib.design.velocity.VelocityFilter`): the coupling's damper (the
  PD loop's ``k_d`` on the admittance display) multiplies the filtered first difference
  ``v_f = H(z) v_d`` instead of ``v_d``; the step rules take the difference as their ``fb``
  (``b_c (v_f - v_d)``, ``k_d (v_f - v_d)``), the spring (and the PD loop's ``k_p``) keeps the
  encoder's position, the other side's velocity (``v_e``, ``v_com``) is not filtered. The
  filter's states (:meth:`~hapticlib.design.velocity.VelocityFilter.realization`, zero for zero
  past first differences) join the loop's state;
* ``actuator_lag`` (s): a first-order lag between the held command and the force the actuator
  applies, ``f' = (u - f)/tau``, discretized exactly with the chain (the force joins the chain's
  state, :func:`hapticlib.verify.plant.lagged_plant`); with a fraction of a sample of latency the
  command switches within the sample and the lag follows it exactly.

**Environments** (the linear cases of the simulator's, :data:`LOOP_ENVIRONMENTS`):

====================  =========================================================================
``"pinned"``          constraint environment, ``O_e`` held by a rigid constraint (``v_e = 0``)
``"wall"``            penalty environment, ``O_e`` engaged with a spring wall ``k_wall`` (massless
                      ``O_e``; without environment latency coupling and wall are solved
                      together, as the simulator does)
``"free_penalty"``    penalty environment, no contact: ``F_e = 0``
``"free_constraint"`` constraint environment, no contact: the god-object of mass ``m_e`` moves
``"object"``          constraint environment, a resonant object: ``O_e`` of mass ``m_o`` on a
                      spring ``k_o`` to ground (backward Euler, as the god-object)
====================  =========================================================================

**Stability, and the modes at z = 1.** The loop is stable iff every eigenvalue of its map lies
inside the unit circle, except simple eigenvalues *exactly* at ``z = 1`` that belong to the
structure of the loop, not to its dynamics. They are set apart explicitly:

* where nothing anchors the position (free motion without a grasp spring) the whole device
  may sit anywhere: the map keeps the translation ``t`` of every position by one metre
  (``A t = t``, checked to rounding), and :func:`loop_radius` removes it exactly, by taking the
  eigenvalues of the map on the complement of ``t`` (a body coasting at a constant velocity
  is then a simple eigenvalue 1 of what remains, as it is for a free mass);
* a pair of integrating states that carry the same information (a coupling's deflection and
  the encoder's last reading; the PD loop's position error and the coupling's position)
  leaves a conserved combination, an eigenvalue exactly 1 computed to rounding (about
  ``1e-15``); eigenvalues within ``STRUCTURAL_TOL = 1e-9`` of 1 are set apart as such.

Why that tolerance cannot hide a slow instability: an eigenvalue ``1 + 1e-9`` per sample of
1 ms grows by a factor ``e`` in ``10^6`` s, eleven days; any growth a session at a haptic
device could see has ``|z| - 1`` at least a thousand times larger, far outside it. A
non-simple eigenvalue 1 (a drift that grows linearly) would split by about ``1e-8`` and count
as unstable.

References
----------
G. F. Franklin, J. D. Powell, M. L. Workman, *Digital Control of Dynamic Systems*, 3rd ed.,
1998, sec. 4.3.4 (the modified z-transform of a fractional delay).
"""

from __future__ import annotations

import functools

import numpy as np

from .. import _checks, paper
from ..design.couplings import PDController
from ..design.network import check_pairs, network
from ..design.velocity import velocity_filter
from ..errors import InputError
from ..model.device import Device
from .latencies import DELAY_PLACES, MAX_LATENCY, Latency, latency
from .plant import MAX_LAG, discrete_plants, lag_seconds  # noqa: F401 -- MAX_LAG re-exported
from .radius import STRUCTURAL_TOL, _radii, loop_radius  # noqa: F401 -- re-exported

__all__ = [
    "LOOP_ENVIRONMENTS",
    "DELAY_PLACES",
    "Latency",
    "latency",
    "loop_matrices",
    "translation",
    "translations",
    "loop_radius",
    "STRUCTURAL_TOL",
    "MAX_LATENCY",
    "MAX_LAG",
    "lag_seconds",
    "state_names",
]

LOOP_ENVIRONMENTS = ("pinned", "wall", "free_penalty", "free_constraint", "object")


def _coupling(display: str, coupling):
    return _checks.instance("coupling", coupling, network(display))


class _Sample:
    """One sample of the loop as a coupling's loop block sees it (:class:`Coupling`): the unit
    states ``S`` (a batch of identity columns), where each state sits (``idx``), the new states
    being written (``new``), the chain's states ``z``, the device's first-difference velocity
    ``v_d`` and ``dvf = v_f - v_d`` (the velocity filter), the environment, its output of N
    samples ago (``used``, ``None`` without a latency), the batch's gains, ``T``, the
    environment's ``(k_wall, m_o, k_o)`` columns, the device and the PD loop (or ``None``)."""

    def __init__(self, S, idx, new, z, v_d, dvf, environment, used, gains, T, env, device, pd):
        self.S, self.idx, self.new, self.z, self.v_d, self.dvf = S, idx, new, z, v_d, dvf
        self.environment, self.used, self.gains, self.T = environment, used, gains, T
        self.k_wall, self.m_o, self.k_o = env
        self.device, self.controller = device, pd

    def state(self, name: str):
        """The named state's row of the unit columns, ``(nb, m)``."""
        return self.S[:, self.idx[name], :]

    def put(self, name: str, value) -> None:
        """Write the named state's new row."""
        self.new[:, self.idx[name], :] = value

    def object(self):
        """``(v_e, x_e, k_o)`` of the god-object (``x_e`` and its spring 0 but for the object on
        its spring, ``"object"``)."""
        on_spring = self.environment == "object"
        x_e = self.state("x_e") if on_spring else 0.0
        return self.state("v_e"), x_e, (self.k_o if on_spring else 0.0)

    def move_object(self, v_new, x_e) -> None:
        """The god-object's new velocity (and the object's new position, on its spring)."""
        self.put("v_e", v_new)
        if self.environment == "object":
            self.put("x_e", x_e + self.T * v_new)


def _grasps(mass, damping, stiffness):
    mH, bH, kH = np.broadcast_arrays(
        *(np.atleast_1d(np.asarray(v, dtype=float)) for v in (mass, damping, stiffness))
    )
    for name, v, unit in (("mass", mH, "kg"), ("damping", bH, "N·s/m"), ("stiffness", kH, "N/m")):
        _checks.array(f"grasp {name}", v, dtype=float)
        if np.any(v < 0):
            raise InputError(f"grasp {name} must be non-negative ({unit}), got {v[v < 0][0]!r}")
    return mH.ravel(), bH.ravel(), kH.ravel()


def _env_output(environment: str) -> bool:
    """Whether the environment has an output the coupling reads (and a latency can delay)."""
    return environment in ("wall", "free_constraint", "object")


def _state_names(display: str, environment: str, lat: Latency, order: int = 0, lag=0.0) -> list:
    """The loop's states after the chain's ``(x, v)``: the actuator's force (with a lag), the
    encoder's last reading, the coupling's, the environment's, the latencies' buffers and the
    velocity filter's ``order`` states."""
    return list(_names(display, environment, lat, order, lag > 0))


@functools.lru_cache(maxsize=256)
def _names(display: str, environment: str, lat: Latency, order: int, lagging: bool) -> tuple:
    """:func:`_state_names`, as a tuple (each loop's structure is met again and again)."""
    names = (["f_act"] if lagging else []) + ["x_prev"]
    names += list(network(display).state_names)
    if environment in ("wall", "object"):
        names += ["x_e"]
    if environment in ("free_constraint", "object"):
        names += ["v_e"]
    if _env_output(environment):
        names += [f"env_{i + 1}" for i in range(lat.environment)]
    names += [f"cmd_{i + 1}" for i in range(lat.whole + (lat.fraction > 0))]
    names += [f"vf_{i + 1}" for i in range(order)]
    return tuple(names)


def _column(values, nb: int) -> np.ndarray:
    """An environment parameter broadcast to the batch, ``(nb, 1)``."""
    v = np.asarray(values, dtype=float)
    if v.size == 1:
        return np.full((nb, 1), v.reshape(-1)[0])
    if v.size != nb:
        raise InputError(
            f"an environment parameter must be a number or one value per grasp ({nb}), got {v.size}"
        )
    return v.reshape(nb, 1)


def loop_matrices(
    device: Device,
    display: str,
    environment: str,
    coupling,
    *,
    controller: PDController | None = None,
    mass=0.0,
    damping=0.0,
    stiffness=0.0,
    delay=0.0,
    k_wall=paper.K_OBJ.value,
    m_e=paper.M_E.value,
    k_o=0.0,
    plant=None,
    velocity=None,
    actuator_lag=0.0,
    gains=None,
) -> np.ndarray:
    """The one-sample maps ``A`` of the exact sampled loop for a batch of grasps, ``(nb, m, m)``.

    Parameters
    ----------
    device : Device
        The chain (its ``sample_time`` is the controller's ``T``; its ``load_cell`` the force
        sensor of the admittance display).
    display : {"impedance", "admittance"}
    environment : {"pinned", "wall", "free_penalty", "free_constraint", "object"}
        See the module docstring.
    coupling : SpringDamperCoupling or MassDamperCoupling
        Eq. (4) on the impedance display, eq. (16) on the admittance display.
    controller : PDController
        The position loop of eq. (30) (admittance display only).
    mass, damping, stiffness : float or array_like
        The grasp ``m_H`` (kg), ``b_H`` (N·s/m), ``k_H`` (N/m) at the handle, broadcast to one
        batch.
    delay : Latency, bool or float
        The latency (:func:`latency`: a number is samples at the actuator, ``True`` one).
    k_wall : float or array_like
        Stiffness of the spring wall (N/m), environment ``"wall"``; one per grasp, or one.
    m_e, k_o : float or array_like
        Mass (kg) of ``O_e`` as a god-object (``"free_constraint"``, ``"object"``) and the
        spring (N/m) that holds the resonant ``"object"``.
    plant : dict, optional
        ``{h: (Ad, Bd)}`` of :func:`~hapticlib.verify.plant.discrete_plants` for these grasps over
        the step lengths the latency needs (``T``, or ``f T`` and ``(1 - f) T``), with the
        actuator lag, if already computed (a verification reuses them across environments).
    velocity : VelocityFilter or str, optional
        The velocity the damper uses (module docstring); ``None``: the first difference.
    actuator_lag : float
        s, the actuator's first-order lag (module docstring); 0: none.
    gains : tuple of two arrays, optional
        One coupling per batch member instead of ``coupling``'s: ``(k_c, b_c)`` (impedance
        display) or ``(m_c, b_c)`` (admittance display), each ``(nb,)``, checked as the
        coupling's own (a map of the design plane batches its couplings with its grasps).

    Notes
    -----
    The state is the chain's ``(x, v)``, the encoder's last reading, the coupling's state
    (deflection or momentum), the PD loop's position error, the environment's (``O_e``'s
    position and velocity, as each case needs), the environment's outputs held back by the
    environment latency and the commands held back by the actuator latency
    (:func:`state_names`). The map is assembled column by column from one step of the linear
    loop applied to the identity.
    """
    _checks.instance("device", device, Device)
    net = network(display)
    environment = _checks.choice("environment", environment, LOOP_ENVIRONMENTS)
    coupling = _coupling(display, coupling)
    lat = latency(delay)
    vf = velocity_filter(velocity)
    lag = lag_seconds(actuator_lag)
    if net.needs_controller:
        _checks.instance("controller", controller, PDController)
        if device.n < 2:
            raise InputError(
                "device: an admittance display needs a load cell, a device of at least 2 masses"
            )
    mH, bH, kH = _grasps(mass, damping, stiffness)
    nb = mH.size
    g1, g2 = _batch_gains(display, coupling, gains, nb)
    for name, v, unit in (("k_wall", k_wall, "N/m"), ("m_e", m_e, "kg"), ("k_o", k_o, "N/m")):
        arr = np.atleast_1d(np.asarray(v, dtype=float))
        _checks.array(name, arr, dtype=float)
        if np.any(arr <= 0) if name != "k_o" else np.any(arr < 0):
            raise InputError(
                f"{name} must be {'non-negative' if name == 'k_o' else 'positive'} ({unit}), got "
                f"{arr.min()!r}"
            )
    return _assemble(
        device,
        display,
        environment,
        controller,
        (mH, bH, kH),
        lat,
        vf,
        lag,
        (g1, g2),
        (k_wall, m_e, k_o),
        plant,
    )


def _assemble(device, display, environment, controller, grasps, lat, vf, lag, gains, env, plant):
    """:func:`loop_matrices` from checked arguments: the grasps as three ``(nb,)`` float arrays,
    the latency, velocity filter and lag as their checked objects, the coupling's gains as
    :func:`_batch_gains` gives them, the environment's ``(k_wall, m_e, k_o)``. The search calls
    it directly, its arguments checked once at its boundary."""
    mH, bH, kH = grasps
    g1, g2 = gains
    k_wall, m_e, k_o = env
    nb = mH.size
    n = device.n
    T = device.sample_time
    f = lat.fraction
    steps = (T,) if f == 0 else ((1.0 - f) * T, f * T)
    plant = dict(plant or {})
    for h in steps:
        if h not in plant:
            plant[h] = discrete_plants(device, mH, bH, kH, h, lag)
    nz = 2 * n + (lag > 0)  # the chain's states, and the lagging actuator's force
    if plant[steps[0]][0].shape[-1] != nz:
        raise InputError(
            f"plant: the discretized chain has {plant[steps[0]][0].shape[-1]} states, this loop "
            f"needs {nz} (the actuator lag {lag:g} s): discretize it with the same lag"
        )
    Af, Bf, Cf, Df = vf.realization(T)
    order = Af.shape[0]
    if f == 0:
        Ad, Bd = plant[T]
        b_new, b_old = Bd[:, :, 0], None
    else:  # the older command over the first f T, the newer over the last (1 - f) T
        A2, B2 = plant[(1.0 - f) * T]
        A1, B1 = plant[f * T]
        Ad = A2 @ A1
        b_new, b_old = B2[:, :, 0], (A2 @ B1[:, :, 0][..., None])[..., 0]
    names = _names(display, environment, lat, order, lag > 0)[lag > 0 :]
    idx = {name: nz + i for i, name in enumerate(names)}
    m = nz + len(names)
    S = np.zeros((nb, m, m))  # column j of every batch member: the unit state e_j
    S.reshape(nb, m * m)[:, :: m + 1] = 1.0
    z = S[:, :nz, :]
    x_d = z[:, n - 1, :]
    v_d = (x_d - S[:, idx["x_prev"], :]) / T
    new = np.zeros((nb, m, m))
    new[:, idx["x_prev"], :] = x_d
    # the damper's velocity: the filter on the first difference, and its new states
    dvf = 0.0  # v_f - v_d, the step rules' fb per unit damper gain
    if order:
        sf = [S[:, idx[f"vf_{i + 1}"], :] for i in range(order)]
        v_f = Df * v_d + sum(Cf[j] * sf[j] for j in range(order))
        dvf = v_f - v_d
        for i in range(order):
            new[:, idx[f"vf_{i + 1}"], :] = Bf[i] * v_d + sum(
                Af[i, j] * sf[j] for j in range(order) if Af[i, j] != 0.0
            )
    elif Df != 1.0:  # a pure gain (not a filter any kind gives, but exact all the same)
        dvf = (Df - 1.0) * v_d
    kw, me, ko = _column(k_wall, nb), _column(m_e, nb), _column(k_o, nb)
    n_env = lat.environment if _env_output(environment) else 0
    env = [S[:, idx[f"env_{i + 1}"], :] for i in range(n_env)]
    used = env[-1] if n_env else None  # the environment's output of N samples ago
    ctx = _Sample(
        S, idx, new, z, v_d, dvf, environment, used, (g1, g2), T, (kw, me, ko), device, controller
    )
    F, out = network(display).loop_block(ctx)
    if n_env:  # the environment's outputs shift by one sample
        new[:, idx["env_1"], :] = out
        for i in range(1, n_env):
            new[:, idx[f"env_{i + 1}"], :] = env[i - 1]
    # the actuator: the command of (whole) samples ago, and the one before it over the fraction
    n_cmd = lat.whole + (f > 0)
    cmd = [S[:, idx[f"cmd_{i + 1}"], :] for i in range(n_cmd)]
    applied = F if lat.whole == 0 else cmd[lat.whole - 1]
    if n_cmd:
        new[:, idx["cmd_1"], :] = F
        for i in range(1, n_cmd):
            new[:, idx[f"cmd_{i + 1}"], :] = cmd[i - 1]
    # the chain: A_d z + b u, written in place (z the unit states: A_d z is A_d in the chain's
    # own columns and 0 in the others, as the product gives them, +0 where it sums zeros)
    chain = new[:, :nz, :]
    np.multiply(b_new[:, :, None], applied[:, None, :], out=chain)
    chain[:, :, :nz] += Ad + 0.0
    chain[:, :, nz:] += 0.0
    if b_old is not None:
        chain += b_old[:, :, None] * cmd[lat.whole][:, None, :]
    return new


def _batch_gains(display: str, coupling, gains, nb: int):
    """The coupling's two gains as ``(nb, 1)`` columns (or scalars), checked."""
    if gains is None:
        return coupling.gains
    g1, g2 = (np.asarray(g, dtype=float).reshape(-1) for g in gains)
    if g1.shape != (nb,) or g2.shape != (nb,):
        raise InputError(
            f"gains must be two arrays of one value per grasp ({nb}), got shapes {g1.shape} and "
            f"{g2.shape}"
        )
    check_pairs(network(display), zip(g1, g2, strict=True))  # the coupling's own checks
    return g1[:, None], g2[:, None]


def state_names(
    device: Device, display: str, environment: str, delay=0.0, velocity=None, actuator_lag=0.0
) -> list:
    """The names of the loop's states, in the order of :func:`loop_matrices`'s columns."""
    n = device.n
    order = velocity_filter(velocity).order(device.sample_time)
    return (
        [f"x_{i + 1}" for i in range(n)]
        + [f"v_{i + 1}" for i in range(n)]
        + _state_names(display, environment, latency(delay), order, lag_seconds(actuator_lag))
    )


def translation(
    device: Device, display: str, environment: str, delay=0.0, velocity=None, actuator_lag=0.0
) -> np.ndarray:
    """The state that moves the whole device by one metre, at rest: ``(m,)``.

    Every mass and the encoder's last reading move; the coupling's state does not (its
    deflection, or the PD loop's error, integrates a *relative* velocity), nor ``O_e``. So the
    map keeps it (``A t = t``) wherever nothing anchors the device itself, in every environment:
    without a grasp spring the coupling anchors the device only through its deflection, whose
    offset is then free (:func:`loop_radius` checks, and removes it only where it is kept). At
    rest the actuator's force, the latencies' buffers and the velocity filter's states are 0.
    """
    n = device.n
    order = velocity_filter(velocity).order(device.sample_time)
    names = _state_names(display, environment, latency(delay), order, lag_seconds(actuator_lag))
    t = np.zeros(2 * n + len(names))
    t[:n] = 1.0
    t[2 * n + names.index("x_prev")] = 1.0
    return t


def translations(
    device: Device, display: str, environment: str, delay=0.0, velocity=None, actuator_lag=0.0
) -> np.ndarray:
    """The translations the loop may keep, ``(k, m)``: the device's (:func:`translation`) and,
    against a resonant object (``"object"``), the object's own (its position ``x_e`` alone, kept
    where ``k_o = 0``). :func:`loop_radius` removes those the map keeps."""
    t = translation(device, display, environment, delay, velocity, actuator_lag)
    rows = [t]
    if environment == "object":
        order = velocity_filter(velocity).order(device.sample_time)
        names = _state_names(display, environment, latency(delay), order, lag_seconds(actuator_lag))
        o = np.zeros_like(t)
        o[2 * device.n + names.index("x_e")] = 1.0
        rows.append(o)
    return np.array(rows)
