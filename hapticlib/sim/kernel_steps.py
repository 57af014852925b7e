"""The steps of one sample of a trial in the compiled loop (numba), before the device's update:
sensing, coupling and environment, the passivity observer and controller, the actuator, the log.

Each is inlined into the loop, :func:`hapticlib.sim.kernel._samples`, which calls them in this
order for each trial, on its borrowed arrays: ``P`` the :class:`~hapticlib.sim.kernel_data.
Params`, ``S`` the :class:`~hapticlib.sim.kernel_data.State`, ``W`` the
:class:`~hapticlib.sim.kernel_data.Scratch`; the device's exact update over the sample that
follows is :mod:`hapticlib.sim.kernel_device`. The coupling step rules and the contact solves
are those of :mod:`hapticlib.design.steps` and :mod:`hapticlib.sim.environment`, compiled here
as they are (their caching is turned on by :func:`hapticlib.sim.kernel.configure_cache`).
"""

from __future__ import annotations

import numpy as np
from numba import njit

from ..design import steps
from .environment import penalty_step, project_out, wall_force
from .kernel_data import CHANNEL_NAMES, DIVERGED_POSITION

(
    _X_H,
    _X_D,
    _V_D,
    _F_MEAS,
    _F_CMD,
    _F_ACT,
    _X_E,
    _F_W,
    _X_SP,
    _E_OBS,
    _ALPHA,
    _W_ACT,
    _W_HUM,
    _E_DEV,
    _D_DEV,
) = range(len(CHANNEL_NAMES))

_impedance_form = njit()(steps.impedance_form_step)
_hybrid_form = njit()(steps.hybrid_form_step)
_admittance_form = njit()(steps.admittance_form_step)
_alternate_hybrid_form = njit()(steps.alternate_hybrid_form_step)
_pd = njit()(steps.pd_step)
_hybrid_wall = njit()(steps.hybrid_wall_affine)
_admittance_wall = njit()(steps.admittance_wall_affine)
_god_impedance = njit()(steps.god_object_velocity_impedance)
_god_admittance = njit()(steps.god_object_velocity_admittance)
_object_velocity = njit()(steps.object_velocity)


@njit()
def _quant(x, q):
    if q > 0:
        return q * np.floor(x / q + 0.5)  # a float floor: no integer overflow however fine the step
    return x


@njit()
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


@njit()
def _shift_in(buf, a, b, value):
    """Push ``value`` into the front of ``buf[a, b, :]`` (the newest first)."""
    for i in range(buf.shape[2] - 1, 0, -1):
        buf[a, b, i] = buf[a, b, i - 1]
    if buf.shape[2] > 0:
        buf[a, b, 0] = value


@njit(inline="always")
def _impedance(P, xe, ve, cst, envbuf, hp, ci, pv, po, b, k_c, b_c, vd, vfb, fd, fw):
    """Coupling and environment of the impedance display for trial ``b``: fills ``fd``, ``fw``.
    ``vfb[a]``: the filtered velocity less the first difference (the damper's, 0 without a
    filter)."""
    T = P.T
    N = P.lat_env
    if P.environment == 0:
        if N == 0:  # hybrid form (5) with the penalty walls, solved together
            a0, c = _hybrid_wall(xe[0, b], vd[0], cst[0, b], k_c, b_c, T, b_c * vfb[0])
            a1, _ = _hybrid_wall(xe[1, b], vd[1], cst[1, b], k_c, b_c, T, b_c * vfb[1])
            x_, y_, fwx, fwy = penalty_step(a0, a1, c, P.k_obj, P.radius, hp, ci, pv, po)
            fw[0] = fwx
            fw[1] = fwy
            for a in range(2):
                nc, dv = _hybrid_form(cst[a, b], -fw[a], k_c, b_c, T, b_c * vfb[a])
                cst[a, b] = nc
                ve[a, b] = vd[a] - dv
                fd[a] = -fw[a]
        else:  # hybrid form (5) with the walls' force of N samples ago, then the walls
            for a in range(2):
                Fe = envbuf[a, b, N - 1]
                nc, dv = _hybrid_form(cst[a, b], Fe, k_c, b_c, T, b_c * vfb[a])
                cst[a, b] = nc
                ve[a, b] = vd[a] - dv
                fd[a] = Fe
            x_ = xe[0, b] + T * ve[0, b]
            y_ = xe[1, b] + T * ve[1, b]
            fwx, fwy = wall_force(x_, y_, P.radius, P.k_obj, hp, ci, pv, po)
            fw[0] = fwx
            fw[1] = fwy
            _shift_in(envbuf, 0, b, -fwx)
            _shift_in(envbuf, 1, b, -fwy)
        xe[0, b] = x_
        xe[1, b] = y_
    else:  # impedance form (6), the god-object O_e of mass m_e, then projected out of the objects
        m_e = P.m_e
        vs0 = 0.0
        vs1 = 0.0
        for a in range(2):
            if N == 0:  # backward Euler, solved with the coupling
                vs = _god_impedance(
                    ve[a, b], vd[a], cst[a, b], k_c, b_c, m_e, T, 0.0, 0.0, b_c * vfb[a]
                )
            else:  # the coupling reads O_e's velocity of N samples ago; O_e then moves under
                # its force
                nc, F = _impedance_form(
                    cst[a, b], vd[a] - envbuf[a, b, N - 1], k_c, b_c, T, b_c * vfb[a]
                )
                vs = _object_velocity(ve[a, b], F, m_e, T, 0.0, 0.0)
            if a == 0:
                vs0 = vs
            else:
                vs1 = vs
        x_, y_, touched = project_out(
            xe[0, b] + T * vs0, xe[1, b] + T * vs1, P.radius, hp, ci, pv, po
        )
        for a in range(2):
            xn = x_ if a == 0 else y_
            vnew = (xn - xe[a, b]) / T
            v_used = vnew if N == 0 else envbuf[a, b, N - 1]
            nc, F = _impedance_form(cst[a, b], vd[a] - v_used, k_c, b_c, T, b_c * vfb[a])
            cst[a, b] = nc
            if N > 0:
                _shift_in(envbuf, a, b, vnew)
            fw[a] = m_e * (vnew - ve[a, b]) / T - F
            ve[a, b] = vnew
            fd[a] = F
        xe[0, b] = x_
        xe[1, b] = y_


@njit(inline="always")
def _admittance(P, xe, ve, cst, ex, envbuf, hp, ci, pv, po, b, m_c, b_c, vd, vfb, fm, fd, fw):
    """Coupling, environment and PD loop of the admittance display for trial ``b`` (the loop's
    damper on the filtered velocity: ``vfb``, :func:`_impedance`)."""
    T = P.T
    N = P.lat_env
    vc0 = 0.0
    vc1 = 0.0
    if P.environment == 0:
        if N == 0:  # admittance form (17) with the penalty walls, solved together
            a0, c = _admittance_wall(xe[0, b], fm[0], cst[0, b], m_c, b_c, T)
            a1, _ = _admittance_wall(xe[1, b], fm[1], cst[1, b], m_c, b_c, T)
            x_, y_, fwx, fwy = penalty_step(a0, a1, c, P.k_obj, P.radius, hp, ci, pv, po)
            fw[0] = fwx
            fw[1] = fwy
            for a in range(2):
                nc, v = _admittance_form(cst[a, b], fm[a] + fw[a], m_c, b_c, T)  # F_e = -f_w
                cst[a, b] = nc
                ve[a, b] = v
        else:  # admittance form (17) with the walls' force of N samples ago, then the walls
            for a in range(2):
                nc, v = _admittance_form(cst[a, b], fm[a] - envbuf[a, b, N - 1], m_c, b_c, T)
                cst[a, b] = nc
                ve[a, b] = v
            x_ = xe[0, b] + T * ve[0, b]
            y_ = xe[1, b] + T * ve[1, b]
            fwx, fwy = wall_force(x_, y_, P.radius, P.k_obj, hp, ci, pv, po)
            fw[0] = fwx
            fw[1] = fwy
            _shift_in(envbuf, 0, b, -fwx)
            _shift_in(envbuf, 1, b, -fwy)
        vc0 = ve[0, b]
        vc1 = ve[1, b]
        xe[0, b] = x_
        xe[1, b] = y_
    else:  # alternate hybrid form (18), the god-object O_e of mass m_e
        m_e = P.m_e
        vs0 = 0.0
        vs1 = 0.0
        for a in range(2):
            if N == 0:
                vs = _god_admittance(ve[a, b], fm[a], cst[a, b], m_c, b_c, m_e, T, 0.0, 0.0)
            else:  # the coupling reads O_e's velocity of N samples ago; O_e then moves under F_e
                nc, dF = _alternate_hybrid_form(cst[a, b], envbuf[a, b, N - 1], m_c, b_c, T)
                vs = _object_velocity(ve[a, b], fm[a] - dF, m_e, T, 0.0, 0.0)
            if a == 0:
                vs0 = vs
            else:
                vs1 = vs
        x_, y_, touched = project_out(
            xe[0, b] + T * vs0, xe[1, b] + T * vs1, P.radius, hp, ci, pv, po
        )
        for a in range(2):
            xn = x_ if a == 0 else y_
            vnew = (xn - xe[a, b]) / T
            v_used = vnew if N == 0 else envbuf[a, b, N - 1]
            nc, dF = _alternate_hybrid_form(cst[a, b], v_used, m_c, b_c, T)
            cst[a, b] = nc
            Fe = fm[a] - dF
            fw[a] = m_e * (vnew - ve[a, b]) / T - Fe
            ve[a, b] = vnew
            if N > 0:
                _shift_in(envbuf, a, b, vnew)
            if a == 0:
                vc0 = v_used
            else:
                vc1 = v_used
        xe[0, b] = x_
        xe[1, b] = y_
    for a in range(2):
        vc = vc0 if a == 0 else vc1
        ne, F = _pd(ex[a, b], vd[a] - vc, P.k_p, P.k_d, T, P.k_d * vfb[a])
        ex[a, b] = ne
        fd[a] = F


@njit(inline="always")
def _passivity_control(P, cmd, a, b, E, v, f):
    """Hannaford and Ryu's variable damper on this module's observer: ``(command, alpha)``.

    The command ``f`` first acts over sample ``k + n`` (``n`` the whole samples of latency, for
    the last ``1 - a_old`` of it). The energy predicted at the end of that sample, with the
    velocity ``v`` held, is the observed ``E`` plus the work of the commands already sent over
    the samples before it and of this one; where it falls below ``-reserve`` a damper ``alpha``
    is added so that the prediction returns to ``-reserve``, but never so far that the command
    passes the actuator's force limit (or the coupling's own command, if that is already
    beyond it)."""
    n = P.lat_whole
    ao = P.a_old
    committed = 0.0
    for i in range(n):  # F_act(k + i) = (1 - ao) F_cmd(k + i - n) + ao F_cmd(k + i - n - 1)
        committed += (1.0 - ao) * cmd[a, b, n - 1 - i]
        if ao > 0.0:
            committed += ao * cmd[a, b, n - i]
    if ao > 0.0:
        committed += ao * cmd[a, b, 0]
    predicted = E + P.T * v * (committed + (1.0 - ao) * f)
    if not -P.reserve > predicted:
        return f, 0.0
    alpha = -(predicted + P.reserve) / ((1.0 - ao) * P.T * v * v)
    limit = max(P.force_limit, abs(f))
    total = f + alpha * v
    if total > limit:
        total = limit
    elif total < -limit:
        total = -limit
    return total, (total - f) / v


@njit(inline="always")
def _stored(P, z, a, b, n):
    """The device's kinetic and spring energy at the sampling instant, J."""
    E = 0.0
    for i in range(n):
        v = z[a, n + i, b]
        E += 0.5 * P.m_dev[i] * v * v
        row = 0.0
        for j in range(n):
            row += P.K_dev[i, j] * z[a, j, b]
        E += 0.5 * z[a, i, b] * row
    return E


@njit(inline="always")
def _sense(P, S, W, k, b):
    """1. Sensing of trial ``b``: the encoder's first difference ``W.vd``, the damper's filtered
    velocity less it ``W.vfb`` (0 without a filter) and the load cell's reading ``W.fm``."""
    z, xenc_prev, vf_x, vf_y = S.z, S.xenc_prev, S.vf_x, S.vf_y
    vd, vfb, fm = W.vd, W.vfb, W.fm
    vf_on = P.vf_b.shape[0] > 1 or P.vf_b[0] != 1.0
    nf = P.vf_b.shape[0]
    noise = P.noise
    n = z.shape[1] // 2
    T = P.T
    e = P.e_lc
    for a in range(2):
        xenc = _quant(z[a, n - 1, b], P.q_enc)
        vd[a] = (xenc - xenc_prev[a, b]) / T
        xenc_prev[a, b] = xenc
        if vf_on:  # the damper's velocity: the filter on the first difference
            for i in range(nf - 1, 0, -1):
                vf_x[a, i, b] = vf_x[a, i - 1, b]
                vf_y[a, i, b] = vf_y[a, i - 1, b]
            vf_x[a, 0, b] = vd[a]
            y = P.vf_b[0] * vd[a]
            for i in range(1, nf):
                y += P.vf_b[i] * vf_x[a, i, b] - P.vf_a[i] * vf_y[a, i, b]
            vf_y[a, 0, b] = y
            vfb[a] = y - vd[a]
        else:
            vfb[a] = 0.0
        if n >= 2:
            f = P.k_lc * (z[a, e, b] - z[a, e + 1, b]) + P.b_lc * (
                z[a, n + e, b] - z[a, n + e + 1, b]
            )
            if noise.shape[0] > 0:
                f += noise[k, a]
            fm[a] = _quant(f, P.q_f)
        else:
            fm[a] = 0.0


@njit(inline="always")
def _couple(P, S, W, b, gains):
    """2. Coupling and environment of trial ``b``: the command ``W.fd`` and the walls' force on
    ``O_e`` ``W.fw`` (a diverged trial's actuator is off and its virtual side frozen)."""
    z, xe, ve, cst, ex, envbuf, alive = S.z, S.xe, S.ve, S.cst, S.ex, S.envbuf, S.alive
    vd, vfb, fm, fd, fw = W.vd, W.vfb, W.fm, W.fd, W.fw
    hp, ci, pv, po = P.hp, P.ci, P.pv, P.po
    g0, g1 = gains[b, 0], gains[b, 1]
    if alive[b] > 0.0:
        for a in range(2):
            if not (abs(z[a, 0, b]) <= DIVERGED_POSITION and abs(xe[a, b]) <= DIVERGED_POSITION):
                alive[b] = 0.0
    if alive[b] == 0.0:
        for a in range(2):
            fd[a] = 0.0
            fw[a] = 0.0
    elif P.display == 0:
        _impedance(P, xe, ve, cst, envbuf, hp, ci, pv, po, b, g0, g1, vd, vfb, fd, fw)
    else:
        _admittance(P, xe, ve, cst, ex, envbuf, hp, ci, pv, po, b, g0, g1, vd, vfb, fm, fd, fw)


@njit(inline="always")
def _observe(P, S, W, k, b, log):
    """3. The passivity observer at the actuator port of trial ``b``: the force that acted over
    the last sample times the encoder's displacement over it (known now); and the controller,
    on the command ``W.fd``."""
    energy, f_act, cmd, alive = S.energy, S.f_act, S.cmd, S.alive
    vd, fd = W.vd, W.fd
    slots = P.slots
    T = P.T
    for a in range(2):
        E = energy[a, b] + f_act[a, b] * T * vd[a]
        energy[a, b] = E
        alpha = 0.0
        if P.passivity and vd[a] != 0.0 and alive[b] > 0.0:
            fd[a], alpha = _passivity_control(P, cmd, a, b, E, vd[a], fd[a])
        if slots[_E_OBS] >= 0:
            log[k, 2 * slots[_E_OBS] + a, b] = E
        if slots[_ALPHA] >= 0:
            log[k, 2 * slots[_ALPHA] + a, b] = alpha


@njit(inline="always")
def _actuate(P, S, W, b, j):
    """4. The actuator of trial ``b`` (column ``j`` of ``W.f_new``, ``W.f_old``): the command of
    ``lat_whole`` samples ago (and, over the first ``a_old`` of the sample, the one before),
    and the force it applies over the sample, ``S.f_act``."""
    cmd, f_act, fa, alive = S.cmd, S.f_act, S.fa, S.alive
    fd, f_new, f_old = W.fd, W.f_new, W.f_old
    phases = P.phases
    T = P.T
    for a in range(2):
        c_new = fd[a] if P.lat_whole == 0 else cmd[a, b, P.lat_whole - 1]
        c_old = cmd[a, b, P.lat_whole] if P.lat_frac else 0.0
        _shift_in(cmd, a, b, fd[a])
        if alive[b] == 0.0:
            c_new = 0.0
            c_old = 0.0
        f_new[a, j] = c_new
        f_old[a, j] = c_old
        if P.lag_on:  # the mean over the sample of the lagging actuator's force
            w = fa[a, b]
            mean = 0.0
            for ph in range(phases.shape[0]):
                u = c_old if phases[ph, 2] > 0.5 else c_new
                li = int(phases[ph, 0])
                mean += phases[ph, 1] * u + (w - u) * P.lag_mean[li]
                w = u + (w - u) * P.lag_decay[li]
            f_act[a, b] = mean / T
        else:
            f_act[a, b] = (1.0 - P.a_old) * c_new + P.a_old * c_old


@njit(inline="always")
def _log_sample(P, S, W, k, b, log):
    """5. The log of trial ``b``: the state at the sampling instant and this sample's forces."""
    z, xe, f_act, work = S.z, S.xe, S.f_act, S.work
    vd, fm, fd, fw = W.vd, W.fm, W.fd, W.fw
    slots = P.slots
    n = z.shape[1] // 2
    energy_on = P.Wh.shape[2] > 0
    for a in range(2):
        if slots[_X_H] >= 0:
            log[k, 2 * slots[_X_H] + a, b] = z[a, 0, b]
        if slots[_X_D] >= 0:
            log[k, 2 * slots[_X_D] + a, b] = z[a, n - 1, b]
        if slots[_V_D] >= 0:
            log[k, 2 * slots[_V_D] + a, b] = vd[a]
        if slots[_F_MEAS] >= 0:
            log[k, 2 * slots[_F_MEAS] + a, b] = fm[a]
        if slots[_F_CMD] >= 0:
            log[k, 2 * slots[_F_CMD] + a, b] = fd[a]
        if slots[_F_ACT] >= 0:
            log[k, 2 * slots[_F_ACT] + a, b] = f_act[a, b]
        if slots[_X_E] >= 0:
            log[k, 2 * slots[_X_E] + a, b] = xe[a, b]
        if slots[_F_W] >= 0:
            log[k, 2 * slots[_F_W] + a, b] = fw[a]
        if energy_on:
            for c, w in ((_W_ACT, 0), (_W_HUM, 1), (_D_DEV, 2)):
                if slots[c] >= 0:
                    log[k, 2 * slots[c] + a, b] = work[a, w, b]
            if slots[_E_DEV] >= 0:
                log[k, 2 * slots[_E_DEV] + a, b] = _stored(P, z, a, b, n)


@njit(inline="always")
def _log_setpoint(P, k, t, b0, b1, log):
    """The hand's set-point at ``t`` in the log of trials ``b0 .. b1 - 1``."""
    if P.slots[_X_SP] >= 0:
        for a in range(2):
            xsp, _ = _interp(t, P.times, P.pos, a)
            for b in range(b0, b1):
                log[k, 2 * P.slots[_X_SP] + a, b] = xsp
