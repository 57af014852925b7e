"""The simulator's time loop as it was before the layout issue (trials outermost, one serial
loop, 38 positional arguments): the baseline of ``bench_simulator.py``, run in the same process.

Kept only for that comparison; :mod:`hapticlib.sim.kernel` is the package's loop. ``run_old``
takes a :class:`hapticlib.sim.kernel.Params` and returns the log as ``(nb, N, 16)``.
"""

import numpy as np
from numba import njit

from hapticlib.sim.environment import penalty_step, project_out
from hapticlib.sim.kernel import _interp, _quant  # the helpers did not change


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


def run_old(P, gains, nb, N, z0):
    """Run the old kernel over ``N`` samples from the state ``z0 (nb, 2, 2n)`` at rest."""
    z = z0.copy()
    xenc_prev = np.zeros((nb, 2))
    xe = np.zeros((nb, 2))
    ve = np.zeros((nb, 2))
    cst = np.zeros((nb, 2))
    ex = np.zeros((nb, 2))
    fc_prev = np.zeros((nb, 2))
    vcom_prev = np.zeros((nb, 2))
    log = np.zeros((nb, N, 16))
    _kernel(0, N, P.T, P.n_sub, P.Ad, P.Bd, P.t_release, P.display, P.environment, gains, P.k_p, P.k_d, P.delay,
            P.coulomb, P.v_s, P.q_enc, P.q_f, P.k1_lc, P.b1_lc, P.noise, P.times, P.pos, P.radius, P.k_obj, P.m_e,
            P.hp, P.ci, P.pv, P.po, z, xenc_prev, xe, ve, cst, ex, fc_prev, vcom_prev, log)
    return log
