"""A sampled-data simulator of a haptic simulation: device, human, coupling, 2-D environment.

This is the stand-in for the paper's experiments (section VI). Per sample ``k`` (period ``T``):

1. **Sensing** (per axis; the HBFD is Cartesian, so x and y are independent copies of the
   single-axis device model): the actuator position is read by an encoder quantized at
   ``encoder_resolution`` (0.015 mm on the HBFD) and differentiated by a first difference,
   ``v_d = (x_enc,k - x_enc,k-1)/T``; the load cell ``F_meas = k_1(x_1 - x_2) + b_1(v_1 - v_2)``
   (the reading of eq. 27 that the admittance chapter settles) is quantized at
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

   The coupling updates are the step rules of :mod:`hapticlib.couplings` (the same
   arithmetic, compiled); with a penalty environment the coupling and the walls are solved
   together for the sample (:func:`hapticlib.environment.penalty_step`), with a constraint
   environment ``O_e``'s velocity is integrated by backward Euler with the coupling force and
   then projected out of the objects (:func:`hapticlib.environment.project_out`).
   The admittance display closes the PD loop of eq. (30) on the commanded velocity:
   ``F_d = k_p e_x + k_d (v_d - v_com)``, ``e_x,k = e_x,k-1 + T (v_d - v_com)``.
3. **Implementation delay** (``delay=True``): section VI's one-sample delay of a sequential
   (explicit) implementation. It is modelled as an output delay of the controller: the
   command computed at sample ``k`` reaches the actuator one sample later. The impedance display
   applies ``F_d,k = F_c,k-1``, the admittance display's position loop follows
   ``v_com,k = v_e,k-1``. (A sequential implementation delays the environment's reaction to the
   coupling; in the loop through the device that is the same one-sample delay, and for an
   object pinned by a rigid constraint it is the only place a delay can act.) ``delay=False``
   is the implicit (combined) implementation.
4. **Device**: the actuator force is held over the sample (zero-order hold) and the linear
   chain, with the hand attached to the handle, is integrated *exactly* by the matrix
   exponential over ``substeps`` equal sub-steps; what is not linear is held over each
   sub-step: optional Coulomb friction ``-F_c sat(v_n / v_s)`` at the actuator mass and the
   hand set-point of the operator's intent. The friction is regularized: below
   ``v_s = max(0.1 mm/s, 4 F_c h / m_n)`` it acts as a viscous damper ``F_c / v_s``, with
   ``v_s`` large enough that the force held over a sub-step ``h`` cannot reverse the actuator's
   velocity (so that it stays a dissipation, not a numerical oscillator); the experiments'
   results change by at most one sweep step with four times as many sub-steps.

Everything is vectorized over a *batch* of trials that share the device, human and scene and
differ in the coupling gains (a gain sweep is one call), and the time loop is compiled with
numba. Long runs are cut into chunks with a progress bar (tqdm) on a terminal.
"""

from __future__ import annotations

import math
import sys
from dataclasses import dataclass, field

import numpy as np
from numba import njit
from scipy.linalg import expm

from .device import HBFD_ENCODER_RESOLUTION, HBFD_FORCE_RESOLUTION, Device, damping_matrix, mass_matrix, stiffness_matrix
from .displays import PDController
from .environment import Scene, penalty_step, project_out
from .human import GRASPS, Grasp, Intent

__all__ = ["Setup", "Result", "CHANNELS", "simulate", "discrete_plant", "stability_verdict", "Verdict",
           "mechanical_energy", "pinned_loop_radius", "free_motion_loop_radius"]

DISPLAYS = ("impedance", "admittance")
ENVIRONMENTS = ("impedance", "admittance")

#: Logged channels, per axis (suffix _x, _y), SI units.
CHANNELS = (
    ("x_h", "m", "handle position (true)"),
    ("x_d", "m", "actuator position (true)"),
    ("v_d", "m/s", "measured device velocity (first difference of the encoder)"),
    ("F_meas", "N", "measured (quantized) load-cell force"),
    ("F_d", "N", "commanded actuator force (acts as -F_d on the last mass)"),
    ("x_e", "m", "position of the moving object O_e"),
    ("f_w", "N", "force of the fixed objects on O_e"),
    ("x_sp", "m", "hand set-point (operator intent)"),
)
N_CH = len(CHANNELS)


@dataclass(frozen=True)
class Setup:
    """Everything a trial needs except the coupling gains.

    Parameters
    ----------
    device : Device
        The simulated ("true") device, per axis.
    display, environment : {"impedance", "admittance"}
        The architecture.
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
    delay : bool
        One-sample implementation delay between coupling and environment (see module doc).
    coulomb : float
        Coulomb friction at the actuator mass, N (0: none).
    encoder_resolution, force_resolution : float
        Quantization steps, m and N (0: none).
    substeps : int
        Sub-steps per sample for the held nonlinear terms (friction, set-point).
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
    delay: bool = False
    coulomb: float = 0.0
    encoder_resolution: float = HBFD_ENCODER_RESOLUTION
    force_resolution: float = HBFD_FORCE_RESOLUTION
    substeps: int = 4
    force_noise: float = 0.0
    seed: int = 0

    def __post_init__(self):
        if not isinstance(self.device, Device):
            raise ValueError(f"device must be a Device, got {type(self.device).__name__}")
        if self.display not in DISPLAYS:
            raise ValueError(f"display must be one of {DISPLAYS}, got {self.display!r}")
        if self.environment not in ENVIRONMENTS:
            raise ValueError(f"environment must be one of {ENVIRONMENTS}, got {self.environment!r}")
        if self.display == "admittance":
            if self.controller is None:
                raise ValueError("an admittance display needs a controller (PDController(k_p, k_d))")
            if self.device.n < 2:
                raise ValueError("an admittance display needs a load cell: a device of at least 2 masses")
        if isinstance(self.seed, bool) or not isinstance(self.seed, (int, np.integer)) or self.seed < 0:
            raise ValueError(f"seed must be a non-negative integer, got {self.seed!r}")
        for name, unit in (("duration", "s"), ("coulomb", "N"), ("encoder_resolution", "m"), ("force_resolution", "N"),
                           ("force_noise", "N")):
            x = getattr(self, name)
            if not isinstance(x, (int, float)) or isinstance(x, bool) or not math.isfinite(x) or x < 0 or (name == "duration" and x == 0):
                raise ValueError(f"{name} must be a finite {'positive' if name == 'duration' else 'non-negative'} number ({unit}), got {x!r}")
        if int(self.substeps) != self.substeps or not 1 <= self.substeps <= 1000:
            raise ValueError(f"substeps must be an integer from 1 to 1000, got {self.substeps!r}")
        if len(tuple(self.start)) != 2 or not all(math.isfinite(float(v)) for v in self.start):
            raise ValueError(f"start must be a pair of finite numbers (m), got {self.start!r}")

    @property
    def n_steps(self) -> int:
        return int(round(self.duration / self.device.sample_time))


def discrete_plant(device: Device, grasp: Grasp, h: float):
    """Exact discretization over ``h`` of the chain with the hand attached to the handle.

    State ``z = (x_1..x_n, v_1..v_n)``; inputs ``u = (F_d, F_f, x_sp, v_sp)``: actuator force
    (acting as ``-F_d`` on the last mass), friction force on the last mass, hand set-point
    position and velocity (through ``k_H`` and ``b_H`` on the handle). Returns ``(Ad, Bd)``
    with ``z_{k+1} = Ad z_k + Bd u_k`` for ``u`` held over ``h`` (zero-order hold).
    """
    n = device.n
    M = mass_matrix(device)
    B = damping_matrix(device)
    K = stiffness_matrix(device)
    M[0, 0] += grasp.mass
    B[0, 0] += grasp.damping
    K[0, 0] += grasp.stiffness
    Minv = np.linalg.inv(M)
    A = np.block([[np.zeros((n, n)), np.eye(n)], [-Minv @ K, -Minv @ B]])
    F = np.zeros((n, 4))
    F[-1, 0] = -1.0
    F[-1, 1] = 1.0
    F[0, 2] = grasp.stiffness
    F[0, 3] = grasp.damping
    Bu = np.vstack([np.zeros((n, 4)), Minv @ F])
    big = np.zeros((2 * n + 4, 2 * n + 4))
    big[: 2 * n, : 2 * n] = A * h
    big[: 2 * n, 2 * n :] = Bu * h
    E = expm(big)
    return E[: 2 * n, : 2 * n].copy(), E[: 2 * n, 2 * n :].copy()


def mechanical_energy(device: Device, z) -> np.ndarray:
    """Kinetic plus spring energy of the device chain for states ``z (..., 2n)``, J."""
    n = device.n
    z = np.asarray(z, dtype=float)
    x, v = z[..., :n], z[..., n:]
    M, K = mass_matrix(device), stiffness_matrix(device)
    return 0.5 * np.einsum("...i,ij,...j->...", v, M, v) + 0.5 * np.einsum("...i,ij,...j->...", x, K, x)


@njit(cache=True)
def _quant(x, q):
    if q > 0:
        return q * math.floor(x / q + 0.5)
    return x


@njit(cache=True)
def _interp(t, times, pos, axis):
    n = times.shape[0]
    if t < times[0]:
        return pos[0, axis], 0.0
    for i in range(n - 1):
        if t < times[i + 1]:
            dt = times[i + 1] - times[i]
            s = (t - times[i]) / dt
            v = (pos[i + 1, axis] - pos[i, axis]) / dt
            return pos[i, axis] + s * (pos[i + 1, axis] - pos[i, axis]), v
    return pos[n - 1, axis], 0.0


@njit(cache=True)
def _kernel(k0, k1, T, n_sub, Ad, Bd, t_release, display, environment, gains, kp, kd, delay,
            coulomb, v_s, q_enc, q_f, k1_lc, b1_lc, noise, times, pos, r, k_obj, m_e, hp, ci, pv, po,
            z, xenc_prev, xe, ve, cst, ex, fc_prev, vcom_prev, log):
    nb = gains.shape[0]
    n2 = z.shape[2]
    n = n2 // 2
    h = T / n_sub
    u = np.zeros(4)
    znew = np.zeros(n2)
    vd = np.zeros(2)
    fm = np.zeros(2)
    fd = np.zeros(2)
    fw = np.zeros(2)
    for b in range(nb):
        g1 = gains[b, 0]
        g2 = gains[b, 1]
        for k in range(k0, k1):
            t = k * T
            # 1. sensing
            for a in range(2):
                xenc = _quant(z[b, a, n - 1], q_enc)
                vd[a] = (xenc - xenc_prev[b, a]) / T
                xenc_prev[b, a] = xenc
                if n >= 2:
                    f = k1_lc * (z[b, a, 0] - z[b, a, 1]) + b1_lc * (z[b, a, n] - z[b, a, n + 1])
                    if noise.shape[0] > 0:
                        f += noise[k, a]
                    fm[a] = _quant(f, q_f)
                else:
                    fm[a] = 0.0
            # 2. coupling and environment
            if display == 0:
                k_c = g1
                b_c = g2
                if environment == 0:  # hybrid form (5), penalty walls
                    c = T / (b_c + k_c * T)
                    axx = xe[b, 0] + T * vd[0] + c * k_c * cst[b, 0]
                    ayy = xe[b, 1] + T * vd[1] + c * k_c * cst[b, 1]
                    x_, y_, fwx, fwy = penalty_step(axx, ayy, c, k_obj, r, hp, ci, pv, po)
                    fw[0] = fwx
                    fw[1] = fwy
                    for a in range(2):
                        Fe = -fw[a]
                        dv = (Fe - k_c * cst[b, a]) / (b_c + k_c * T)
                        cst[b, a] += T * dv
                        ve[b, a] = vd[a] - dv
                        fd[a] = Fe
                    xe[b, 0] = x_
                    xe[b, 1] = y_
                else:  # impedance form (6), god-object O_e of mass m_e
                    px = 0.0
                    py = 0.0
                    vstar = np.zeros(2)
                    for a in range(2):
                        vstar[a] = (m_e * ve[b, a] / T + (b_c + k_c * T) * vd[a] + k_c * cst[b, a]) / (m_e / T + b_c + k_c * T)
                    px = xe[b, 0] + T * vstar[0]
                    py = xe[b, 1] + T * vstar[1]
                    x_, y_, touched = project_out(px, py, r, hp, ci, pv, po)
                    for a in range(2):
                        xn = x_ if a == 0 else y_
                        vnew = (xn - xe[b, a]) / T
                        dv = vd[a] - vnew
                        cst[b, a] += T * dv
                        F = b_c * dv + k_c * cst[b, a]
                        fw[a] = m_e * (vnew - ve[b, a]) / T - F
                        ve[b, a] = vnew
                        fd[a] = F
                    xe[b, 0] = x_
                    xe[b, 1] = y_
                if delay:
                    for a in range(2):
                        tmp = fd[a]
                        fd[a] = fc_prev[b, a]
                        fc_prev[b, a] = tmp
            else:
                m_c = g1
                b_c = g2
                cY = 1.0 / b_c + T / m_c
                vcom = np.zeros(2)
                if environment == 0:  # admittance form (17), penalty walls
                    c = T * cY
                    axx = xe[b, 0] + T * (fm[0] * cY + cst[b, 0] / m_c)
                    ayy = xe[b, 1] + T * (fm[1] * cY + cst[b, 1] / m_c)
                    x_, y_, fwx, fwy = penalty_step(axx, ayy, c, k_obj, r, hp, ci, pv, po)
                    fw[0] = fwx
                    fw[1] = fwy
                    for a in range(2):
                        dF = fm[a] + fw[a]  # F_meas - F_e with F_e = -f_w
                        cst[b, a] += T * dF
                        vcom[a] = dF / b_c + cst[b, a] / m_c
                        ve[b, a] = vcom[a]
                    xe[b, 0] = x_
                    xe[b, 1] = y_
                else:  # alternate hybrid form (18), god-object O_e of mass m_e
                    vstar = np.zeros(2)
                    for a in range(2):
                        vstar[a] = (m_e * ve[b, a] / T + fm[a] + cst[b, a] / (m_c * cY)) / (m_e / T + 1.0 / cY)
                    px = xe[b, 0] + T * vstar[0]
                    py = xe[b, 1] + T * vstar[1]
                    x_, y_, touched = project_out(px, py, r, hp, ci, pv, po)
                    for a in range(2):
                        xn = x_ if a == 0 else y_
                        vnew = (xn - xe[b, a]) / T
                        dF = (vnew - cst[b, a] / m_c) / cY
                        cst[b, a] += T * dF
                        Fe = fm[a] - dF
                        fw[a] = m_e * (vnew - ve[b, a]) / T - Fe
                        ve[b, a] = vnew
                        vcom[a] = vnew
                    xe[b, 0] = x_
                    xe[b, 1] = y_
                for a in range(2):
                    vc = vcom[a]
                    if delay:
                        vc = vcom_prev[b, a]
                        vcom_prev[b, a] = vcom[a]
                    err = vd[a] - vc
                    ex[b, a] += T * err
                    fd[a] = kp * ex[b, a] + kd * err
            # 3. log (the state at the sampling instant and this sample's commands)
            for a in range(2):
                xsp, vsp = _interp(t, times, pos, a)
                log[b, k, 0 + a] = z[b, a, 0]
                log[b, k, 2 + a] = z[b, a, n - 1]
                log[b, k, 4 + a] = vd[a]
                log[b, k, 6 + a] = fm[a]
                log[b, k, 8 + a] = fd[a]
                log[b, k, 10 + a] = xe[b, a]
                log[b, k, 12 + a] = fw[a]
                log[b, k, 14 + a] = xsp
            # 4. device, exact over sub-steps, force held
            for s in range(n_sub):
                ts = t + s * h
                ph = 0 if ts < t_release else 1
                for a in range(2):
                    xsp, vsp = _interp(ts, times, pos, a)
                    vn = z[b, a, n2 - 1]
                    sat = vn / v_s
                    if sat > 1.0:
                        sat = 1.0
                    elif sat < -1.0:
                        sat = -1.0
                    u[0] = fd[a]
                    u[1] = -coulomb * sat
                    u[2] = xsp
                    u[3] = vsp
                    for i in range(n2):
                        acc = 0.0
                        for j in range(n2):
                            acc += Ad[ph, i, j] * z[b, a, j]
                        for j in range(4):
                            acc += Bd[ph, i, j] * u[j]
                        znew[i] = acc
                    for i in range(n2):
                        z[b, a, i] = znew[i]


@dataclass(frozen=True)
class Result:
    """Logs of a batch of trials: ``log[b, k, c]`` for trial ``b``, sample ``k``, channel ``c``.

    Channels are :data:`CHANNELS` per axis: column ``2 i`` is channel ``i`` on x, ``2 i + 1`` on
    y. ``gains[b]`` holds ``(k_c, b_c)`` (impedance display) or ``(m_c, b_c)`` (admittance).
    """

    setup: Setup
    gains: np.ndarray
    t: np.ndarray
    log: np.ndarray
    final_state: np.ndarray

    def channel(self, name: str, axis: str = "x") -> np.ndarray:
        """One channel for every trial, ``(nb, n_steps)``."""
        names = [c[0] for c in CHANNELS]
        if name not in names:
            raise ValueError(f"unknown channel {name!r}; expected one of {names}")
        if axis not in ("x", "y"):
            raise ValueError(f"axis must be 'x' or 'y', got {axis!r}")
        return self.log[:, :, 2 * names.index(name) + (axis == "y")]

    def column_names(self) -> list:
        """CSV column names with SI units, e.g. ``x_h_x_m``."""
        return [f"{name}_{ax}_{unit.replace('/', 'per')}" for name, unit, _ in CHANNELS for ax in ("x", "y")]


def _gains(setup: Setup, gains) -> np.ndarray:
    g = np.asarray(gains, dtype=float)
    if g.ndim == 1:
        g = g[None, :]
    if g.ndim != 2 or g.shape[1] != 2:
        raise ValueError(f"gains must have shape (2,) or (nb, 2), got {np.shape(gains)}")
    if not np.all(np.isfinite(g)) or np.any(g < 0):
        raise ValueError("gains must be finite and non-negative")
    if setup.display == "impedance":
        if np.any(g.sum(axis=1) == 0):
            raise ValueError("impedance display gains (k_c, b_c) cannot both be zero")
    elif np.any(g <= 0):
        raise ValueError("admittance display gains (m_c, b_c) must be positive")
    return g


def simulate(setup: Setup, gains, *, progress: bool | None = None, chunk: int = 2000) -> Result:
    """Run a batch of trials that differ only in their coupling gains.

    Parameters
    ----------
    setup : Setup
    gains : array_like, shape (2,) or (nb, 2)
        ``(k_c, b_c)`` in N/m and N·s/m for the impedance display, ``(m_c, b_c)`` in kg and
        N·s/m for the admittance display.
    progress : bool, optional
        Show a tqdm progress bar; default: only when stderr is a terminal.
    chunk : int
        Samples per compiled call (the progress bar's granularity).
    """
    g = _gains(setup, gains)
    dev = setup.device
    T = dev.sample_time
    n = dev.n
    n_sub = int(setup.substeps)
    h = T / n_sub
    Ad0, Bd0 = discrete_plant(dev, setup.grasp, h)
    Ad1, Bd1 = discrete_plant(dev, setup.after_release, h)
    Ad, Bd = np.stack([Ad0, Ad1]), np.stack([Bd0, Bd1])
    t_release = math.inf if setup.intent.release_time is None else float(setup.intent.release_time)
    times, pos = setup.intent.arrays()
    hp, ci, pv, po = setup.scene.arrays()
    m_last = dev.masses[-1]
    v_s = max(1e-4, 4.0 * setup.coulomb * h / m_last) if setup.coulomb > 0 else 1.0
    kp = kd = 0.0
    if setup.controller is not None:
        kp, kd = setup.controller.k_p, setup.controller.k_d
    k1_lc = dev.stiffness[0] if n >= 2 else 0.0
    b1_lc = dev.damping[0] if n >= 2 else 0.0

    nb = g.shape[0]
    N = setup.n_steps
    z = np.zeros((nb, 2, 2 * n))
    x0, y0 = float(setup.start[0]), float(setup.start[1])
    z[:, 0, :n] = x0
    z[:, 1, :n] = y0
    q = setup.encoder_resolution
    xenc_prev = np.zeros((nb, 2))
    xenc_prev[:, 0] = q * np.floor(x0 / q + 0.5) if q > 0 else x0
    xenc_prev[:, 1] = q * np.floor(y0 / q + 0.5) if q > 0 else y0
    xe = np.zeros((nb, 2))
    xe[:, 0], xe[:, 1] = x0, y0
    ve = np.zeros((nb, 2))
    cst = np.zeros((nb, 2))
    ex = np.zeros((nb, 2))
    fc_prev = np.zeros((nb, 2))
    vcom_prev = np.zeros((nb, 2))
    log = np.zeros((nb, N, 2 * N_CH))
    if setup.force_noise > 0:  # one noise sequence, shared by the trials of a batch
        noise = np.random.Generator(np.random.PCG64(setup.seed)).normal(0.0, setup.force_noise, (N, 2))
    else:
        noise = np.zeros((0, 2))
    args = (T, n_sub, Ad, Bd, t_release, DISPLAYS.index(setup.display), ENVIRONMENTS.index(setup.environment),
            g, kp, kd, bool(setup.delay), float(setup.coulomb), v_s, float(setup.encoder_resolution),
            float(setup.force_resolution), float(k1_lc), float(b1_lc), noise, times, pos, setup.scene.radius,
            setup.scene.k_obj, setup.scene.m_e, hp, ci, pv, po, z, xenc_prev, xe, ve, cst, ex, fc_prev,
            vcom_prev, log)
    if progress is None:
        progress = sys.stderr.isatty()
    bar = None
    if progress:
        from tqdm import tqdm

        bar = tqdm(total=N, unit="sample", desc=f"{nb} trial(s)", leave=False)
    for k0 in range(0, N, chunk):
        k1 = min(N, k0 + chunk)
        _kernel(k0, k1, *args)
        if bar is not None:
            bar.update(k1 - k0)
    if bar is not None:
        bar.close()
    return Result(setup=setup, gains=g, t=np.arange(N) * T, log=log, final_state=z)


@dataclass(frozen=True)
class Verdict:
    """Stability verdict of one trial (see :func:`stability_verdict`)."""

    stable: bool
    amplitude: float
    threshold: float
    growth: float
    early: float = 0.0


def stability_verdict(result: Result, *, after: float = 0.0, window: float = 0.5, counts: float = 20.0,
                      channel: str = "x_h", smooth: float = 0.05):
    """Classify each trial as stable or unstable from its logged signals.

    The oscillation is ``channel`` (true handle position by default, both axes) minus its
    centred moving average over ``smooth`` seconds (50 ms: slow motion of the hand, drift and
    stick–slip creep are not oscillation; an instability of the coupled loop, at tens of Hz
    and above, passes). Its amplitude is the peak-to-peak over the last ``window`` seconds of
    the run. A trial is **unstable** if that amplitude exceeds
    ``threshold = counts × encoder resolution`` (default 20 counts = 0.3 mm on the HBFD).
    Quantization alone drives the sampled loop into limit cycles of a few encoder counts at
    most, so a sustained oscillation above 20 counts at the end of the run, long after the
    event at ``after`` seconds, is taken as an instability; ``growth`` reports the ratio of
    the final amplitude to the amplitude in the first window after the event (> 1: growing).

    So ``stable`` means *stable and oscillation-free* by the end of the run, the criterion the
    paper tuned its couplings by (section VI). A slowly decaying oscillation still above the
    threshold at the end counts as not stable; ``growth < 1`` tells such a run from a growing
    one, for a reader who wants the strict (linear) boundary instead.

    Returns a list of :class:`Verdict`, one per trial.
    """
    s = result.setup
    T = s.device.sample_time
    nwin = max(2, int(round(window / T)))
    k_after = int(round(after / T))
    N = result.log.shape[1]
    ns = max(1, int(round(smooth / T))) | 1  # odd length, centred
    need = k_after + 2 * nwin + 2 * (ns // 2)
    if need > N:
        raise ValueError(f"the run is too short for the verdict: it needs {need * T:g} s (event, two windows and the "
                         f"smoothing), the run has {N * T:g} s")
    q = s.encoder_resolution if s.encoder_resolution > 0 else HBFD_ENCODER_RESOLUTION
    thr = counts * q
    kernel = np.ones(ns) / ns

    def amp(seg):
        out = 0.0
        for row in seg:
            with np.errstate(all="ignore"):
                hp = row[ns // 2: row.size - ns // 2] - np.convolve(row, kernel, mode="valid")
            out = max(out, float(np.max(hp) - np.min(hp)) if np.all(np.isfinite(hp)) else math.inf)
        return out

    pad = ns // 2
    out = []
    for b in range(result.log.shape[0]):
        sig = np.stack([result.channel(channel, "x")[b], result.channel(channel, "y")[b]])
        late = amp(sig[:, N - nwin - 2 * pad:])
        early = amp(sig[:, k_after:k_after + nwin + 2 * pad])
        growth = late / early if early > 0 else (math.inf if late > 0 else 1.0)
        out.append(Verdict(stable=bool(late <= thr), amplitude=late, threshold=thr, growth=growth, early=early))
    return out


def pinned_loop_radius(device: Device, k_c: float, b_c: float, delay: bool = False) -> float:
    """Spectral radius of the sampled impedance-display loop against a pinned object.

    An exact, linear counterpart of the simulator's worst case (hands-off, ``O_e`` held by a
    rigid constraint, no friction, no quantization): the chain is discretized with the exact
    zero-order hold (:func:`discrete_plant`), the coupling force is
    ``F_k = b_c (x_k - x_{k-1}) / T + k_c x_k`` from the actuator position ``x`` (eq. 6 with
    ``v_e = 0`` and first-difference velocity), applied during the next sample, or one sample
    later with ``delay``. The loop is stable iff the radius is below 1.
    """
    n = device.n
    T = device.sample_time
    Ad, Bd = discrete_plant(device, GRASPS["hands_off"], T)
    bF = Bd[:, 0]
    m = 2 * n + 2  # state: z, x_{k-1}, F_{k-1}
    A = np.zeros((m, m))
    gain = np.zeros(m)  # F_k as a row over the state
    gain[n - 1] = b_c / T + k_c
    gain[2 * n] = -b_c / T
    if delay:
        A[: 2 * n, : 2 * n] = Ad
        A[: 2 * n, 2 * n + 1] = bF
    else:
        A[: 2 * n, :] = np.hstack([Ad, np.zeros((2 * n, 2))]) + np.outer(bF, gain)
    A[2 * n, n - 1] = 1.0
    A[2 * n + 1, :] = gain
    return float(np.max(np.abs(np.linalg.eigvals(A))))


def free_motion_loop_radius(device: Device, grasp: Grasp, controller: PDController, m_c: float, b_c: float,
                            delay: bool = False) -> float:
    """Spectral radius of the sampled admittance-display loop in free motion.

    The exact, linear counterpart of the admittance display's worst case: the chain with the
    hand attached (its set-point still), the exact zero-order hold (:func:`discrete_plant`), the
    load cell ``F_meas = k_1(x_1 - x_2) + b_1(v_1 - v_2)``, the admittance-form coupling (17)
    with no environment force (``p_k = p_{k-1} + T F_meas``, ``v_com = F_meas/b_c + p_k/m_c``),
    the PD loop of eq. (30) on the first-difference velocity, and optionally the one-sample
    output delay of ``v_com``. No friction, no quantization. Stable iff the radius is below 1.

    The matrix is assembled column by column from one sample of the (linear) update, so it
    uses the same step rule as the simulator but none of its code.
    """
    n = device.n
    T = device.sample_time
    Ad, Bd = discrete_plant(device, grasp, T)
    bF = Bd[:, 0]
    k1, b1 = device.stiffness[0], device.damping[0]
    kp, kd = controller.k_p, controller.k_d
    m = 2 * n + 4  # state: z, x_{k-1}, p, e_x, v_com,{k-1}

    def step(s):
        z, x_prev, p, e, vprev = s[: 2 * n], s[2 * n], s[2 * n + 1], s[2 * n + 2], s[2 * n + 3]
        x = z[n - 1]
        vd = (x - x_prev) / T
        fm = k1 * (z[0] - z[1]) + b1 * (z[n] - z[n + 1])
        p = p + T * fm
        v = fm / b_c + p / m_c
        vc = vprev if delay else v
        e = e + T * (vd - vc)
        F = kp * e + kd * (vd - vc)
        return np.concatenate([Ad @ z + bF * F, [x, p, e, v]])

    A = np.column_stack([step(col) for col in np.eye(m)])
    return float(np.max(np.abs(np.linalg.eigvals(A))))
