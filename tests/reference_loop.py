"""A slow, plain-Python reference of one architecture of the simulator.

Impedance display, constraint (god-object) environment, eq. (6), built from the step-by-step
coupling object of :mod:`hapticlib.design.couplings` and numpy: the compiled kernel of
:mod:`hapticlib.sim.kernel` must reproduce it. Used by the tests and as the baseline of
``benchmarks/bench_simulator.py``.
"""

import numpy as np

from hapticlib.design.couplings import ImpedanceCouplingImplementation, SpringDamperCoupling
from hapticlib.sim.environment import project_out
from hapticlib.sim.plant import discrete_plant


def reference_run(setup, k_c, b_c):
    """Log ``(n_steps, 2, 3)``: true actuator position, F_d and O_e position per axis."""
    assert setup.display == "impedance" and setup.environment == "constraint" and not setup.delay
    assert setup.coulomb == 0 and setup.force_noise == 0 and setup.intent.release_time is None
    dev = setup.device
    T, n = dev.sample_time, dev.n
    n_sub = setup.substeps
    Ad, Bd = discrete_plant(dev, setup.grasp, T / n_sub)
    hp, ci, pv, po = setup.scene.arrays()
    coupling = SpringDamperCoupling(k_c, b_c)
    impl = ImpedanceCouplingImplementation(coupling, T)
    impl.reset(np.zeros(2))
    q = setup.encoder_resolution
    quant = (lambda x: q * np.floor(x / q + 0.5)) if q > 0 else (lambda x: x)
    z = np.zeros((2, 2 * n))
    z[0, :n], z[1, :n] = setup.start
    xenc_prev = quant(np.array(setup.start, dtype=float))
    xe = np.array(setup.start, dtype=float)
    ve = np.zeros(2)
    m_e = setup.scene.m_e
    out = np.zeros((setup.n_steps, 2, 3))
    for k in range(setup.n_steps):
        t = k * T
        xenc = quant(z[:, n - 1])
        vd = (xenc - xenc_prev) / T
        xenc_prev = xenc
        vstar = (m_e * ve / T + (b_c + k_c * T) * vd + k_c * impl.state) / (m_e / T + b_c + k_c * T)
        x_, y_, _ = project_out(xe[0] + T * vstar[0], xe[1] + T * vstar[1], setup.scene.radius, hp, ci, pv, po)
        xnew = np.array([x_, y_])
        vnew = (xnew - xe) / T
        F_d, _ = impl.step(vd, vnew)
        xe, ve = xnew, vnew
        out[k, :, 0] = z[:, n - 1]
        out[k, :, 1] = F_d
        out[k, :, 2] = xe
        for s in range(n_sub):
            sp = setup.intent.setpoint(t + s * T / n_sub)[0]
            vsp = _setpoint_velocity(setup.intent, t + s * T / n_sub)
            for a in range(2):
                u = np.array([F_d[a], 0.0, sp[a], vsp[a]])
                z[a] = Ad @ z[a] + Bd @ u
    return out


def _setpoint_velocity(intent, t):
    times, pos = intent.arrays()
    i = np.searchsorted(times, t, side="right") - 1
    if i < 0 or i >= len(times) - 1:
        return np.zeros(2)
    return (pos[i + 1] - pos[i]) / (times[i + 1] - times[i])
