"""A sampled-data simulator of a haptic simulation: device, human, coupling, 2-D environment.

This is the stand-in for the paper's experiments (section VI). Per sample ``k`` (period ``T``):

1. **Sensing** (per axis; the HBFD is Cartesian, so x and y are independent copies of the
   single-axis device model): the actuator position is read by an encoder quantized at
   ``encoder_resolution`` (0.015 mm on the HBFD) and differentiated by a first difference,
   ``v_d = (x_enc,k - x_enc,k-1)/T``; the load cell ``F_meas = k_1(x_1 - x_2) + b_1(v_1 - v_2)``
   of the device's ``load_cell`` element (the reading of eq. 27 that the admittance chapter
   settles) is quantized at
   ``force_resolution`` (0.05 N).
2. **Virtual coupling and environment**, one of the four architectures:

   ============  =================  ==============================================
   display       environment        coupling implementation
   ============  =================  ==============================================
   impedance     impedance          hybrid form (5), penalty walls, massless O_e
   impedance     admittance         impedance form (6), god-object O_e of mass m_e
   admittance    impedance          admittance form (17), penalty walls
   admittance    admittance         alternate hybrid form (18), god-object O_e
   ============  =================  ==============================================

   The coupling updates are the step rules of :mod:`hapticlib.design.couplings` (the same
   arithmetic, compiled); with a penalty environment the coupling and the walls are solved
   together for the sample (:func:`hapticlib.sim.environment.penalty_step`), with a constraint
   environment ``O_e``'s velocity is integrated by backward Euler with the coupling force and
   then projected out of the objects (:func:`hapticlib.sim.environment.project_out`).
   The admittance display closes the PD loop of eq. (30) on the commanded velocity:
   ``F_d = k_p e_x + k_d (v_d - v_com)``, ``e_x,k = e_x,k-1 + T (v_d - v_com)``.
3. **Latency** (``delay``, a :class:`~hapticlib.verify.loop.Latency`), at two places:
   *between the coupling and the environment* (section VI: explicit, sequential integration,
   "a pure delay of T seconds ... inserted between them"): the coupling reads the environment's
   output of ``N`` samples ago (the walls' force, the god-object's velocity) instead of being
   solved with it; *at the actuator* (computation, amplifier): the command of sample ``k``
   reaches the actuator ``N T`` later, ``N`` fractional (over the sample the older command acts
   for the fraction, the newer for the rest). No latency is the implicit (combined)
   implementation. ``delay=True`` is one sample at the actuator.
4. **Passivity** (``passivity=True``): the time-domain passivity controller of Hannaford and
   Ryu (2002) at the actuator port, on the observer of :mod:`hapticlib.sim.passivity`: at
   sample ``k`` the energy the virtual side has absorbed, ``E_obs(k) = sum_{j<k} F_act(j)
   (x_enc(j+1) - x_enc(j))`` (the force that acted over each sample times the encoder's
   displacement over it; the controller knows what it sent and when). The command it sends now
   first acts ``N`` samples later; where the energy predicted at the end of that sample (the
   velocity held, the commands already sent counted) would fall below ``-energy_reserve``, a
   damper ``alpha`` is added to the command so that the prediction returns to
   ``-energy_reserve``, never driving the command beyond ``force_limit`` (the actuator's; the
   HBFD's peak is 400 N). Its force is part of ``F_cmd`` and, once applied, of the observed
   energy. The log records ``E_obs`` and ``alpha``.
5. **Device**: the actuator force is held over the sample (zero-order hold) and the linear
   chain, with the hand attached to the handle, is integrated *exactly* by the matrix
   exponential: in one step of the whole sample when nothing nonlinear acts on it, in
   ``substeps`` equal sub-steps when Coulomb friction does (and split where a fractional
   actuator latency switches the command). What is not linear is held over each step: optional
   Coulomb friction ``-F_c sat(v_n / v_s)`` at the actuator mass and the hand set-point of the
   operator's intent. The friction is regularized: below ``v_s = max(0.1 mm/s, 4 F_c h / m_n)``
   it acts as a viscous damper ``F_c / v_s``, with ``v_s`` large enough that the force held over
   a sub-step ``h`` cannot reverse the actuator's velocity (so that it stays a dissipation, not a
   numerical oscillator); the experiments' results change by at most one sweep step with four
   times as many sub-steps.
6. **Energy** (where one of :data:`ENERGY_CHANNELS` is logged): the simulator's own energy
   balance, computed with the device's exact integration (:mod:`hapticlib.verify.plant`): the work
   through the actuator port ``W_act`` (the held force times the actuator mass's displacement,
   exact), the hand's work on the handle ``W_hum`` and the dampers' dissipation (Van Loan's
   integrals of their power over each step, exact), the friction's (held, exact) and the
   device's stored energy ``E_dev``: ``E_dev(k) - E_dev(0) = W_hum(k) - W_act(k) - D_dev(k)`` to
   rounding. It is the ground truth the passivity observer is tested against.

Everything is vectorized over a *batch* of trials that share the device, human and scene and
differ in the coupling gains (a gain sweep is one call), and the time loop is compiled with
numba (:mod:`hapticlib.sim.kernel`). Long runs are cut into chunks with a progress bar (tqdm)
on a terminal. The set-up of a trial and its checks are :mod:`hapticlib.sim.trialsetup` (its
:class:`Setup` importable from here); the stability verdict of a run is
:mod:`hapticlib.sim.verdict`; the exact linear loops that check the simulator are
:mod:`hapticlib.verify.loop`.

References
----------
B. Hannaford, J.-H. Ryu, "Time-domain passivity control of haptic interfaces", IEEE Trans.
Robotics and Automation 18(1), 2002 (the passivity observer and controller).
"""

from __future__ import annotations

import math
import os
import sys
from dataclasses import dataclass

import numpy as np

from .. import _checks
from ..errors import InputError
from ..model.chain import stiffness_matrix
from ..verify.plant import discrete_plant, energy_forms, lag_step
from . import kernel
from .trialsetup import DISPLAYS, ENVIRONMENTS, Setup, check_environment, check_gains
from .trialsetup import FORCE_RESOLUTION_RANGE as FORCE_RESOLUTION_RANGE
from .trialsetup import MAX_FORCE_NOISE as MAX_FORCE_NOISE
from .trialsetup import RESOLUTION_RANGE as RESOLUTION_RANGE

__all__ = [
    "Setup",
    "Result",
    "CHANNELS",
    "DEFAULT_CHANNELS",
    "DISPLAYS",
    "ENVIRONMENTS",
    "check_environment",
    "simulate",
    "kernel_params",
    "MAX_SIM_WORK",
    "ENERGY_CHANNELS",
]

#: Logged channels, per axis (suffix _x, _y), SI units; their order is the kernel's. Each
#: description holds under every latency: sample ``k``'s row is the state at ``t = kT`` and the
#: forces of the sample that starts then; the energies are sums over the samples before ``k``.
CHANNELS = (
    ("x_h", "m", "handle position (true)"),
    ("x_d", "m", "actuator position (true)"),
    ("v_d", "m/s", "measured device velocity (first difference of the encoder)"),
    ("F_meas", "N", "measured (quantized) load-cell force"),
    (
        "F_cmd",
        "N",
        "the command sent to the actuator at sample k: the coupling's force (the PD loop's on the "
        "admittance display), the passivity controller's damper added",
    ),
    (
        "F_act",
        "N",
        "the force the actuator applied over sample k (acts as -F_act on the last mass): the "
        "command of N samples ago, for a fractional latency its mean over the sample "
        "(F_act(k) = (1 - a) F_cmd(k - n) + a F_cmd(k - n - 1), n and a the whole and "
        "fractional parts of N)",
    ),
    ("x_e", "m", "position of the moving object O_e"),
    ("f_w", "N", "force of the fixed objects on O_e"),
    ("x_sp", "m", "hand set-point (operator intent)"),
    (
        "E_obs",
        "J",
        "passivity observer at the actuator port: sum over j < k of F_act(j) (x_enc(j+1) - "
        "x_enc(j)), the energy the virtual side absorbed as the controller measures it",
    ),
    (
        "alpha",
        "Nspm",
        "passivity controller: the damping it added to the command (0 when it rests)",
    ),
    (
        "W_act",
        "J",
        "true work into the virtual side through the actuator port up to sample k (the device "
        "integrated exactly: the held force times the actuator mass's displacement)",
    ),
    (
        "W_hum",
        "J",
        "true work the hand did on the handle up to sample k (its spring, damper and mass)",
    ),
    ("E_dev", "J", "the device's kinetic and spring energy at sample k"),
    (
        "D_dev",
        "J",
        "energy the device dissipated up to sample k (its dampers and the Coulomb friction)",
    ),
)
assert tuple(c[0] for c in CHANNELS) == kernel.CHANNEL_NAMES
#: The channels a log holds unless asked otherwise (the passivity ones with the controller on).
DEFAULT_CHANNELS = tuple(c[0] for c in CHANNELS[:9])
#: The simulator's own energy balance: E_dev(k) - E_dev(0) = W_hum(k) - W_act(k) - D_dev(k).
ENERGY_CHANNELS = kernel.ENERGY_CHANNELS
_UNITS = {name: unit for name, unit, _ in CHANNELS}

#: The most work one call may ask for: trials x samples x device steps x (2n)^2 multiply-adds
#: (about a minute of compute on one core: one trial of a 32-mass chain runs 8.5e8 of them a
#: second, 59 s for the limit, measured on 2026-12-24 at a load of 0.75 on this project's
#: 2 cores; smaller chains do fewer a second, the rest of a sample's work weighing more).
MAX_SIM_WORK = 5e10
#: The largest log one call may fill, in numbers (8 bytes each).
MAX_LOG = 4e8


@dataclass(frozen=True)
class Result:
    """Logs of a batch of trials: ``log[b, k, c]`` for trial ``b``, sample ``k``, column ``c``.

    ``channels`` are the logged ones of :data:`CHANNELS`, per axis: column ``2 i`` is channel
    ``channels[i]`` on x, ``2 i + 1`` on y. ``gains[b]`` holds ``(k_c, b_c)`` (impedance display) or
    ``(m_c, b_c)`` (admittance). ``final_state[b]`` is the chain's state per axis, ``(2, 2n)``.
    ``diverged[b]``: the handle left +-1 km, and the trial's actuator was cut off from then on
    (:data:`hapticlib.sim.kernel.DIVERGED_POSITION`).
    """

    setup: Setup
    gains: np.ndarray
    t: np.ndarray
    log: np.ndarray
    final_state: np.ndarray
    diverged: np.ndarray | None = None
    channels: tuple = DEFAULT_CHANNELS

    def channel(self, name: str, axis: str = "x") -> np.ndarray:
        """One channel for every trial, ``(nb, n_steps)``."""
        _checks.choice("channel", name, self.channels)
        _checks.choice("axis", axis, ("x", "y"))
        return self.log[:, :, 2 * self.channels.index(name) + (axis == "y")]

    def column_names(self) -> list:
        """CSV column names with SI units, e.g. ``x_h_x_m``."""
        return [
            f"{name}_{ax}_{_UNITS[name].replace('/', 'per')}"
            for name in self.channels
            for ax in ("x", "y")
        ]


def _phases(setup: Setup):
    """The device's steps over one sample: ``(lengths, phases)`` with ``phases (nph, 3)`` rows
    ``[length index, length (s), 1 if the older command acts]`` (module doc, point 5)."""
    T = setup.device.sample_time
    lat = setup.delay
    n = setup.substeps if setup.coulomb > 0 else 1
    f = lat.fraction
    if n == 1:
        if f == 0:
            return [T], np.array([[0, T, 0.0]])
        return [f * T, (1.0 - f) * T], np.array([[0, f * T, 1.0], [1, (1.0 - f) * T, 0.0]])
    h = T / n
    old = int(round(f * n))
    return [h], np.array([[0, h, 1.0 if j < old else 0.0] for j in range(n)])


def kernel_params(setup: Setup, channels=DEFAULT_CHANNELS) -> kernel.Params:
    """The compiled loop's constants for a set-up (:class:`hapticlib.sim.kernel.Params`)."""
    _checks.instance("setup", setup, Setup)
    dev = setup.device
    T = dev.sample_time
    n = dev.n
    N = setup.n_steps
    lengths, phases = _phases(setup)
    grasps = (setup.grasp, setup.after_release)
    mats = [[discrete_plant(dev, g, h) for h in lengths] for g in grasps]
    Ad = np.array([[a for a, _ in row] for row in mats])
    Bd = np.array([[b for _, b in row] for row in mats])
    tau = setup.actuator_lag
    lag_decay = lag_mean = np.zeros(len(lengths))
    Bd = np.concatenate([Bd, np.zeros(Bd.shape[:-1] + (1,))], axis=-1)
    if tau > 0:  # the lagging force's excess: a fifth input column, and its decay per phase
        steps = [[lag_step(dev, g, h, tau) for h in lengths] for g in grasps]
        Bd[..., 4] = np.array([[G for G, _, _ in row] for row in steps])
        lag_decay = np.array([d for _, d, _ in steps[0]])
        lag_mean = np.array([m for _, _, m in steps[0]])
    if any(c in channels for c in ENERGY_CHANNELS):
        forms = [[energy_forms(dev, g, h, tau) for h in lengths] for g in grasps]
        Wh, Wd, Wa = (np.array([[f[i] for f in row] for row in forms]) for i in range(3))
    else:
        Wh = Wd = Wa = np.zeros((2, len(lengths), 0, 0))
    vf_b, vf_a = setup.velocity.coefficients(T)
    a_old = float(setup.delay.fraction)  # the phases split the sample there (exactly)
    t_release = math.inf if setup.intent.release_time is None else float(setup.intent.release_time)
    times, pos = setup.intent.arrays()
    hp, ci, pv, po = setup.scene.arrays()
    m_last = dev.masses[-1]
    h = T / setup.substeps
    v_s = max(1e-4, 4.0 * setup.coulomb * h / m_last) if setup.coulomb > 0 else 1.0
    kp = kd = 0.0
    if setup.controller is not None:
        kp, kd = setup.controller.k_p, setup.controller.k_d
    if setup.force_noise > 0:  # one noise sequence, shared by the trials of a batch
        noise = np.random.Generator(np.random.PCG64(setup.seed)).normal(
            0.0, setup.force_noise, (N, 2)
        )
    else:
        noise = np.zeros((0, 2))
    e = dev.load_cell - 1
    slots = np.full(len(kernel.CHANNEL_NAMES), -1, dtype=np.int64)
    for i, name in enumerate(channels):
        slots[kernel.CHANNEL_NAMES.index(name)] = i
    lat = setup.delay
    return kernel.Params(
        T=float(T),
        Ad=Ad,
        Bd=Bd,
        phases=phases.astype(float),
        a_old=a_old,
        Wh=Wh,
        Wd=Wd,
        Wa=Wa,
        m_dev=np.asarray(dev.masses, dtype=float),
        K_dev=stiffness_matrix(dev),
        t_release=t_release,
        display=DISPLAYS.index(setup.display),
        environment=ENVIRONMENTS.index(setup.environment),
        k_p=float(kp),
        k_d=float(kd),
        lat_whole=int(lat.whole),
        lat_frac=bool(lat.fraction > 0),
        lat_env=int(lat.environment),
        coulomb=float(setup.coulomb),
        v_s=float(v_s),
        q_enc=float(setup.encoder_resolution),
        q_f=float(setup.force_resolution),
        e_lc=int(e) if n >= 2 else 0,
        k_lc=float(dev.stiffness[e]) if n >= 2 else 0.0,
        b_lc=float(dev.damping[e]) if n >= 2 else 0.0,
        noise=noise,
        times=times,
        pos=pos,
        radius=float(setup.scene.radius),
        k_obj=float(setup.scene.k_obj),
        m_e=float(setup.scene.m_e),
        hp=hp,
        ci=ci,
        pv=pv,
        po=po,
        passivity=bool(setup.passivity),
        reserve=float(setup.energy_reserve),
        force_limit=float(setup.force_limit),
        vf_b=np.asarray(vf_b, dtype=float),
        vf_a=np.asarray(vf_a, dtype=float),
        lag_on=bool(tau > 0),
        lag_decay=np.asarray(lag_decay, dtype=float),
        lag_mean=np.asarray(lag_mean, dtype=float),
        slots=slots,
    )


def _channels(setup: Setup, channels) -> tuple:
    if channels is None:
        return DEFAULT_CHANNELS + (("E_obs", "alpha") if setup.passivity else ())
    names = tuple(channels)
    for c in names:
        _checks.choice("channels", c, kernel.CHANNEL_NAMES)
    if not names or len(set(names)) != len(names):
        raise InputError(f"channels must name each logged channel once, got {list(names)}")
    return names


def _check_size(setup: Setup, nb: int, nchannels: int) -> None:
    """A run of ``nb`` trials logging ``nchannels`` channels within :data:`MAX_SIM_WORK` and
    :data:`MAX_LOG`."""
    n = setup.device.n
    N = setup.n_steps
    steps = len(_phases(setup)[1])
    work = float(nb) * N * steps * (2 * n) ** 2
    if work > MAX_SIM_WORK:
        raise InputError(
            f"the run is too large: {nb} trials x {N} samples x {steps} device steps x (2 x {n} "
            f"states)^2 = {work:.3g} operations, above the limit of {MAX_SIM_WORK:.3g}; shorten "
            "the duration, or use fewer trials, sub-steps or masses"
        )
    if float(nb) * N * 2 * nchannels > MAX_LOG:
        raise InputError(
            f"the log is too large: {nb} trials x {N} samples x {2 * nchannels} columns, above "
            f"{MAX_LOG:.3g} numbers; shorten the duration or use fewer trials"
        )


def _initial_state(setup: Setup, P: kernel.Params, nb: int) -> kernel.State:
    """The compiled loop's state at the start of a run of ``nb`` trials: the device at rest at
    ``setup.start``, the encoder read there, ``O_e`` on it, every buffer empty."""
    n = setup.device.n
    x0, y0 = float(setup.start[0]), float(setup.start[1])
    q = setup.encoder_resolution
    z = np.zeros((2, 2 * n, nb))
    z[0, :n] = x0
    z[1, :n] = y0
    xenc_prev = np.zeros((2, nb))
    xenc_prev[0] = q * np.floor(x0 / q + 0.5) if q > 0 else x0
    xenc_prev[1] = q * np.floor(y0 / q + 0.5) if q > 0 else y0
    xe = np.zeros((2, nb))
    xe[0], xe[1] = x0, y0
    lat = setup.delay
    return kernel.State(
        z=z,
        xenc_prev=xenc_prev,
        xe=xe,
        ve=np.zeros((2, nb)),
        cst=np.zeros((2, nb)),
        ex=np.zeros((2, nb)),
        cmd=np.zeros((2, nb, lat.whole + (lat.fraction > 0))),
        envbuf=np.zeros((2, nb, lat.environment)),
        energy=np.zeros((2, nb)),
        f_act=np.zeros((2, nb)),
        work=np.zeros((2, 3, nb)),
        vf_x=np.zeros((2, P.vf_b.size, nb)),
        vf_y=np.zeros((2, P.vf_b.size, nb)),
        fa=np.zeros((2, nb)),
        alive=np.ones(nb),
    )


def simulate(
    setup: Setup,
    gains,
    *,
    progress: bool | None = None,
    chunk: int = 2000,
    threads: int | None = None,
    channels=None,
) -> Result:
    """Run a batch of trials that differ only in their coupling gains.

    Parameters
    ----------
    setup : Setup
    gains : Coupling, list of Coupling, or array_like of shape (2,) or (nb, 2)
        The couplings of the trials (the display's network,
        :func:`hapticlib.design.network.network`), or their gains: ``(k_c, b_c)`` in N/m and
        N·s/m for the impedance display, ``(m_c, b_c)`` in kg and N·s/m for the admittance
        display.
    progress : bool, optional
        Show a tqdm progress bar; default: only when stderr is a terminal.
    chunk : int
        Samples per compiled call (the progress bar's granularity), ``>= 1``.
    threads : int, optional
        Cores for large batches (default: all); one trial always runs serially. The results
        do not depend on it.
    channels : sequence of str, optional
        The channels to log (:data:`CHANNELS`); by default :data:`DEFAULT_CHANNELS`, and the
        passivity controller's with it on. A sweep judged by its handle needs only ``("x_h",)``.

    Raises
    ------
    InputError
        A bad gain array, a run beyond :data:`MAX_SIM_WORK` or :data:`MAX_LOG`, or a run whose
        state overflowed (non-finite numbers in the log: gains or inputs far outside any
        physical range).
    """
    _checks.instance("setup", setup, Setup)
    g = check_gains(setup, gains)
    names = _channels(setup, channels)
    chunk = _checks.integer("chunk", chunk, "a positive integer (samples)", low=1)
    if threads is None:
        threads = os.cpu_count() or 1
    threads = _checks.integer("threads", threads, "a positive integer", low=1)
    T = setup.device.sample_time
    nb = g.shape[0]
    N = setup.n_steps
    _check_size(setup, nb, len(names))
    P = kernel_params(setup, names)
    S = _initial_state(setup, P, nb)
    log = np.zeros((N, 2 * len(names), nb))
    if progress is None:
        progress = sys.stderr.isatty()
    bar = None
    if progress:
        try:  # tqdm comes with the book's extra; without it, no bar
            from tqdm import tqdm
        except ImportError:
            tqdm = None
        if tqdm is not None:
            bar = tqdm(total=N, unit="sample", desc=f"{nb} trial(s)", leave=False)
    for k0 in range(0, N, chunk):
        k1 = min(N, k0 + chunk)
        kernel.run(k0, k1, P, S, g, log, threads)
        if bar is not None:
            bar.update(k1 - k0)
    if bar is not None:
        bar.close()
    if not np.all(np.isfinite(log)):
        b = int(np.argwhere(~np.isfinite(log))[0][2])
        raise InputError(
            f"the simulation overflowed (non-finite values in the log of trial {b}, gains "
            f"{g[b].tolist()}): the gains or the scenario's values are far outside any physical "
            "range"
        )
    return Result(
        setup=setup,
        gains=g,
        t=np.arange(N) * T,
        log=log.transpose(2, 0, 1),
        final_state=S.z.transpose(2, 0, 1),
        diverged=S.alive == 0.0,
        channels=names,
    )
