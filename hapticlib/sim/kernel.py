"""The compiled time loop of the simulator (numba).

:func:`run` advances a batch of trials over samples ``k0 .. k1 - 1``. Its arguments are
structured, not positional: :class:`Params` (everything constant over a run, named fields) and
:class:`State` (the arrays the loop carries from one chunk to the next, updated in place).
Arrays of the state keep the **trial index innermost** (``z[axis, i, trial]``), so that the
exact device update of one sample runs across the whole batch in one vectorizable loop; large
batches are split into blocks that run on all cores (``prange``), one trial runs serially.
Each trial's arithmetic is the same in every path, so the results do not depend on the
batch, the blocking or the number of threads.

The coupling step rules are those of :mod:`hapticlib.design.couplings`, compiled here as they
are; the log columns are :data:`CHANNEL_NAMES` (which :data:`hapticlib.sim.simulator.CHANNELS`
describes, with units) through :data:`COLUMN` (channel ``c`` of axis ``a`` is column ``2 c + a``).
"""

from __future__ import annotations

import math
from typing import NamedTuple

import numpy as np
from numba import njit, prange

from ..design import couplings
from .environment import penalty_step, project_out

__all__ = ["Params", "State", "CHANNEL_NAMES", "COLUMN", "run", "DISPLAYS", "ENVIRONMENTS"]

DISPLAYS = ("impedance", "admittance")
ENVIRONMENTS = ("penalty", "constraint")

#: Logged channels, in log order (names only; units and descriptions are in the simulator).
CHANNEL_NAMES = ("x_h", "x_d", "v_d", "F_meas", "F_d", "x_e", "f_w", "x_sp")
#: First log column of each channel (x axis; the y axis is the next column).
COLUMN = {name: 2 * i for i, name in enumerate(CHANNEL_NAMES)}
_X_H, _X_D, _V_D, _F_MEAS = COLUMN["x_h"], COLUMN["x_d"], COLUMN["v_d"], COLUMN["F_meas"]
_F_D, _X_E, _F_W, _X_SP = COLUMN["F_d"], COLUMN["x_e"], COLUMN["f_w"], COLUMN["x_sp"]

_impedance_form = njit(cache=True)(couplings.impedance_form_step)
_hybrid_form = njit(cache=True)(couplings.hybrid_form_step)
_admittance_form = njit(cache=True)(couplings.admittance_form_step)
_alternate_hybrid_form = njit(cache=True)(couplings.alternate_hybrid_form_step)
_pd = njit(cache=True)(couplings.pd_step)


class Params(NamedTuple):
    """Everything constant over a run (SI units)."""

    T: float  # sample period, s
    n_sub: int  # sub-steps of the device per sample
    Ad: np.ndarray  # (2, 2n, 2n): exact sub-step of the chain + hand, before / after the release
    Bd: np.ndarray  # (2, 2n, 4): its inputs (F_d, F_friction, x_sp, v_sp)
    t_release: float  # s (inf: never)
    display: int  # index into DISPLAYS
    environment: int  # index into ENVIRONMENTS
    k_p: float  # PD loop, N/m (admittance display)
    k_d: float  # N·s/m
    delay: bool  # one-sample implementation delay
    coulomb: float  # N
    v_s: float  # m/s, friction regularization
    q_enc: float  # encoder step, m (0: none)
    q_f: float  # load-cell step, N (0: none)
    k1_lc: float  # load cell stiffness, N/m
    b1_lc: float  # load cell damping, N·s/m
    noise: np.ndarray  # (N, 2) load-cell noise, N, or (0, 2)
    times: np.ndarray  # waypoint times, s
    pos: np.ndarray  # (nwp, 2) set-point positions, m
    radius: float  # O_e, m
    k_obj: float  # N/m
    m_e: float  # kg
    hp: np.ndarray  # scene arrays (see hapticlib.sim.environment)
    ci: np.ndarray
    pv: np.ndarray
    po: np.ndarray


class State(NamedTuple):
    """What the loop carries between samples, trial index last (updated in place)."""

    z: np.ndarray  # (2, 2n, nb): positions and velocities of the chain, per axis
    xenc_prev: np.ndarray  # (2, nb): last encoder reading, m
    xe: np.ndarray  # (2, nb): O_e position, m
    ve: np.ndarray  # (2, nb): O_e velocity, m/s
    cst: np.ndarray  # (2, nb): coupling state (deflection m, or momentum N·s)
    ex: np.ndarray  # (2, nb): PD position error, m
    fc_prev: np.ndarray  # (2, nb): last commanded force (delay), N
    vcom_prev: np.ndarray  # (2, nb): last commanded velocity (delay), m/s
    alive: np.ndarray  # (nb,): 1.0, or 0.0 once the trial has diverged (its actuator is cut off)


#: A trial whose handle leaves +-DIVERGED metres (a thousand times the HBFD's workspace) has
#: diverged: from then on its actuator is off. The model has no actuator saturation; this
#: cut-off keeps every number finite, however unstable the loop.
DIVERGED = 1e3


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


@njit(cache=True, inline="always")
def _control(P, xe, ve, cst, ex, fc_prev, vcom_prev, hp, ci, pv, po, b, g1, g2, vd, fm, fd, fw):
    """Coupling and environment of trial ``b`` for this sample: fills ``fd`` and ``fw``.

    The state arrays come unpacked from :class:`State` (and the scene's from :class:`Params`),
    so that the loop touches each once per call, not once per use."""
    T = P.T
    if P.display == 0:
        k_c = g1
        b_c = g2
        if P.environment == 0:  # hybrid form (5) with penalty walls, solved together
            # eq. (5) solved for O_e's position: x = a + c f_w (f_w: the walls' force on O_e)
            c = T / (b_c + k_c * T)
            axx = xe[0, b] + T * vd[0] + c * k_c * cst[0, b]
            ayy = xe[1, b] + T * vd[1] + c * k_c * cst[1, b]
            x_, y_, fwx, fwy = penalty_step(axx, ayy, c, P.k_obj, P.radius, hp, ci, pv, po)
            fw[0] = fwx
            fw[1] = fwy
            for a in range(2):
                Fe = -fw[a]
                nc, dv = _hybrid_form(cst[a, b], Fe, k_c, b_c, T)
                cst[a, b] = nc
                ve[a, b] = vd[a] - dv
                fd[a] = Fe
            xe[0, b] = x_
            xe[1, b] = y_
        else:  # impedance form (6), god-object O_e of mass m_e (backward Euler, then projected)
            m_e = P.m_e
            vs0 = (m_e * ve[0, b] / T + (b_c + k_c * T) * vd[0] + k_c * cst[0, b]) / (m_e / T + b_c + k_c * T)
            vs1 = (m_e * ve[1, b] / T + (b_c + k_c * T) * vd[1] + k_c * cst[1, b]) / (m_e / T + b_c + k_c * T)
            x_, y_, touched = project_out(xe[0, b] + T * vs0, xe[1, b] + T * vs1, P.radius, hp, ci, pv, po)
            for a in range(2):
                xn = x_ if a == 0 else y_
                vnew = (xn - xe[a, b]) / T
                nc, F = _impedance_form(cst[a, b], vd[a] - vnew, k_c, b_c, T)
                cst[a, b] = nc
                fw[a] = m_e * (vnew - ve[a, b]) / T - F
                ve[a, b] = vnew
                fd[a] = F
            xe[0, b] = x_
            xe[1, b] = y_
        if P.delay:
            for a in range(2):
                tmp = fd[a]
                fd[a] = fc_prev[a, b]
                fc_prev[a, b] = tmp
    else:
        m_c = g1
        b_c = g2
        cY = 1.0 / b_c + T / m_c
        vc0 = 0.0
        vc1 = 0.0
        if P.environment == 0:  # admittance form (17) with penalty walls, solved together
            c = T * cY
            axx = xe[0, b] + T * (fm[0] * cY + cst[0, b] / m_c)
            ayy = xe[1, b] + T * (fm[1] * cY + cst[1, b] / m_c)
            x_, y_, fwx, fwy = penalty_step(axx, ayy, c, P.k_obj, P.radius, hp, ci, pv, po)
            fw[0] = fwx
            fw[1] = fwy
            for a in range(2):
                nc, v = _admittance_form(cst[a, b], fm[a] + fw[a], m_c, b_c, T)  # F_e = -f_w
                cst[a, b] = nc
                ve[a, b] = v
                if a == 0:
                    vc0 = v
                else:
                    vc1 = v
            xe[0, b] = x_
            xe[1, b] = y_
        else:  # alternate hybrid form (18), god-object O_e of mass m_e
            m_e = P.m_e
            vs0 = (m_e * ve[0, b] / T + fm[0] + cst[0, b] / (m_c * cY)) / (m_e / T + 1.0 / cY)
            vs1 = (m_e * ve[1, b] / T + fm[1] + cst[1, b] / (m_c * cY)) / (m_e / T + 1.0 / cY)
            x_, y_, touched = project_out(xe[0, b] + T * vs0, xe[1, b] + T * vs1, P.radius, hp, ci, pv, po)
            for a in range(2):
                xn = x_ if a == 0 else y_
                vnew = (xn - xe[a, b]) / T
                nc, dF = _alternate_hybrid_form(cst[a, b], vnew, m_c, b_c, T)
                cst[a, b] = nc
                Fe = fm[a] - dF
                fw[a] = m_e * (vnew - ve[a, b]) / T - Fe
                ve[a, b] = vnew
                if a == 0:
                    vc0 = vnew
                else:
                    vc1 = vnew
            xe[0, b] = x_
            xe[1, b] = y_
        for a in range(2):
            vc = vc0 if a == 0 else vc1
            if P.delay:
                prev = vcom_prev[a, b]
                vcom_prev[a, b] = vc
                vc = prev
            ne, F = _pd(ex[a, b], vd[a] - vc, P.k_p, P.k_d, T)
            ex[a, b] = ne
            fd[a] = F


@njit(cache=True)
def _block(k0, k1, b0, b1, P, S, gains, log):
    """Samples ``k0 .. k1 - 1`` of trials ``b0 .. b1 - 1``."""
    z, xenc_prev, xe, ve, cst, ex, fc_prev, vcom_prev, alive = S
    Ad, Bd, noise, times, pos = P.Ad, P.Bd, P.noise, P.times, P.pos
    hp, ci, pv, po = P.hp, P.ci, P.pv, P.po
    n2 = z.shape[1]
    n = n2 // 2
    T = P.T
    h = T / P.n_sub
    nb = b1 - b0
    vd = np.zeros(2)
    fm = np.zeros(2)
    fd = np.zeros(2)
    fw = np.zeros(2)
    fd_all = np.zeros((2, nb))
    u1 = np.zeros(nb)
    acc = np.zeros(nb)
    znew = np.zeros((n2, nb))
    zone = np.zeros(n2)
    for k in range(k0, k1):
        t = k * T
        for b in range(b0, b1):
            # 1. sensing
            for a in range(2):
                xenc = _quant(z[a, n - 1, b], P.q_enc)
                vd[a] = (xenc - xenc_prev[a, b]) / T
                xenc_prev[a, b] = xenc
                if n >= 2:
                    f = P.k1_lc * (z[a, 0, b] - z[a, 1, b]) + P.b1_lc * (z[a, n, b] - z[a, n + 1, b])
                    if noise.shape[0] > 0:
                        f += noise[k, a]
                    fm[a] = _quant(f, P.q_f)
                else:
                    fm[a] = 0.0
            # 2. coupling and environment (a diverged trial's actuator is off)
            if alive[b] > 0.0 and not (abs(z[0, 0, b]) <= DIVERGED and abs(z[1, 0, b]) <= DIVERGED):
                alive[b] = 0.0
            _control(P, xe, ve, cst, ex, fc_prev, vcom_prev, hp, ci, pv, po, b, gains[b, 0], gains[b, 1], vd, fm, fd,
                     fw)
            if alive[b] == 0.0:
                fd[0] = 0.0
                fd[1] = 0.0
            # 3. log: the state at the sampling instant and this sample's commands
            for a in range(2):
                log[k, _X_H + a, b] = z[a, 0, b]
                log[k, _X_D + a, b] = z[a, n - 1, b]
                log[k, _V_D + a, b] = vd[a]
                log[k, _F_MEAS + a, b] = fm[a]
                log[k, _F_D + a, b] = fd[a]
                log[k, _X_E + a, b] = xe[a, b]
                log[k, _F_W + a, b] = fw[a]
                fd_all[a, b - b0] = fd[a]
        for a in range(2):
            xsp, vsp = _interp(t, times, pos, a)
            for b in range(b0, b1):
                log[k, _X_SP + a, b] = xsp
        # 4. device, exact over sub-steps, force held
        for sub in range(P.n_sub):
            ts = t + sub * h
            ph = 0 if ts < P.t_release else 1
            for a in range(2):
                xsp, vsp = _interp(ts, times, pos, a)
                for j in range(nb):
                    sat = z[a, n2 - 1, b0 + j] / P.v_s
                    if sat > 1.0:
                        sat = 1.0
                    elif sat < -1.0:
                        sat = -1.0
                    u1[j] = -P.coulomb * sat
                if nb >= _ACROSS_FROM:
                    _device_across(z[a], Ad[ph], Bd[ph], fd_all[a], u1, xsp, vsp, b0, acc, znew)
                else:  # trial by trial, in registers (the same terms in the same order)
                    for j in range(nb):
                        b = b0 + j
                        for i in range(n2):
                            v = 0.0
                            for m in range(n2):
                                v += Ad[ph, i, m] * z[a, m, b]
                            v = v + Bd[ph, i, 0] * fd_all[a, j]
                            v = v + Bd[ph, i, 1] * u1[j]
                            v = v + Bd[ph, i, 2] * xsp
                            zone[i] = v + Bd[ph, i, 3] * vsp
                        for i in range(n2):
                            z[a, i, b] = zone[i]


#: From this many trials in a block the device update runs across the trials (vectorized);
#: below, trial by trial in registers. Both add the same terms in the same order.
_ACROSS_FROM = 8


@njit(cache=True)
def _device_across(za, Ad, Bd, fd, u1, xsp, vsp, b0, acc, znew):
    """One exact sub-step of the chains of trials ``b0 ..`` (``za[i, trial]``), across the batch."""
    n2 = za.shape[0]
    nb = acc.shape[0]
    for i in range(n2):
        for j in range(nb):
            acc[j] = 0.0
        for m in range(n2):
            c = Ad[i, m]
            zr = za[m]
            for j in range(nb):
                acc[j] += c * zr[b0 + j]
        c0 = Bd[i, 0]
        c1 = Bd[i, 1]
        c2 = Bd[i, 2]
        c3 = Bd[i, 3]
        zi = znew[i]
        for j in range(nb):
            v = acc[j] + c0 * fd[j]
            v = v + c1 * u1[j]
            v = v + c2 * xsp
            zi[j] = v + c3 * vsp
    for i in range(n2):
        zr = za[i]
        zi = znew[i]
        for j in range(nb):
            zr[b0 + j] = zi[j]


@njit(cache=True, parallel=True)
def _blocks(k0, k1, bounds, P, S, gains, log):
    for i in prange(bounds.shape[0] - 1):
        _block(k0, k1, bounds[i], bounds[i + 1], P, S, gains, log)


#: Batches of at least this many trials are split into blocks that run on all cores.
PARALLEL_FROM = 16


def run(k0: int, k1: int, P: Params, S: State, gains: np.ndarray, log: np.ndarray, threads: int = 1) -> None:
    """Advance every trial over samples ``k0 .. k1 - 1``, writing ``log[k, column, trial]``.

    ``threads > 1`` with a batch of at least :data:`PARALLEL_FROM` trials runs blocks of
    trials in parallel; otherwise one serial loop.
    """
    nb = gains.shape[0]
    if threads > 1 and nb >= PARALLEL_FROM:
        nblocks = max(1, min(threads, nb // _ACROSS_FROM))  # one block a core, each long enough to vectorize
        bounds = np.linspace(0, nb, nblocks + 1).round().astype(np.int64)
        _blocks(k0, k1, bounds, P, S, gains, log)
    else:
        _block(k0, k1, 0, nb, P, S, gains, log)
