"""The device's exact update in the compiled loop (numba): one phase of a sample, for one axis of
a block of trials.

The device is advanced over a sample in **phases** (:attr:`hapticlib.sim.kernel_data.Params.
phases`), the command and the hand's set-point held over each; where energy channels are logged,
the hand's work, the dampers' dissipation and the actuator's work over the phase are
accumulated exactly (:mod:`hapticlib.verify.plant`). Called by
:func:`hapticlib.sim.kernel._samples` after the steps of :mod:`hapticlib.sim.kernel_steps`.
"""

from __future__ import annotations

from numba import njit

from .kernel_steps import _interp

#: From this many trials in a block the device update runs across the trials (vectorized);
#: below, trial by trial in registers. Both add the same terms in the same order.
_ACROSS_FROM = 8


@njit(inline="always")
def _form(W, zeta):
    """``zeta^T W zeta``."""
    m = zeta.shape[0]
    out = 0.0
    for i in range(m):
        row = 0.0
        for j in range(m):
            row += W[i, j] * zeta[j]
        out += zeta[i] * row
    return out


@njit()
def _device_across(za, Ad, Bd, fd, u1, xsp, vsp, b0, acc, znew, wv, lag_on):
    """One exact step of the chains of trials ``b0 ..`` (``za[i, trial]``), across the batch
    (``wv``: the lagging actuator's force less the command, where ``lag_on``)."""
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
        c4 = Bd[i, 4] if lag_on else 0.0
        zi = znew[i]
        for j in range(nb):
            v = acc[j] + c0 * fd[j]
            v = v + c1 * u1[j]
            v = v + c2 * xsp
            v = v + c3 * vsp
            if lag_on:
                v = v + c4 * wv[j]
            zi[j] = v
    for i in range(n2):
        zr = za[i]
        zi = znew[i]
        for j in range(nb):
            zr[b0 + j] = zi[j]


@njit(inline="always")
def _device_phase(P, S, W, ph, a, ts, b0):
    """6. Axis ``a`` of trials ``b0 ..`` over phase ``ph`` of the sample, which starts at ``ts``:
    exact, the command (``W.f_old`` or ``W.f_new``) and the hand's set-point held; the work over
    it where energy is logged, the lagging actuator's force at its end."""
    z, work, fa = S.z, S.work, S.fa
    f_new, f_old, u1, acc, znew = W.f_new, W.f_old, W.u1, W.acc, W.znew
    zone, xn_old, wv, zeta = W.zone, W.xn_old, W.wv, W.zeta
    Ad, Bd, phases = P.Ad, P.Bd, P.phases
    n2 = z.shape[1]
    n = n2 // 2
    nb = u1.shape[0]
    energy_on = P.Wh.shape[2] > 0
    li = int(phases[ph, 0])
    gp = 0 if ts < P.t_release else 1
    xsp, vsp = _interp(ts, P.times, P.pos, a)
    for j in range(nb):
        if P.coulomb > 0.0:
            sat = z[a, n2 - 1, b0 + j] / P.v_s
            if sat > 1.0:
                sat = 1.0
            elif sat < -1.0:
                sat = -1.0
            u1[j] = -P.coulomb * sat
        else:
            u1[j] = 0.0
    force = f_old[a] if phases[ph, 2] > 0.5 else f_new[a]
    if energy_on:  # the hand's work and the dampers' loss over the phase, exactly
        for j in range(nb):
            b = b0 + j
            for i in range(n2):
                zeta[i] = z[a, i, b]
            zeta[n2] = force[j]
            zeta[n2 + 1] = u1[j]
            zeta[n2 + 2] = xsp
            zeta[n2 + 3] = vsp
            zeta[n2 + 4] = fa[a, b] - force[j] if P.lag_on else 0.0
            work[a, 1, b] += _form(P.Wh[gp, li], zeta)
            work[a, 2, b] += _form(P.Wd[gp, li], zeta)
            if P.lag_on:  # the lag's part of the actuator's work
                work[a, 0, b] += _form(P.Wa[gp, li], zeta)
            xn_old[j] = z[a, n - 1, b]
    if P.lag_on:
        for j in range(nb):
            wv[j] = fa[a, b0 + j] - force[j]
    if nb >= _ACROSS_FROM:
        _device_across(
            z[a],
            Ad[gp, li],
            Bd[gp, li],
            force,
            u1,
            xsp,
            vsp,
            b0,
            acc,
            znew,
            wv,
            P.lag_on,
        )
    else:  # trial by trial, in registers (the same terms in the same order)
        for j in range(nb):
            b = b0 + j
            for i in range(n2):
                v = 0.0
                for m in range(n2):
                    v += Ad[gp, li, i, m] * z[a, m, b]
                v = v + Bd[gp, li, i, 0] * force[j]
                v = v + Bd[gp, li, i, 1] * u1[j]
                v = v + Bd[gp, li, i, 2] * xsp
                v = v + Bd[gp, li, i, 3] * vsp
                if P.lag_on:
                    v = v + Bd[gp, li, i, 4] * wv[j]
                zone[i] = v
            for i in range(n2):
                z[a, i, b] = zone[i]
    if energy_on:  # held forces: their work is the force times the displacement
        for j in range(nb):
            b = b0 + j
            dx = z[a, n - 1, b] - xn_old[j]
            work[a, 0, b] += force[j] * dx
            work[a, 2, b] -= u1[j] * dx
    if P.lag_on:  # the actuator's force at the phase's end
        for j in range(nb):
            fa[a, b0 + j] = force[j] + wv[j] * P.lag_decay[li]
